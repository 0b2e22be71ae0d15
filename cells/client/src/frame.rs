//! One wrist-camera frame as received.

use cell_protocol::FrameMeta;

#[derive(Debug, Clone)]
pub struct Frame {
    pub meta: FrameMeta,
    /// Row-major RGB8, `meta.height * meta.width * 3` bytes.
    pub rgb: Vec<u8>,
}

impl Frame {
    pub fn to_image(&self) -> image::RgbImage {
        image::RgbImage::from_raw(self.meta.width, self.meta.height, self.rgb.clone())
            .expect("frame size was checked on receipt")
    }

    pub fn save_png(&self, path: &std::path::Path) -> image::ImageResult<()> {
        self.to_image().save(path)
    }
}
