//! ONNX export of a trained GraspNet, with the metadata a consumer needs and a check that the
//! exported graph computes what the training framework computes.
//!
//! Graph (opset 13): input `image` `[N, 3, H, W]` (N, H, W dynamic), normalised pixels (see
//! `pixel_*` metadata); Conv 5x5/2 + Relu x4, AveragePool 5x5/1, Conv 1x1 + Relu, Conv 1x1,
//! Sigmoid; output `activation` `[N, 1, h, w]`, h = map_size(H), w = map_size(W). Written with
//! the ONNX protobuf types tract-onnx exposes (prost), never hand-made bytes; read back by
//! graspnet-net's reader, which the host's inference uses.

use crate::model::{CROP, GraspNet, NamedParam, map_size};
use anyhow::{Context, bail, ensure};
use burn::prelude::{Device, Module, TensorData};
use graspnet_net::onnx::graph;
pub use graspnet_net::onnx::{Export, geometry_metadata, read_onnx};
use prost::Message;
use tract_onnx::pb::{self, tensor_proto::DataType, tensor_shape_proto::dimension::Value as DimValue};
use tract_onnx::prelude::{DatumExt, Framework, InferenceModelExt, IntoRunnable, tract_ndarray, tvec};

pub const OPSET: i64 = 13;
/// Largest difference from the training framework's output that export accepts.
pub const TOLERANCE: f32 = 1e-4;

fn tensor(p: &NamedParam) -> pb::TensorProto {
    pb::TensorProto {
        name: p.name.into(),
        dims: p.shape.iter().map(|&d| d as i64).collect(),
        data_type: DataType::Float as i32,
        raw_data: p.values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        ..Default::default()
    }
}

fn value_info(name: &str, dims: [DimValue; 4]) -> pb::ValueInfoProto {
    let dim = dims.into_iter().map(|v| pb::tensor_shape_proto::Dimension {
        value: Some(v),
        ..Default::default()
    });
    pb::ValueInfoProto {
        name: name.into(),
        r#type: Some(pb::TypeProto {
            value: Some(pb::type_proto::Value::TensorType(pb::type_proto::Tensor {
                elem_type: DataType::Float as i32,
                shape: Some(pb::TensorShapeProto { dim: dim.collect() }),
            })),
            ..Default::default()
        }),
        ..Default::default()
    }
}

/// GraspNet's graph in tract-onnx's protobuf types: graspnet-net's [`graph`], which the
/// host's reader holds a file to.
fn nodes() -> Vec<pb::NodeProto> {
    let ints = |(name, values): (&str, Vec<i64>)| pb::AttributeProto {
        name: name.into(),
        r#type: pb::attribute_proto::AttributeType::Ints as i32,
        ints: values,
        ..Default::default()
    };
    graph()
        .into_iter()
        .map(|n| pb::NodeProto {
            op_type: n.op.into(),
            name: n.output.into(),
            input: n.inputs.iter().map(|s| s.to_string()).collect(),
            output: vec![n.output.into()],
            attribute: n.ints.into_iter().map(ints).collect(),
            ..Default::default()
        })
        .collect()
}

/// The ONNX bytes of a model, with metadata `metadata` (key, value).
pub fn to_onnx(model: &GraspNet, metadata: &[(String, String)]) -> Vec<u8> {
    let params = model.params();
    let nodes = nodes();
    let sym = |s: &str| DimValue::DimParam(s.into());
    let graph = pb::GraphProto {
        name: "graspnet".into(),
        node: nodes,
        initializer: params.iter().map(tensor).collect(),
        input: vec![value_info(
            "image",
            [sym("N"), DimValue::DimValue(3), sym("H"), sym("W")],
        )],
        output: vec![value_info(
            "activation",
            [sym("N"), DimValue::DimValue(1), sym("h"), sym("w")],
        )],
        ..Default::default()
    };
    let model = pb::ModelProto {
        ir_version: 8,
        opset_import: vec![pb::OperatorSetIdProto {
            domain: String::new(),
            version: OPSET,
        }],
        producer_name: "cellhost graspnet".into(),
        producer_version: crate::VERSION.into(),
        graph: Some(graph),
        metadata_props: metadata
            .iter()
            .map(|(k, v)| pb::StringStringEntryProto {
                key: k.clone(),
                value: v.clone(),
            })
            .collect(),
        ..Default::default()
    };
    model.encode_to_vec()
}

/// Runs an ONNX GraspNet with tract on a `[1, 3, h, w]` input; returns the activation map.
pub fn run_tract(onnx: &[u8], input: &[f32], h: usize, w: usize) -> anyhow::Result<Vec<f32>> {
    let plan = tract_onnx::onnx()
        .model_for_read(&mut &onnx[..])
        .context("tract cannot read the model")?
        .with_input_fact(0, f32::fact([1, 3, h, w]).into())?
        .into_optimized()?
        .into_runnable()?;
    let x: tract_onnx::prelude::Tensor =
        tract_ndarray::Array4::from_shape_vec((1, 3, h, w), input.to_vec())?.into();
    let out = plan.run(tvec!(x.into()))?;
    Ok(out[0].to_plain_array_view::<f32>()?.iter().copied().collect())
}

/// The map `model` computes (sigmoid applied) on a `[1, 3, h, w]` input, with burn.
pub fn run_burn(model: &GraspNet, input: &[f32], h: usize, w: usize) -> Vec<f32> {
    let model = model.valid();
    let device = Device::flex();
    let x = burn::Tensor::<4>::from_data(TensorData::new(input.to_vec(), [1, 3, h, w]), &device);
    crate::model::to_vec(burn::tensor::activation::sigmoid(model.forward(x)))
}

/// Exports and proves the export: tract must reproduce burn's maps on a 128 crop and on a full
/// frame within [`TOLERANCE`], or there is no model. Returns the ONNX bytes and the largest
/// difference seen.
pub fn export_checked(
    model: &GraspNet,
    metadata: &[(String, String)],
    crop: &[f32],
    frame: &[f32],
    frame_hw: (usize, usize),
) -> anyhow::Result<(Vec<u8>, f32)> {
    let onnx = to_onnx(model, metadata);
    let mut worst = 0.0f32;
    for (input, (h, w)) in [(crop, (CROP, CROP)), (frame, frame_hw)] {
        let ours = run_burn(model, input, h, w);
        let theirs = run_tract(&onnx, input, h, w)?;
        ensure!(
            ours.len() == theirs.len() && ours.len() == map_size(h) * map_size(w),
            "export check: tract gives {} values, burn {}, expected {}x{}",
            theirs.len(),
            ours.len(),
            map_size(h),
            map_size(w)
        );
        let d = ours
            .iter()
            .zip(&theirs)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f32::max);
        if !d.is_finite() || d > TOLERANCE {
            bail!(
                "export check failed: tract and burn differ by {d} on a {h}x{w} input (tolerance {TOLERANCE})"
            );
        }
        worst = worst.max(d);
    }
    Ok((onnx, worst))
}
