//! Numbers a program hands to a primitive through its skills: `{call: pick, with: {lift_m: 50}}`
//! passes the type check (50 is a number) and would lift the block 50 m, so every value a
//! primitive will receive is checked against the primitive's range, and a bad one reported
//! where it was written, with the skill parameter that carries it.

use crate::artifacts::primitive_calls;
use crate::diag::Report;
use crate::primitives::Signature;
use crate::skill::SkillDef;
use crate::syntax::Step;
use std::collections::BTreeMap;

pub fn check(
    steps: &[Step],
    skills: &[SkillDef],
    primitives: &BTreeMap<String, Signature>,
    report: &mut Report,
) {
    let mut said = Vec::new();
    for call in primitive_calls(steps, skills) {
        let Some(sig) = primitives.get(&call.primitive) else {
            continue;
        };
        for p in &sig.params {
            let (Some(range), Some(value), Some(w)) =
                (&p.range, call.args.get(&p.name), call.written.get(&p.name))
            else {
                continue;
            };
            // Written at the primitive's own call: the checker has reported it there.
            let Some(through) = &w.through else { continue };
            let Ok(v) = value.parse::<f64>() else { continue };
            // Outside the skill's own range: reported there already, once is enough.
            if range.contains(v) || report.has_problem_at(&w.at) {
                continue;
            }
            let message = format!(
                "{value} goes through {through} to `{}`'s `{}`, which takes {}",
                call.primitive,
                p.name,
                range.describe()
            );
            if !said.contains(&(w.at, message.clone())) {
                said.push((w.at, message.clone()));
                report.at(&w.at, message, None);
            }
        }
    }
}
