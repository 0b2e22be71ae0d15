//! What the model says about itself (graspnet's export metadata, docs/graspnet.md): no
//! hand-kept settings beside the file.

use std::collections::HashMap;

#[derive(Debug, Clone, PartialEq)]
pub struct ModelMeta {
    pub object: String,
    pub crop_size: usize,
    /// Map cell (i, j) is centred on input pixel (offset + stride * j, offset + stride * i).
    pub stride: f32,
    pub offset: f32,
    /// Network input x = (p * scale - mean) / std for an 8-bit pixel p.
    pub pixel_scale: f32,
    pub pixel_mean: f32,
    pub pixel_std: f32,
    /// The object looks the same at every angle: no rotation search.
    pub rotation_invariant: bool,
}

impl ModelMeta {
    pub fn from_props(props: &HashMap<String, String>) -> Result<Self, String> {
        let get = |k: &str| {
            props
                .get(k)
                .ok_or_else(|| format!("the model has no {k:?} metadata (not a graspnet export?)"))
        };
        let num = |k: &str| -> Result<f32, String> {
            let v = get(k)?;
            v.parse::<f32>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("metadata {k:?} is {v:?}, not a number"))
        };
        let meta = Self {
            object: get("object")?.clone(),
            crop_size: num("crop_size")? as usize,
            stride: num("output_stride")?,
            offset: num("output_offset")?,
            pixel_scale: num("pixel_scale")?,
            pixel_mean: num("pixel_mean")?,
            pixel_std: num("pixel_std")?,
            rotation_invariant: props.get("rotation_invariant").is_some_and(|v| v == "true"),
        };
        if meta.crop_size < 8 || meta.stride <= 0.0 || meta.pixel_std <= 0.0 {
            return Err(format!("metadata out of range: {meta:?}"));
        }
        Ok(meta)
    }
}
