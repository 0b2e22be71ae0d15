//! The exported ONNX: tract loads it and matches burn, the reference ONNX checker accepts it,
//! and ONNX Runtime (Python, setup venv) computes the same maps as tract.

mod common;

use burn::prelude::*;
use graspnet::export::{export_checked, geometry_metadata, run_tract};
use graspnet::model::{CROP, GraspNet, PIXEL_MEAN, PIXEL_STD, map_size};
use std::path::PathBuf;
use std::process::Command;

fn write_f32(path: &std::path::Path, v: &[f32]) {
    std::fs::write(path, v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>()).unwrap();
}

fn read_f32(path: &std::path::Path) -> Vec<f32> {
    std::fs::read(path)
        .unwrap()
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

#[test]
fn onnx_runtime_and_the_onnx_checker_agree_with_tract() {
    let python = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python");
    assert!(
        python.exists(),
        "{} missing: run `cargo xtask setup`",
        python.display()
    );
    let (target, _) = common::split("yellow_half_cylinder");
    let device = Device::flex();
    device.seed(3);
    let model = GraspNet::new(&device);
    let frame: Vec<f32> = target
        .frame
        .data
        .iter()
        .map(|v| (v - PIXEL_MEAN) / PIXEL_STD)
        .collect();
    let crop: Vec<f32> = (0..3 * CROP * CROP)
        .map(|i| ((i * 7919) % 1000) as f32 / 500.0 - 1.0)
        .collect();
    let mut meta = geometry_metadata();
    meta.push(("object".into(), target.name().into()));
    let (onnx, diff) = export_checked(&model, &meta, &crop, &frame, (480, 640)).unwrap();
    assert!(diff <= 1e-4);

    // Another size than the checks used: the graph's H and W really are dynamic.
    let odd: Vec<f32> = (0..3 * 200 * 300)
        .map(|i| ((i * 31) % 97) as f32 / 50.0 - 1.0)
        .collect();
    let tract_odd = run_tract(&onnx, &odd, 200, 300).unwrap();
    assert_eq!(tract_odd.len(), map_size(200) * map_size(300));

    let dir = tempdir("onnx-interop");
    let path = dir.join("model.onnx");
    std::fs::write(&path, &onnx).unwrap();
    let inputs = [
        ("frame", frame.as_slice(), 480, 640),
        ("odd", odd.as_slice(), 200, 300),
    ];
    let mut args = vec![];
    for (name, data, h, w) in inputs {
        let p = dir.join(format!("{name}.f32"));
        write_f32(&p, data);
        args.extend([p.display().to_string(), h.to_string(), w.to_string()]);
    }
    let out = Command::new(&python)
        .arg(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/python/onnx_check.py"))
        .arg(&path)
        .args(&args)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "onnx checker / ONNX Runtime failed:\n{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    println!("{report}");
    assert!(report["opset"].as_i64().unwrap() >= 13);
    assert_eq!(report["inputs"], serde_json::json!(["image"]));
    assert_eq!(report["metadata"]["output_stride"], "16");
    assert_eq!(report["metadata"]["object"], "yellow_half_cylinder");

    for (name, data, h, w) in inputs {
        let ort = read_f32(&dir.join(format!("{name}.f32.ort.f32")));
        let tract = run_tract(&onnx, data, h, w).unwrap();
        assert_eq!(ort.len(), tract.len());
        let d = ort
            .iter()
            .zip(&tract)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        println!("{name} ({h}x{w}): ONNX Runtime vs tract max difference {d:.2e}");
        assert!(d <= 1e-4, "{name}: {d}");
    }
}

fn tempdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("graspnet-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// What the host's native inference runs (host/native-graspnet): an export read back gives
/// the network's own parameters, and only graspnet's graph is read back.
#[test]
fn an_export_reads_back_to_its_parameters_and_nothing_else_does() {
    let device = Device::flex();
    device.seed(21);
    let net = GraspNet::new(&device);
    let mut meta = geometry_metadata();
    meta.push(("object".into(), "red_cube".into()));
    let onnx = graspnet::export::to_onnx(&net, &meta);
    let back = graspnet::export::read_onnx(&onnx).unwrap();
    assert_eq!(back.flat, net.flat());
    assert_eq!(back.metadata["object"], "red_cube");

    // The same file with one layer's stride changed: a different network.
    use prost::Message;
    let mut proto = tract_onnx::pb::ModelProto::decode(onnx.as_slice()).unwrap();
    let graph = proto.graph.as_mut().unwrap();
    let conv4 = graph.node.iter_mut().find(|n| n.output == ["c4"]).unwrap();
    let strides = conv4.attribute.iter_mut().find(|a| a.name == "strides");
    strides.unwrap().ints = vec![1, 1];
    let e = graspnet::export::read_onnx(&proto.encode_to_vec()).unwrap_err();
    assert!(format!("{e:#}").contains("not GraspNet's"), "{e:#}");
}
