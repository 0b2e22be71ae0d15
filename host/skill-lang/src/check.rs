//! Resolving and type-checking steps: every call names a primitive or a skill, every argument
//! is a parameter of it with a value of its type, every `${...}` names something in scope.

use crate::diag::{Report, unknown_hint};
use crate::primitives::{Param, Signature};
use crate::skill::SkillDef;
use crate::syntax::Step;
use crate::types::{CellNames, Range, Type, check_literal};
use marked_yaml::Node;
use std::collections::BTreeMap;

/// Names in scope inside a skill or program: parameters, then results bound by earlier steps.
type Scope = Vec<(String, Type)>;

pub struct Checker<'a> {
    pub callables: BTreeMap<String, Signature>,
    pub names: CellNames,
    pub cell: Option<&'a cell_config::CellConfig>,
}

impl<'a> Checker<'a> {
    pub fn new(
        primitives: Vec<Signature>,
        skills: &[SkillDef],
        names: CellNames,
        cell: Option<&'a cell_config::CellConfig>,
    ) -> Self {
        let mut callables: BTreeMap<String, Signature> =
            primitives.into_iter().map(|s| (s.name.clone(), s)).collect();
        for s in skills {
            callables.insert(s.name.as_str().to_string(), skill_signature(s));
        }
        Self {
            callables,
            names,
            cell,
        }
    }

    /// A skill's body, with its parameters in scope; their defaults checked too.
    pub fn skill(&self, s: &SkillDef, report: &mut Report) {
        let mut scope = Scope::new();
        for p in &s.params {
            if let Some(d) = &p.default {
                self.value(d, &p.ty, &scope, report);
                in_range(d, p.name.as_str(), p.range.as_ref(), report);
            }
            scope.push((p.name.as_str().to_string(), p.ty.clone()));
        }
        self.steps(&s.steps, scope, report);
    }

    pub fn steps(&self, steps: &[Step], mut scope: Scope, report: &mut Report) {
        for step in steps {
            let name = step.call.as_str();
            let Some(sig) = self.callables.get(name) else {
                let hint = unknown_hint(name, self.callables.keys().map(String::as_str));
                report.at(step.call.span(), format!("no primitive or skill `{name}`"), hint);
                continue;
            };
            if sig.sim_only && self.cell.is_some_and(|c| c.sim.is_none()) {
                report.at(
                    step.call.span(),
                    format!("`{name}` runs only against a simulated cell, and this cell is not one"),
                    None,
                );
            }
            for (k, v) in &step.with {
                match sig.params.iter().find(|p| p.name == k.as_str()) {
                    Some(p) => {
                        self.value(v, &p.ty, &scope, report);
                        in_range(v, &p.name, p.range.as_ref(), report);
                    }
                    None => {
                        let hint = unknown_hint(k.as_str(), sig.params.iter().map(|p| p.name.as_str()));
                        report.at(
                            k.span(),
                            format!("`{name}` has no parameter `{}`", k.as_str()),
                            hint,
                        );
                    }
                }
            }
            for p in sig.params.iter().filter(|p| p.required) {
                if !step.with.iter().any(|(k, _)| k.as_str() == p.name) {
                    report.at(
                        step.call.span(),
                        format!("`{name}` needs `{}` ({})", p.name, p.ty.name()),
                        None,
                    );
                }
            }
            if let Some(b) = &step.bind {
                match &sig.result {
                    Some(r) => scope.push((b.as_str().to_string(), r.clone())),
                    None => report.at(b.span(), format!("`{name}` has no result to bind"), None),
                }
            }
        }
    }

    /// A value for a parameter of type `want`: a literal, or `${...}` references.
    fn value(&self, node: &Node, want: &Type, scope: &Scope, report: &mut Report) {
        let Some(s) = node.as_scalar() else {
            return check_literal(node, want, &self.names, report);
        };
        let refs = match references(s.as_str()) {
            Ok(r) => r,
            Err(e) => return report.at(node.span(), e, None),
        };
        if refs.is_empty() {
            return check_literal(node, want, &self.names, report);
        }
        let whole = refs.len() == 1 && s.as_str().trim() == format!("${{{}}}", refs[0]);
        for r in &refs {
            match self.lookup(r, scope) {
                Err(hint) => report.at(node.span(), format!("`${{{r}}}` names nothing in scope"), hint),
                Ok(ty) if whole && !ty.fits(want) => report.at(
                    node.span(),
                    format!("`${{{r}}}` is {}, expected {}", ty.name(), want.name()),
                    None,
                ),
                Ok(Type::Record(_)) => report.at(
                    node.span(),
                    format!("`${{{r}}}` is a whole result; name one of its fields"),
                    None,
                ),
                Ok(_) if !whole && !Type::String.fits(want) => report.at(
                    node.span(),
                    format!("text with `${{...}}` in it is a string, expected {}", want.name()),
                    None,
                ),
                Ok(_) => {}
            }
        }
    }

    /// The type of `a.b.c`: a parameter or bound result of this scope, or a field of the cell.
    fn lookup(&self, path: &str, scope: &Scope) -> Result<Type, Option<String>> {
        let mut parts = path.split('.');
        let head = parts.next().unwrap_or_default();
        if head == "cell" {
            let rest: Vec<&str> = parts.collect();
            return cell_field(&rest, self.cell);
        }
        let Some((_, mut ty)) = scope.iter().rev().find(|(n, _)| n == head).cloned() else {
            let names = scope.iter().map(|(n, _)| n.as_str()).chain(["cell"]);
            return Err(unknown_hint(head, names));
        };
        for field in parts {
            let Type::Record(fields) = &ty else {
                return Err(Some(format!("`{head}` has no fields")));
            };
            match fields.iter().find(|(n, _)| n == field) {
                Some((_, t)) => ty = t.clone(),
                None => return Err(unknown_hint(field, fields.iter().map(|(n, _)| n.as_str()))),
            }
        }
        Ok(ty)
    }
}

/// A literal number outside the parameter's range, reported where it is written. (What a
/// skill passes on to a primitive is checked with the values a program gives it: crate::ranges.)
fn in_range(node: &Node, param: &str, range: Option<&Range>, report: &mut Report) {
    let (Some(range), Some(text)) = (range, node.as_scalar().map(|s| s.as_str())) else {
        return;
    };
    if let Ok(v) = text.trim().parse::<f64>()
        && v.is_finite()
        && !range.contains(v)
    {
        report.at(
            node.span(),
            format!("`{param}` is {text}, outside its range: {}", range.describe()),
            None,
        );
    }
}

fn cell_field(path: &[&str], cell: Option<&cell_config::CellConfig>) -> Result<Type, Option<String>> {
    let fields = ["id", "hover_height", "table.height", "poses.<name>"];
    match path {
        ["id"] => Ok(Type::String),
        ["hover_height"] | ["table", "height"] => Ok(Type::Number),
        ["poses", name] => match cell {
            Some(c) if !c.poses.contains_key(*name) => {
                Err(unknown_hint(name, c.poses.keys().map(String::as_str)))
            }
            _ => Ok(Type::Pose),
        },
        _ => Err(unknown_hint(&path.join("."), fields)),
    }
}

/// Skills that call themselves, directly or through others: reported at a call that closes
/// the loop.
pub fn cycles(skills: &[SkillDef], report: &mut Report) {
    let calls: BTreeMap<&str, Vec<&Step>> = skills
        .iter()
        .map(|s| {
            (
                s.name.as_str(),
                s.steps
                    .iter()
                    .filter(|st| skills.iter().any(|k| k.name.as_str() == st.call.as_str()))
                    .collect(),
            )
        })
        .collect();
    for start in calls.keys() {
        // Depth-first from `start`; a call back to it is a loop.
        let mut stack: Vec<(&str, Vec<&str>)> = vec![(start, vec![start])];
        let mut seen = std::collections::BTreeSet::new();
        while let Some((at, path)) = stack.pop() {
            for st in &calls[at] {
                let to = st.call.as_str();
                if to == *start {
                    let mut chain = path.clone();
                    chain.push(to);
                    report.at(
                        st.call.span(),
                        format!("skills call each other in a loop: {}", chain.join(" -> ")),
                        None,
                    );
                    return;
                }
                if seen.insert(to) {
                    let mut next = path.clone();
                    next.push(to);
                    stack.push((to, next));
                }
            }
        }
    }
}

/// The `${...}` references in a value, in order.
pub fn references(text: &str) -> Result<Vec<String>, String> {
    let mut out = vec![];
    let mut rest = text;
    while let Some(start) = rest.find("${") {
        let after = &rest[start + 2..];
        let Some(end) = after.find('}') else {
            return Err(format!("`${{` without a closing `}}` in `{text}`"));
        };
        let name = after[..end].trim();
        if name.is_empty() || !name.split('.').all(crate::syntax::is_name) {
            return Err(format!("`${{{name}}}` is not a name or a.b path"));
        }
        out.push(name.to_string());
        rest = &after[end + 1..];
    }
    Ok(out)
}

fn skill_signature(s: &SkillDef) -> Signature {
    Signature {
        name: s.name.as_str().to_string(),
        doc: s.doc.clone(),
        params: s
            .params
            .iter()
            .map(|p| Param {
                name: p.name.as_str().to_string(),
                ty: p.ty.clone(),
                required: p.default.is_none(),
                default: p
                    .default
                    .as_ref()
                    .map(|d| d.as_scalar().map_or("…".into(), |s| s.as_str().to_string())),
                doc: p.doc.clone(),
                range: p.range.clone(),
            })
            .collect(),
        result: None,
        sim_only: false,
    }
}

#[cfg(test)]
mod tests {
    use super::references;

    #[test]
    fn references_are_found_and_malformed_ones_refused() {
        assert_eq!(references("${a} and ${b.c}").unwrap(), ["a", "b.c"]);
        assert!(references("plain").unwrap().is_empty());
        assert!(references("${open").is_err());
        assert!(references("${a b}").is_err());
    }
}
