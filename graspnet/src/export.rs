//! ONNX export of a trained GraspNet, with the metadata a consumer needs and a check that the
//! exported graph computes what the training framework computes.
//!
//! Graph (opset 13): input `image` `[N, 3, H, W]` (N, H, W dynamic), normalised pixels (see
//! `pixel_*` metadata); Conv 5x5/2 + Relu x4, AveragePool 5x5/1, Conv 1x1 + Relu, Conv 1x1,
//! Sigmoid; output `activation` `[N, 1, h, w]`, h = map_size(H), w = map_size(W). Written with
//! the ONNX protobuf types tract-onnx exposes (prost), never hand-made bytes.

use crate::model::{
    CROP, GraspNet, NamedParam, OFFSET, PARAM_NAMES, PIXEL_MEAN, PIXEL_STD, RECEPTIVE_FIELD, STRIDE, map_size,
};
use anyhow::{Context, bail, ensure};
use burn::prelude::{Device, Module, TensorData};
use prost::Message;
use std::collections::HashMap;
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

fn ints(name: &str, values: &[i64]) -> pb::AttributeProto {
    pb::AttributeProto {
        name: name.into(),
        r#type: pb::attribute_proto::AttributeType::Ints as i32,
        ints: values.to_vec(),
        ..Default::default()
    }
}

fn node(op: &str, inputs: &[&str], output: &str, attribute: Vec<pb::AttributeProto>) -> pb::NodeProto {
    pb::NodeProto {
        op_type: op.into(),
        name: output.into(),
        input: inputs.iter().map(|s| s.to_string()).collect(),
        output: vec![output.into()],
        attribute,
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

/// The standard metadata every GraspNet model carries; `extra` adds the recipe's.
pub fn geometry_metadata() -> Vec<(String, String)> {
    [
        ("graspnet_version", crate::VERSION.to_string()),
        ("input", "image".into()),
        ("output", "activation".into()),
        ("crop_size", CROP.to_string()),
        ("output_stride", STRIDE.to_string()),
        ("output_offset", OFFSET.to_string()),
        ("receptive_field", RECEPTIVE_FIELD.to_string()),
        ("pixel_scale", (1.0f32 / 255.0).to_string()),
        ("pixel_mean", PIXEL_MEAN.to_string()),
        ("pixel_std", PIXEL_STD.to_string()),
        ("pixel_layout", "RGB planar, rows top to bottom".into()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

/// GraspNet's graph: the nodes [`to_onnx`] writes, reading the initializers named in
/// [`PARAM_NAMES`].
fn nodes() -> Vec<pb::NodeProto> {
    let conv = |i: &str, (w, b): (&str, &str), out: &str, k: i64, s: i64| {
        node(
            "Conv",
            &[i, w, b],
            out,
            vec![
                ints("kernel_shape", &[k, k]),
                ints("strides", &[s, s]),
                ints("pads", &[0, 0, 0, 0]),
            ],
        )
    };
    let [c1, c2, c3, c4, fc1, fc2] = PARAM_NAMES;
    vec![
        conv("image", c1, "c1", 5, 2),
        node("Relu", &["c1"], "r1", vec![]),
        conv("r1", c2, "c2", 5, 2),
        node("Relu", &["c2"], "r2", vec![]),
        conv("r2", c3, "c3", 5, 2),
        node("Relu", &["c3"], "r3", vec![]),
        conv("r3", c4, "c4", 5, 2),
        node("Relu", &["c4"], "r4", vec![]),
        node(
            "AveragePool",
            &["r4"],
            "pool",
            vec![ints("kernel_shape", &[5, 5]), ints("strides", &[1, 1])],
        ),
        conv("pool", fc1, "h1", 1, 1),
        node("Relu", &["h1"], "hidden", vec![]),
        conv("hidden", fc2, "logit", 1, 1),
        node("Sigmoid", &["logit"], "activation", vec![]),
    ]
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

/// What a graspnet export holds, read back: its parameters in [`GraspNet::flat`]'s order and
/// its metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct Export {
    pub flat: Vec<f32>,
    pub metadata: HashMap<String, String>,
}

/// Reads an ONNX file that [`to_onnx`] wrote. Its graph must be exactly GraspNet's, node for
/// node, and its pixels normalised as graspnet normalises them: then [`crate::hand_net`] can
/// run it in place of an ONNX runtime. Anything else is refused, with what differs.
pub fn read_onnx(bytes: &[u8]) -> anyhow::Result<Export> {
    let model = pb::ModelProto::decode(bytes).context("not an ONNX file")?;
    let graph = model.graph.context("the ONNX file has no graph")?;
    ensure!(
        graph.node == nodes(),
        "its graph is not GraspNet's as graspnet exports it ({} nodes: {})",
        graph.node.len(),
        graph
            .node
            .iter()
            .map(|n| n.op_type.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let metadata: HashMap<String, String> = model
        .metadata_props
        .into_iter()
        .map(|p| (p.key, p.value))
        .collect();
    // Every geometry key but the version: a model from an older graspnet is the same network.
    for (key, want) in geometry_metadata()
        .into_iter()
        .filter(|(k, _)| k != "graspnet_version")
    {
        let got = metadata.get(&key).map(String::as_str);
        ensure!(
            got == Some(want.as_str()),
            "metadata {key:?} is {got:?}, graspnet's is {want:?}"
        );
    }
    let mut flat = Vec::with_capacity(crate::hand_net::PARAMS);
    let names = PARAM_NAMES.iter().flat_map(|&(w, b)| [w, b]);
    for (name, len) in names.zip(crate::hand_net::SIZES) {
        let t = graph
            .initializer
            .iter()
            .find(|t| t.name == name)
            .with_context(|| format!("no initializer {name:?}"))?;
        ensure!(t.data_type == DataType::Float as i32, "{name:?} is not float32");
        let values: Vec<f32> = match t.float_data.is_empty() {
            true => t
                .raw_data
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect(),
            false => t.float_data.clone(),
        };
        let shape = t.dims.iter().product::<i64>();
        ensure!(
            values.len() == len && shape == len as i64,
            "{name:?} has {} values in shape {:?}, GraspNet's has {len}",
            values.len(),
            t.dims
        );
        flat.extend(values);
    }
    Ok(Export { flat, metadata })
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
