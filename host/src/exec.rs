//! Running a checked program: each step's arguments are evaluated in its scope, a skill's
//! steps run in a scope of its parameters, a primitive runs natively. The first failure ends
//! the run with the place of every call that led to it (program line, then skill lines).

use crate::ctx::Ctx;
use crate::prims;
use crate::report::Timing;
use crate::value::{Args, Scope, eval, literal};
use skill_lang::diag::Report as Files;
use skill_lang::primitives::Signature;
use skill_lang::skill::SkillDef;
use skill_lang::syntax::Step;
use std::collections::BTreeMap;
use std::time::Instant;

#[derive(Debug, thiserror::Error)]
#[error("{place}: `{call}` failed: {message}")]
pub struct StepError {
    /// `file:line:column` of the call, innermost first, then the calls around it.
    pub place: String,
    pub call: String,
    pub message: String,
}

pub struct Runner<'a> {
    pub ctx: &'a mut Ctx,
    files: &'a Files,
    skills: BTreeMap<String, &'a SkillDef>,
    primitives: BTreeMap<String, Signature>,
}

impl<'a> Runner<'a> {
    pub fn new(ctx: &'a mut Ctx, files: &'a Files, skills: &'a [SkillDef]) -> Self {
        let primitives = skill_lang::primitives::all(Some(&ctx.config))
            .into_iter()
            .map(|s| (s.name.clone(), s))
            .collect();
        Self {
            ctx,
            files,
            skills: skills.iter().map(|s| (s.name.as_str().to_string(), s)).collect(),
            primitives,
        }
    }

    pub fn run(&mut self, steps: &[Step]) -> Result<(), StepError> {
        self.steps(steps, &mut Scope::default(), &[])
    }

    fn steps(&mut self, steps: &[Step], scope: &mut Scope, trail: &[String]) -> Result<(), StepError> {
        for step in steps {
            let name = step.call.as_str();
            let mut trail = trail.to_vec();
            trail.push(name.to_string());
            let fail = |message: String| StepError {
                place: self.files.place(step.call.span()),
                call: name.to_string(),
                message,
            };
            let result = if let Some(skill) = self.skills.get(name).copied() {
                let mut inner = self.skill_scope(skill, step, scope).map_err(fail)?;
                self.ctx
                    .report
                    .log(format!("{} {}", trail.join(" > "), inner.show()));
                self.steps(&skill.steps, &mut inner, &trail)
                    .map_err(|e| StepError {
                        place: format!("{} (called from {})", e.place, self.files.place(step.call.span())),
                        ..e
                    })?;
                None
            } else {
                let sig = &self.primitives[name];
                let args = self.primitive_args(sig, step, scope).map_err(fail)?;
                self.ctx
                    .report
                    .log(format!("{}{}", trail.join(" > "), show(&args)));
                let start = Instant::now();
                let at = self.ctx.report.elapsed_s();
                let out = prims::call(self.ctx, name, &args);
                self.ctx.report.timing(Timing {
                    step: trail.join(" > "),
                    start_s: at,
                    duration_s: start.elapsed().as_secs_f64(),
                    ok: out.is_ok(),
                });
                out.map_err(|e| fail(format!("{e:#}")))?
            };
            if let (Some(b), Some(v)) = (&step.bind, result) {
                scope.bind(b.as_str(), v);
            }
        }
        Ok(())
    }

    /// A skill's parameters: the call's arguments, or the defaults (which may refer to the
    /// parameters before them).
    fn skill_scope(&self, skill: &SkillDef, step: &Step, outer: &Scope) -> Result<Scope, String> {
        let cell = &self.ctx.config;
        let mut inner = Scope::default();
        for p in &skill.params {
            let given = step.with.iter().find(|(k, _)| k.as_str() == p.name.as_str());
            let v = match (given, &p.default) {
                (Some((_, node)), _) => eval(node, &p.ty, outer, cell),
                (None, Some(d)) => eval(d, &p.ty, &inner, cell),
                (None, None) => Err(format!("needs `{}`", p.name.as_str())),
            }
            .map_err(|e| format!("`{}`: {e}", p.name.as_str()))?;
            inner.bind(p.name.as_str(), v);
        }
        Ok(inner)
    }

    fn primitive_args(&self, sig: &Signature, step: &Step, scope: &Scope) -> Result<Args, String> {
        let cell = &self.ctx.config;
        let mut args = Args::default();
        for p in &sig.params {
            let given = step.with.iter().find(|(k, _)| k.as_str() == p.name);
            let v = match (given, &p.default) {
                (Some((_, node)), _) => eval(node, &p.ty, scope, cell),
                (None, Some(d)) => literal(d, &p.ty, cell),
                (None, None) if p.required => Err("is required".into()),
                (None, None) => continue,
            }
            .map_err(|e| format!("`{}`: {e}", p.name))?;
            args.0.insert(p.name.clone(), v);
        }
        Ok(args)
    }
}

fn show(args: &Args) -> String {
    if args.0.is_empty() {
        return String::new();
    }
    let parts: Vec<String> = args.0.iter().map(|(k, v)| format!("{k}: {v}")).collect();
    format!(" ({})", parts.join(", "))
}
