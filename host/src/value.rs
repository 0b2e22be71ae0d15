//! Values at run time, and how an argument's YAML becomes one: literals, `${name.field}`
//! references to parameters, bound results and the cell, and text with references in it.
//! The checker has already proved that every reference resolves and every type fits; what is
//! left to fail here is only what the checker cannot know (a value computed at run time).

use cell_config::CellConfig;
use cell_protocol::Pose;
use marked_yaml::Node;
use skill_lang::check::references;
use skill_lang::types::Type;
use std::collections::BTreeMap;
use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Str(String),
    Num(f64),
    Int(i64),
    Bool(bool),
    Pose(Pose),
    Record(BTreeMap<String, Value>),
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Str(s) => write!(f, "{s}"),
            Value::Num(n) => write!(f, "{}", (n * 1e4).round() / 1e4),
            Value::Int(i) => write!(f, "{i}"),
            Value::Bool(b) => write!(f, "{b}"),
            Value::Pose(p) => {
                let [x, y, z] = p.xyz();
                write!(f, "[{x:.3}, {y:.3}, {z:.3}] yaw {:.1} deg", p.yaw().to_degrees())
            }
            Value::Record(r) => {
                let fields: Vec<String> = r.iter().map(|(k, v)| format!("{k}: {v}")).collect();
                write!(f, "{{{}}}", fields.join(", "))
            }
        }
    }
}

/// A record from field names and values.
pub fn record<const N: usize>(fields: [(&str, Value); N]) -> Value {
    Value::Record(fields.into_iter().map(|(k, v)| (k.to_string(), v)).collect())
}

/// Names visible to a step: the skill's parameters, then results bound by earlier steps.
#[derive(Debug, Clone, Default)]
pub struct Scope(Vec<(String, Value)>);

impl Scope {
    pub fn bind(&mut self, name: &str, value: Value) {
        self.0.push((name.to_string(), value));
    }

    /// `(a: 1, b: x)`, for the log.
    pub fn show(&self) -> String {
        let parts: Vec<String> = self.0.iter().map(|(k, v)| format!("{k}: {v}")).collect();
        format!("({})", parts.join(", "))
    }

    fn get(&self, name: &str) -> Option<&Value> {
        self.0.iter().rev().find(|(n, _)| n == name).map(|(_, v)| v)
    }
}

/// The value of `a.b.c`.
pub fn lookup(path: &str, scope: &Scope, cell: &CellConfig) -> Result<Value, String> {
    let parts: Vec<&str> = path.split('.').collect();
    if parts[0] == "cell" {
        return match &parts[1..] {
            ["id"] => Ok(Value::Str(cell.id.clone())),
            ["hover_height"] => Ok(Value::Num(cell.hover_height)),
            ["table", "height"] => Ok(Value::Num(cell.table.height)),
            ["poses", name] => named_pose(cell, name),
            _ => Err(format!("the cell has no field `{path}`")),
        };
    }
    let mut v = scope
        .get(parts[0])
        .ok_or_else(|| format!("`{}` is not bound", parts[0]))?;
    for field in &parts[1..] {
        v = match v {
            Value::Record(r) => r
                .get(*field)
                .ok_or_else(|| format!("`{path}`: no field `{field}`"))?,
            _ => return Err(format!("`{path}`: `{field}` of a value without fields")),
        };
    }
    Ok(v.clone())
}

fn named_pose(cell: &CellConfig, name: &str) -> Result<Value, String> {
    let p = cell
        .poses
        .get(name)
        .ok_or_else(|| format!("the cell has no named pose `{name}`"))?;
    Ok(Value::Pose(Pose::top_down(p.xyz, p.yaw_deg.to_radians())))
}

/// An argument's YAML as a value of type `ty`.
pub fn eval(node: &Node, ty: &Type, scope: &Scope, cell: &CellConfig) -> Result<Value, String> {
    let Some(s) = node.as_scalar() else {
        return structured(node, ty);
    };
    let text = s.as_str();
    let refs = references(text)?;
    if refs.len() == 1 && text.trim() == format!("${{{}}}", refs[0]) {
        return coerce(lookup(&refs[0], scope, cell)?, ty, cell);
    }
    let mut out = text.to_string();
    for r in &refs {
        let v = lookup(r, scope, cell)?;
        out = out.replacen(&format!("${{{r}}}"), &v.to_string(), 1);
    }
    literal(&out, ty, cell)
}

/// Text (a literal, or a default from a signature) as a value of type `ty`.
pub fn literal(text: &str, ty: &Type, cell: &CellConfig) -> Result<Value, String> {
    let bad = || format!("expected {}, found `{text}`", ty.name());
    Ok(match ty {
        Type::String | Type::Enum(_) | Type::Plugin => Value::Str(text.to_string()),
        Type::Number => Value::Num(text.parse().map_err(|_| bad())?),
        Type::Integer => Value::Int(text.parse().map_err(|_| bad())?),
        Type::Bool => Value::Bool(text.parse().map_err(|_| bad())?),
        Type::Object => Value::Str(
            cell.block(text)
                .ok_or_else(|| format!("the cell has no object `{text}`"))?
                .name
                .clone(),
        ),
        Type::Pose => named_pose(cell, text)?,
        Type::Record(_) => return Err(bad()),
    })
}

/// A value found by reference, made to fit `ty` (an integer where a number goes, a pose name
/// where a pose goes).
fn coerce(v: Value, ty: &Type, cell: &CellConfig) -> Result<Value, String> {
    match (v, ty) {
        (Value::Int(i), Type::Number) => Ok(Value::Num(i as f64)),
        (Value::Str(s), Type::Pose | Type::Object) => literal(&s, ty, cell),
        (v, _) => Ok(v),
    }
}

/// A mapping where a pose goes: `{xyz: [x, y, z], yaw_deg: a}`.
fn structured(node: &Node, ty: &Type) -> Result<Value, String> {
    let (Type::Pose, Some(m)) = (ty, node.as_mapping()) else {
        return Err(format!("expected {}", ty.name()));
    };
    let num = |n: &Node| -> Result<f64, String> {
        n.as_scalar()
            .and_then(|s| s.as_str().parse().ok())
            .ok_or_else(|| "a pose's numbers must be numbers".to_string())
    };
    let xyz: Vec<f64> = m
        .get_sequence("xyz")
        .ok_or("a pose needs xyz")?
        .iter()
        .map(num)
        .collect::<Result<_, _>>()?;
    let [x, y, z] = xyz[..] else {
        return Err("xyz must be three numbers".into());
    };
    let yaw = m.get_node("yaw_deg").map(num).transpose()?.unwrap_or(0.0);
    Ok(Value::Pose(Pose::top_down([x, y, z], yaw.to_radians())))
}

/// A primitive's arguments by name, with typed getters (the checker guarantees the types).
#[derive(Debug, Clone, Default)]
pub struct Args(pub BTreeMap<String, Value>);

impl Args {
    pub fn get(&self, name: &str) -> Option<&Value> {
        self.0.get(name)
    }

    pub fn num(&self, name: &str) -> f64 {
        match self.0.get(name) {
            Some(Value::Num(n)) => *n,
            Some(Value::Int(i)) => *i as f64,
            other => panic!("argument `{name}` is not a number: {other:?}"),
        }
    }

    pub fn opt_num(&self, name: &str) -> Option<f64> {
        self.0.contains_key(name).then(|| self.num(name))
    }

    pub fn int(&self, name: &str) -> i64 {
        match self.0.get(name) {
            Some(Value::Int(i)) => *i,
            other => panic!("argument `{name}` is not an integer: {other:?}"),
        }
    }

    pub fn opt_int(&self, name: &str) -> Option<i64> {
        self.0.contains_key(name).then(|| self.int(name))
    }

    pub fn str(&self, name: &str) -> &str {
        match self.0.get(name) {
            Some(Value::Str(s)) => s,
            other => panic!("argument `{name}` is not text: {other:?}"),
        }
    }

    pub fn opt_str(&self, name: &str) -> Option<&str> {
        self.0.contains_key(name).then(|| self.str(name))
    }

    pub fn pose(&self, name: &str) -> Pose {
        match self.0.get(name) {
            Some(Value::Pose(p)) => *p,
            other => panic!("argument `{name}` is not a pose: {other:?}"),
        }
    }
}
