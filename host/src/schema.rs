//! JSON Schemas of the three file kinds, for editors (completion, checking as you type):
//! `cellhost schema --out DIR` writes program.schema.json, skill.schema.json and
//! cell.schema.json. The files' structure comes from schemars; a step's schema is built from
//! the host's primitives and the skills it knows, so an editor completes `call:` names and
//! each call's `with:` parameters. The checker stays the authority (positions, references,
//! files); a schema is what an editor can know without running it.

use schemars::{JsonSchema, schema_for};
use serde_json::{Value, json};
use skill_lang::primitives::{Param, Signature};
use skill_lang::types::Type;
use std::collections::BTreeMap;
use std::path::Path;

/// A program (task file): which cell, where its data goes, more skill folders, the calls.
#[allow(dead_code)]
#[derive(JsonSchema)]
#[serde(deny_unknown_fields)]
struct Program {
    /// The program's name (reports are named after it).
    program: String,
    doc: Option<String>,
    /// The cell's cell.yaml, relative to this file.
    cell: String,
    /// Folder for demos/, models/, reports/, relative to this file (default `runs`).
    workspace: Option<String>,
    /// More skill folders, relative to this file.
    skills: Option<Vec<String>>,
    steps: Vec<StepPlaceholder>,
}

/// A skill: a named, documented, parameterised list of steps.
#[allow(dead_code)]
#[derive(JsonSchema)]
#[serde(deny_unknown_fields)]
struct Skill {
    /// The skill's name, as steps call it.
    skill: String,
    doc: String,
    params: Option<BTreeMap<String, ParamDef>>,
    steps: Vec<StepPlaceholder>,
}

#[allow(dead_code)]
#[derive(JsonSchema)]
#[serde(deny_unknown_fields)]
struct ParamDef {
    #[serde(rename = "type")]
    ty: TypeName,
    default: Option<serde_json::Value>,
    doc: Option<String>,
    /// The words an `enum` parameter allows.
    values: Option<Vec<String>>,
    /// The smallest value a number or integer may take.
    min: Option<f64>,
    /// The largest value a number or integer may take.
    max: Option<f64>,
    /// A number's unit, for the messages (m, s, N...).
    unit: Option<String>,
}

#[allow(dead_code)]
#[derive(JsonSchema)]
#[serde(rename_all = "lowercase")]
enum TypeName {
    String,
    Number,
    Integer,
    Bool,
    Pose,
    Object,
    Enum,
    /// An installed plugin's name.
    Plugin,
}

/// Replaced by the schema of a step (see `step_schema`).
#[derive(JsonSchema)]
struct StepPlaceholder;

/// `${name}` in a value: a reference the checker resolves.
fn reference() -> Value {
    json!({"type": "string", "pattern": "\\$\\{[^}]+\\}"})
}

/// What the values of a step may name: the cell's objects and poses, the installed plugins.
pub struct Known<'a> {
    pub cell: &'a cell_config::CellConfig,
    /// Empty: the plugin folder is not known, any well-formed name.
    pub plugins: &'a [String],
}

fn value_schema(ty: &Type, known: &Known) -> Value {
    let names = |v: Vec<String>| json!({"anyOf": [{"enum": v}, reference()]});
    let cell = known.cell;
    match ty {
        Type::String => json!({"type": "string"}),
        Type::Number => json!({"anyOf": [{"type": "number"}, reference()]}),
        Type::Integer => json!({"anyOf": [{"type": "integer"}, reference()]}),
        Type::Bool => json!({"anyOf": [{"type": "boolean"}, reference()]}),
        Type::Object => names(cell.blocks.iter().map(|b| b.name.clone()).collect()),
        Type::Enum(v) => names(v.clone()),
        Type::Plugin if known.plugins.is_empty() => {
            json!({"type": "string", "pattern": "^[a-z][a-z0-9-]*$"})
        }
        Type::Plugin => names(known.plugins.to_vec()),
        Type::Pose => json!({"anyOf": [
            {"enum": cell.poses.keys().collect::<Vec<_>>()},
            reference(),
            {"type": "object", "additionalProperties": false, "required": ["xyz"],
             "properties": {"xyz": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
                            "yaw_deg": {"type": "number"}}}
        ]}),
        Type::Record(_) => reference(),
    }
}

fn call_schema(sig: &Signature, known: &Known) -> Value {
    let props: serde_json::Map<String, Value> = sig
        .params
        .iter()
        .map(|p: &Param| {
            let mut s = value_schema(&p.ty, known);
            if let Some(r) = &p.range {
                // The literal's branch: a `${...}` reference is checked by `cellhost check`.
                let literal = &mut s["anyOf"][0];
                if let Some(min) = r.min {
                    literal["minimum"] = json!(min);
                }
                if let Some(max) = r.max {
                    literal["maximum"] = json!(max);
                }
            }
            s["description"] = json!(match &p.range {
                Some(r) if p.doc.is_empty() => r.describe(),
                Some(r) => format!("{} ({})", p.doc, r.describe()),
                None => p.doc.clone(),
            });
            (p.name.clone(), s)
        })
        .collect();
    let required: Vec<&str> = sig
        .params
        .iter()
        .filter(|p| p.required)
        .map(|p| p.name.as_str())
        .collect();
    let mut with = json!({"type": "object", "additionalProperties": false, "properties": props});
    if !required.is_empty() {
        with["required"] = json!(required);
    }
    let mut step = json!({
        "type": "object",
        "description": sig.doc,
        "additionalProperties": false,
        "required": ["call"],
        "properties": {
            "call": {"const": sig.name, "description": sig.doc},
            "with": with,
            "bind": {"type": "string", "description": "a name for the result, for later steps"},
            "doc": {"type": "string"}
        }
    });
    if !required.is_empty() {
        step["required"] = json!(["call", "with"]);
    }
    step
}

/// A step: one of the known calls with its parameters.
fn step_schema(calls: &[Signature], known: &Known) -> Value {
    json!({"oneOf": calls.iter().map(|s| call_schema(s, known)).collect::<Vec<_>>()})
}

fn with_steps(mut schema: Value, step: &Value) -> Value {
    schema["properties"]["steps"]["items"] = step.clone();
    if let Some(defs) = schema.get_mut("$defs").and_then(Value::as_object_mut) {
        defs.remove("StepPlaceholder");
    }
    schema
}

/// Writes the three schemas into `out`; `calls` are the primitives and the known skills.
pub fn write(out: &Path, calls: &[Signature], known: &Known) -> anyhow::Result<Vec<std::path::PathBuf>> {
    std::fs::create_dir_all(out)?;
    let step = step_schema(calls, known);
    let files = [
        (
            "program.schema.json",
            with_steps(schema_for!(Program).to_value(), &step),
        ),
        (
            "skill.schema.json",
            with_steps(schema_for!(Skill).to_value(), &step),
        ),
        (
            "cell.schema.json",
            schema_for!(cell_config::CellConfig).to_value(),
        ),
    ];
    let mut written = vec![];
    for (name, schema) in files {
        let path = out.join(name);
        std::fs::write(&path, serde_json::to_string_pretty(&schema)?)?;
        written.push(path);
    }
    Ok(written)
}
