//! The `inference` import: a plugin's GraspNet run natively by the host (native-graspnet).
//!
//! A plugin's call is not interruptible once it is in the host, so what one call may ask is
//! bounded there (native_graspnet::MAX_*), and a plugin holds at most [`MAX_MODELS`] models.
//! The time a call takes still counts against the plugin's budget: the epoch goes on
//! ticking, and the plugin is cut off as soon as it is back in its own code.

use crate::cellhost::vision::inference::{Host, HostModel, View};
use crate::cellhost::vision::types::{Frame, Heatmap};
use crate::state::State;
use native_graspnet::Model;
use wasmtime::component::Resource;

/// Models one plugin instance may hold at once.
pub const MAX_MODELS: usize = 4;

impl Host for State {}

impl HostModel for State {
    fn load(&mut self, onnx: Vec<u8>) -> Result<Resource<Model>, String> {
        if self.models >= MAX_MODELS {
            return Err(format!("a plugin holds at most {MAX_MODELS} models"));
        }
        let model = Model::load(&onnx)?;
        let handle = self.table.push(model).map_err(|e| e.to_string())?;
        self.models += 1;
        Ok(handle)
    }

    fn maps(
        &mut self,
        model: Resource<Model>,
        frame: Frame,
        views: Vec<View>,
    ) -> Result<Vec<Heatmap>, String> {
        let model = self.table.get(&model).map_err(|e| e.to_string())?;
        let views: Vec<native_graspnet::View> = views
            .iter()
            .map(|v| native_graspnet::View {
                size: (v.width as usize, v.height as usize),
                reference: (v.reference_u, v.reference_v),
                at: (v.at_u, v.at_v),
                deg: v.deg,
            })
            .collect();
        let maps = model.maps(frame.width as usize, frame.height as usize, &frame.rgb, &views)?;
        Ok(maps
            .into_iter()
            .map(|m| Heatmap {
                width: m.cols as u32,
                height: m.rows as u32,
                values: m.values,
                stride: m.stride,
                offset: m.offset,
            })
            .collect())
    }

    fn drop(&mut self, model: Resource<Model>) -> wasmtime::Result<()> {
        self.table.delete(model)?;
        self.models -= 1;
        Ok(())
    }
}
