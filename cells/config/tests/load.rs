//! cell.yaml loading: the shipped cell is valid; mistakes are reported where they are.

use cell_config::{CellConfig, ConfigError};
use std::path::Path;

const CELL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../panda-blocks/cell.yaml");

fn shipped() -> String {
    std::fs::read_to_string(CELL).unwrap()
}

fn parse(text: &str) -> Result<CellConfig, ConfigError> {
    CellConfig::parse(text, Path::new("cell.yaml"))
}

#[test]
fn the_panda_blocks_cell_loads() {
    let cell = CellConfig::load(CELL).unwrap();
    assert_eq!(cell.id, "panda-blocks");
    assert_eq!(cell.blocks.len(), 10);
    assert_eq!(cell.block("red_cube").unwrap().id, "block01");
    assert_eq!(cell.block("block04").unwrap().name, "blue_hexagon");
    assert_eq!(cell.plugins.step_budget_ms, 2000);
    assert!(
        cell.sim
            .as_ref()
            .unwrap()
            .scene
            .ends_with("panda-blocks/scene.xml")
    );
    // Two look-alike pairs, each pointing at the other.
    for (a, b) in [("block01", "block02"), ("block03", "block04")] {
        assert_eq!(cell.block(a).unwrap().lookalike.as_deref(), Some(b));
        assert_eq!(cell.block(b).unwrap().lookalike.as_deref(), Some(a));
        assert_eq!(cell.block(a).unwrap().color, cell.block(b).unwrap().color);
    }
}

#[test]
fn an_unknown_field_names_line_column_and_the_expected_fields() {
    let text = shipped().replace("  deadman_ms: 100", "  deadmen_ms: 100");
    let line = text.lines().position(|l| l.contains("deadmen_ms")).unwrap() + 1;
    match parse(&text).unwrap_err() {
        ConfigError::Parse { line: l, message, .. } => {
            assert_eq!(l, line);
            assert!(
                message.contains("deadmen_ms") && message.contains("deadman_ms"),
                "{message}"
            );
        }
        e => panic!("expected a parse error, got {e}"),
    }
}

#[test]
fn a_wrong_type_is_a_parse_error_at_its_line() {
    let text = shipped().replace("  width: 640", "  width: wide");
    let err = parse(&text).unwrap_err().to_string();
    let line = text.lines().position(|l| l.contains("width: wide")).unwrap() + 1;
    assert!(err.starts_with(&format!("cell.yaml:{line}:")), "{err}");
}

#[test]
fn values_that_cannot_be_right_name_their_field() {
    let cases = [
        ("v: 1", "v: 2", "v"),
        ("id: panda-blocks", "id: Panda Blocks", "id"),
        ("linear_speed: 0.25", "linear_speed: -0.25", "limits.linear_speed"),
        ("x: [0.25, 0.75]", "x: [0.75, 0.25]", "workspace.x"),
        (
            "home: {xyz: [0.45, 0.0, 0.40]",
            "home: {xyz: [0.45, 0.0, 1.40]",
            "poses.home.xyz",
        ),
        ("default_force: 20", "default_force: 200", "gripper.default_force"),
        (
            "lookalike: block02}",
            "lookalike: block22}",
            "blocks[0].lookalike",
        ),
        (
            "id: block02, name: red_cuboid",
            "id: block02, name: red_cube",
            "blocks[1].name",
        ),
        ("cx: 319.5", "cx: 1000", "camera"),
        ("memory_mb: 256", "memory_mb: 4", "plugins.memory_mb"),
        ("step_budget_ms: 2000", "step_budget_ms: 0", "plugins"),
    ];
    for (from, to, field) in cases {
        let text = shipped().replacen(from, to, 1);
        assert_ne!(text, shipped(), "{from} not found");
        match parse(&text) {
            Err(ConfigError::Invalid {
                field: f, message, ..
            }) => {
                assert_eq!(f, field, "{to}: {message}");
            }
            other => panic!("{to}: expected an invalid-value error for {field}, got {other:?}"),
        }
    }
}
