//! GraspNet's ONNX graph as data, its metadata, and the file read back: the weights in
//! [`crate::hand_net`]'s order, for a host that runs the network by hand instead of an ONNX
//! runtime. graspnet's export writes the same [`graph`] with tract-onnx's protobuf types;
//! reading needs only the few messages below (prost skips every field they leave out), so a
//! host that reads models links no ONNX runtime.

use crate::geometry::{CROP, OFFSET, PARAM_NAMES, PIXEL_MEAN, PIXEL_STD, RECEPTIVE_FIELD, STRIDE};
use anyhow::{Context, ensure};
use prost::Message;
use std::collections::HashMap;

/// One node of GraspNet's graph: its operator, inputs, output (also its name) and integer
/// attributes, the only kind it has.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    pub op: &'static str,
    pub inputs: Vec<&'static str>,
    pub output: &'static str,
    pub ints: Vec<(&'static str, Vec<i64>)>,
}

/// GraspNet's graph (opset 13), node for node: Conv 5x5/2 + Relu x4, AveragePool 5x5/1,
/// Conv 1x1 + Relu, Conv 1x1, Sigmoid; input `image`, output `activation`, the weights the
/// initializers named in [`PARAM_NAMES`].
pub fn graph() -> Vec<Node> {
    let node = |op, inputs: &[&'static str], output, ints| Node {
        op,
        inputs: inputs.to_vec(),
        output,
        ints,
    };
    let conv = |i, (w, b), out, k: i64, s: i64| {
        node(
            "Conv",
            &[i, w, b],
            out,
            vec![
                ("kernel_shape", vec![k, k]),
                ("strides", vec![s, s]),
                ("pads", vec![0, 0, 0, 0]),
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
            vec![("kernel_shape", vec![5, 5]), ("strides", vec![1, 1])],
        ),
        conv("pool", fc1, "h1", 1, 1),
        node("Relu", &["h1"], "hidden", vec![]),
        conv("hidden", fc2, "logit", 1, 1),
        node("Sigmoid", &["logit"], "activation", vec![]),
    ]
}

/// The standard metadata every GraspNet model carries (the recipe adds its own).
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

/// What a graspnet export holds, read back: its parameters in [`crate::hand_net::SIZES`]'
/// order and its metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct Export {
    pub flat: Vec<f32>,
    pub metadata: HashMap<String, String>,
}

/// Reads an ONNX file that graspnet's export wrote. Its graph must be exactly [`graph`], node
/// for node, and its pixels normalised as graspnet normalises them: then [`crate::hand_net`]
/// can run it in place of an ONNX runtime. Anything else is refused, with what differs.
pub fn read_onnx(bytes: &[u8]) -> anyhow::Result<Export> {
    let model = pb::Model::decode(bytes).context("not an ONNX file")?;
    let graph_proto = model.graph.context("the ONNX file has no graph")?;
    let ours = graph();
    let same =
        graph_proto.node.len() == ours.len() && graph_proto.node.iter().zip(&ours).all(|(n, o)| n.is(o));
    ensure!(
        same,
        "its graph is not GraspNet's as graspnet exports it ({} nodes: {})",
        graph_proto.node.len(),
        graph_proto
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
        let t = graph_proto
            .initializer
            .iter()
            .find(|t| t.name == name)
            .with_context(|| format!("no initializer {name:?}"))?;
        ensure!(t.data_type == pb::FLOAT, "{name:?} is not float32");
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

/// The messages of onnx.proto that reading a GraspNet needs, with onnx.proto's field numbers.
mod pb {
    /// TensorProto.DataType.FLOAT.
    pub const FLOAT: i32 = 1;
    /// AttributeProto.AttributeType.INTS.
    const INTS: i32 = 7;

    #[derive(Clone, PartialEq, prost::Message)]
    pub struct Model {
        #[prost(message, optional, tag = "7")]
        pub graph: Option<Graph>,
        #[prost(message, repeated, tag = "14")]
        pub metadata_props: Vec<Entry>,
    }

    #[derive(Clone, PartialEq, prost::Message)]
    pub struct Entry {
        #[prost(string, tag = "1")]
        pub key: String,
        #[prost(string, tag = "2")]
        pub value: String,
    }

    #[derive(Clone, PartialEq, prost::Message)]
    pub struct Graph {
        #[prost(message, repeated, tag = "1")]
        pub node: Vec<Node>,
        #[prost(message, repeated, tag = "5")]
        pub initializer: Vec<Tensor>,
    }

    #[derive(Clone, PartialEq, prost::Message)]
    pub struct Node {
        #[prost(string, repeated, tag = "1")]
        pub input: Vec<String>,
        #[prost(string, repeated, tag = "2")]
        pub output: Vec<String>,
        #[prost(string, tag = "3")]
        pub name: String,
        #[prost(string, tag = "4")]
        pub op_type: String,
        #[prost(message, repeated, tag = "5")]
        pub attribute: Vec<Attribute>,
        #[prost(string, tag = "7")]
        pub domain: String,
    }

    /// Every value field of an attribute: one that holds anything but the expected integers
    /// makes the node another node.
    #[derive(Clone, PartialEq, prost::Message)]
    pub struct Attribute {
        #[prost(string, tag = "1")]
        pub name: String,
        #[prost(float, tag = "2")]
        pub f: f32,
        #[prost(int64, tag = "3")]
        pub i: i64,
        #[prost(bytes = "vec", tag = "4")]
        pub s: Vec<u8>,
        #[prost(bytes = "vec", optional, tag = "5")]
        pub t: Option<Vec<u8>>,
        #[prost(bytes = "vec", optional, tag = "6")]
        pub g: Option<Vec<u8>>,
        #[prost(float, repeated, tag = "7")]
        pub floats: Vec<f32>,
        #[prost(int64, repeated, tag = "8")]
        pub ints: Vec<i64>,
        #[prost(bytes = "vec", repeated, tag = "9")]
        pub strings: Vec<Vec<u8>>,
        #[prost(int32, tag = "20")]
        pub r#type: i32,
    }

    #[derive(Clone, PartialEq, prost::Message)]
    pub struct Tensor {
        #[prost(int64, repeated, tag = "1")]
        pub dims: Vec<i64>,
        #[prost(int32, tag = "2")]
        pub data_type: i32,
        #[prost(float, repeated, tag = "4")]
        pub float_data: Vec<f32>,
        #[prost(string, tag = "8")]
        pub name: String,
        #[prost(bytes = "vec", tag = "9")]
        pub raw_data: Vec<u8>,
    }

    impl Node {
        /// Whether this is `ours`: the same operator in the default domain, the same inputs
        /// and output (its name too), and exactly its integer attributes.
        pub fn is(&self, ours: &super::Node) -> bool {
            let attribute = |a: &Attribute, (name, ints): &(&str, Vec<i64>)| {
                let bare = Attribute {
                    name: name.to_string(),
                    ints: ints.clone(),
                    r#type: INTS,
                    ..Default::default()
                };
                *a == bare
            };
            self.op_type == ours.op
                && self.domain.is_empty()
                && self.name == ours.output
                && self.input == ours.inputs
                && self.output == [ours.output]
                && self.attribute.len() == ours.ints.len()
                && self
                    .attribute
                    .iter()
                    .zip(&ours.ints)
                    .all(|(a, o)| attribute(a, o))
        }
    }
}
