//! Plugins built against cellhost:vision@0.2.0 (plugins/wit-0.2.0) keep loading: their
//! bindings, their imports served by the current ones, their answers adapted to the current
//! contract. 0.2.0's action always carried a rotation search (`rotations-deg`,
//! `rotation-index`); the current one has it as an option.

use crate::state::State;
use native_graspnet::Model;
use wasmtime::component::Resource;

wasmtime::component::bindgen!({
    path: "../../plugins/wit-0.2.0",
    world: "vision-plugin",
    with: { "cellhost:vision/inference.model": native_graspnet::Model },
});

pub const WORLD: &str = "cellhost:vision/vision-plugin@0.2.0";

use cellhost::vision::inference::View;

impl VisionPluginImports for State {
    fn log(&mut self, level: Level, message: String) {
        let level = match level {
            Level::Debug => crate::Level::Debug,
            Level::Info => crate::Level::Info,
            Level::Warn => crate::Level::Warn,
        };
        crate::VisionPluginImports::log(self, level, message);
    }
}

impl cellhost::vision::types::Host for State {}
impl cellhost::vision::inference::Host for State {}

impl cellhost::vision::inference::HostModel for State {
    fn load(&mut self, onnx: Vec<u8>) -> Result<Resource<Model>, String> {
        crate::cellhost::vision::inference::HostModel::load(self, onnx)
    }

    fn maps(
        &mut self,
        model: Resource<Model>,
        frame: Frame,
        views: Vec<View>,
    ) -> Result<Vec<Heatmap>, String> {
        let frame = crate::Frame {
            width: frame.width,
            height: frame.height,
            rgb: frame.rgb,
            stamp_ns: frame.stamp_ns,
        };
        let views = views
            .into_iter()
            .map(|v| crate::cellhost::vision::inference::View {
                width: v.width,
                height: v.height,
                reference_u: v.reference_u,
                reference_v: v.reference_v,
                at_u: v.at_u,
                at_v: v.at_v,
                deg: v.deg,
            })
            .collect();
        let maps = crate::cellhost::vision::inference::HostModel::maps(self, model, frame, views)?;
        Ok(maps
            .into_iter()
            .map(|m| Heatmap {
                width: m.width,
                height: m.height,
                values: m.values,
                stride: m.stride,
                offset: m.offset,
            })
            .collect())
    }

    fn drop(&mut self, model: Resource<Model>) -> wasmtime::Result<()> {
        crate::cellhost::vision::inference::HostModel::drop(self, model)
    }
}

/// The frame as a 0.2.0 plugin takes it (the same fields; a copy of the pixels).
pub fn frame(f: &crate::Frame) -> Frame {
    Frame {
        width: f.width,
        height: f.height,
        rgb: f.rgb.clone(),
        stamp_ns: f.stamp_ns,
    }
}

/// A 0.2.0 answer in the current contract: its candidate list becomes the rotation search.
pub fn action(a: Action) -> crate::Action {
    crate::Action {
        seen: a.seen,
        du: a.du,
        dv: a.dv,
        yaw_deg: a.yaw_deg,
        aligned: a.aligned,
        score: a.score,
        search: Some(crate::RotationSearch {
            rotations_deg: a.rotations_deg,
            winner: a.rotation_index,
        }),
    }
}

pub fn heatmap(m: Heatmap) -> crate::Heatmap {
    crate::Heatmap {
        width: m.width,
        height: m.height,
        values: m.values,
        stride: m.stride,
        offset: m.offset,
    }
}
