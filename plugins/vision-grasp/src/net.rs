//! GraspNet on tract inside the sandbox: the model read once (its map made twice as dense,
//! `dense`), optimised plans for concrete shapes (a whole frame, a tracking window) made on
//! first use and kept.

use crate::maps::{Map, Maps};
use crate::meta::ModelMeta;
use crate::pixels::{Pixels, Window};
use std::collections::HashMap;
use std::sync::Arc;
use tract_onnx::pb::ModelProto;
use tract_onnx::prelude::*;

/// An ONNX GraspNet read and rewritten for the dense map; what it says about itself.
pub struct Onnx {
    pub meta: ModelMeta,
    proto: ModelProto,
}

impl Onnx {
    pub fn read(bytes: &[u8]) -> Result<Self, String> {
        let mut proto = tract_onnx::onnx()
            .proto_model_for_read(&mut &bytes[..])
            .map_err(|e| format!("model: not an ONNX file: {e}"))?;
        let props: HashMap<String, String> = proto
            .metadata_props
            .iter()
            .map(|p| (p.key.clone(), p.value.clone()))
            .collect();
        let mut meta = ModelMeta::from_props(&props).map_err(|e| format!("model: {e}"))?;
        if let Some(graph) = proto.graph.as_mut() {
            meta.stride /= crate::dense::densify(graph) as f32;
        }
        Ok(Self { meta, proto })
    }
}

pub struct Net {
    pub meta: ModelMeta,
    model: InferenceModel,
    /// Plans by input shape [n, 3, h, w].
    plans: HashMap<[usize; 4], Arc<TypedRunnableModel>>,
}

impl Net {
    pub fn from_onnx(bytes: &[u8]) -> Result<Self, String> {
        Self::new(Onnx::read(bytes)?)
    }

    pub fn new(onnx: Onnx) -> Result<Self, String> {
        let model = tract_onnx::onnx()
            .model_for_proto_model(&onnx.proto)
            .map_err(|e| format!("model: tract cannot load it: {e}"))?;
        Ok(Self {
            meta: onnx.meta,
            model,
            plans: HashMap::new(),
        })
    }

    /// The optimised plan for input `shape` [n, 3, h, w], made on first use and kept.
    fn plan(&mut self, shape: [usize; 4]) -> Result<&Arc<TypedRunnableModel>, String> {
        if !self.plans.contains_key(&shape) {
            let plan = self
                .model
                .clone()
                .with_input_fact(0, f32::fact(shape).into())
                .and_then(|m| m.into_optimized())
                .and_then(|m| m.into_runnable())
                .map_err(|e| format!("model: cannot plan for input {shape:?}: {e}"))?;
            self.plans.insert(shape, plan);
        }
        Ok(&self.plans[&shape])
    }

    /// The activation map(s) of `input` (`shape` [n, 3, h, w], normalised): n maps of
    /// (rows, columns) row-major.
    pub fn run(&mut self, input: &[f32], shape: [usize; 4]) -> Result<(Vec<f32>, usize, usize), String> {
        let plan = self.plan(shape)?;
        let x = Tensor::from_shape(&shape, input).map_err(|e| e.to_string())?;
        let out = plan
            .run(tvec!(x.into()))
            .map_err(|e| format!("inference failed: {e}"))?;
        let out = out[0].to_plain_array_view::<f32>().map_err(|e| e.to_string())?;
        let dims = out.shape().to_vec();
        let (rows, cols) = (dims[dims.len() - 2], dims[dims.len() - 1]);
        Ok((out.iter().copied().collect(), rows, cols))
    }
}

impl Maps for Net {
    /// One window per run: tract 0.23 runs a batch of n windows several times slower than n
    /// single runs (measured: 3 x 176 px, 6.6 ms batched, 3.4 ms one by one).
    fn maps(&mut self, frame: &Pixels, windows: &[Window]) -> Result<Vec<Map>, String> {
        let region = frame.for_windows(windows);
        let mut input = Vec::new();
        let mut maps = Vec::with_capacity(windows.len());
        for window in windows {
            let (w, h) = window.size;
            let input = if region.is_the_whole(window) {
                &region.data
            } else {
                input.clear();
                region.window_into(window, &mut input);
                &input
            };
            let (values, rows, cols) = self.run(input, [1, 3, h, w])?;
            maps.push(Map {
                values,
                rows,
                cols,
                stride: self.meta.stride,
                offset: self.meta.offset,
            });
        }
        Ok(maps)
    }

    /// The plans only: making one is most of a first run's cost, and running eleven whole
    /// frames in the sandbox would add a third of a second to configure for little more.
    fn warm(&mut self, _frame: &Pixels, windows: &[Window]) -> Result<(), String> {
        for w in windows {
            self.plan([1, 3, w.size.1, w.size.0])?;
        }
        Ok(())
    }
}
