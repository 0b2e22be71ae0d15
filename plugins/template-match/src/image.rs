//! RGB images as f32 planes, box downsampling and bilinear sampling: all the matcher needs.

#[derive(Debug, Clone)]
pub struct Planes {
    pub width: usize,
    pub height: usize,
    /// 3 planes of width * height, values 0..1.
    pub data: Vec<f32>,
}

impl Planes {
    pub fn from_rgb8(width: usize, height: usize, rgb: &[u8]) -> Result<Self, String> {
        if rgb.len() != width * height * 3 {
            return Err(format!(
                "a {width}x{height} RGB8 frame has {} bytes, found {}",
                width * height * 3,
                rgb.len()
            ));
        }
        let n = width * height;
        let mut data = vec![0.0; 3 * n];
        for (i, px) in rgb.chunks_exact(3).enumerate() {
            for c in 0..3 {
                data[c * n + i] = px[c] as f32 / 255.0;
            }
        }
        Ok(Self { width, height, data })
    }

    pub fn from_png(bytes: &[u8]) -> Result<Self, String> {
        let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        decoder.set_transformations(png::Transformations::normalize_to_color8());
        let mut reader = decoder.read_info().map_err(|e| format!("not a PNG: {e}"))?;
        let mut buf = vec![0; reader.output_buffer_size().ok_or("PNG too large")?];
        let info = reader.next_frame(&mut buf).map_err(|e| format!("bad PNG: {e}"))?;
        let (w, h) = (info.width as usize, info.height as usize);
        let channels = info.color_type.samples();
        let rgb: Vec<u8> = buf[..info.buffer_size()]
            .chunks_exact(channels)
            .flat_map(|p| match channels {
                1 | 2 => [p[0], p[0], p[0]],
                _ => [p[0], p[1], p[2]],
            })
            .collect();
        Self::from_rgb8(w, h, &rgb)
    }

    /// Mean of each `f` x `f` block (the last partial blocks dropped).
    pub fn downsample(&self, f: usize) -> Self {
        if f == 1 {
            return self.clone();
        }
        let (w, h) = (self.width / f, self.height / f);
        let mut data = vec![0.0; 3 * w * h];
        let norm = 1.0 / (f * f) as f32;
        for c in 0..3 {
            let src = &self.data[c * self.width * self.height..];
            for y in 0..h {
                for x in 0..w {
                    let mut s = 0.0;
                    for dy in 0..f {
                        let row = &src[(y * f + dy) * self.width + x * f..];
                        s += row[..f].iter().sum::<f32>();
                    }
                    data[c * w * h + y * w + x] = s * norm;
                }
            }
        }
        Self {
            width: w,
            height: h,
            data,
        }
    }

    /// Bilinear sample of channel `c` at (u, v), clamped to the image.
    pub fn sample(&self, c: usize, u: f32, v: f32) -> f32 {
        let u = u.clamp(0.0, (self.width - 1) as f32);
        let v = v.clamp(0.0, (self.height - 1) as f32);
        let (x0, y0) = (u.floor() as usize, v.floor() as usize);
        let (x1, y1) = ((x0 + 1).min(self.width - 1), (y0 + 1).min(self.height - 1));
        let (fx, fy) = (u - x0 as f32, v - y0 as f32);
        let p = &self.data[c * self.width * self.height..];
        let at = |x: usize, y: usize| p[y * self.width + x];
        let top = at(x0, y0) * (1.0 - fx) + at(x1, y0) * fx;
        let bottom = at(x0, y1) * (1.0 - fx) + at(x1, y1) * fx;
        top * (1.0 - fy) + bottom * fy
    }
}
