//! Behaviours: a name resolved to a built-in or an agent executable, the parameters an agent
//! gets (its own keys, then `[Behaviour]`, then the behaviour's defaults), where a built-in
//! may run, and the `[Behaviour]` keys no agent took.

use super::bounds;
use super::context::{At, Ctx};
use super::keys::Keys;
use crate::MissionError;
use crate::document::{Entry, Section};
use crate::values;
use model::mission::{ParamKind, ParamSpec, ParamValue, RunsOn};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// An agent's behaviour parameters by name.
pub type Params = BTreeMap<String, ParamValue>;

/// A behaviour as the mission names it.
#[derive(Clone)]
pub enum Behaviour {
    /// A built-in behaviour, with the parameters it takes.
    Builtin(&'static [ParamSpec]),
    /// A user's agent executable, its path resolved against the mission's folder.
    Executable(PathBuf),
}

/// The behaviour `name`, written at `at`: a path when it contains `/` or ends in `.py` (an
/// executable file, or a Python behaviour file), else a built-in name.
pub fn named_behaviour(ctx: &Ctx, at: At, name: &str) -> Result<Behaviour, MissionError> {
    if name.contains('/') || model::mission::is_python_path(name) {
        return executable(ctx, at, name).map(Behaviour::Executable);
    }
    ctx.catalog
        .params_of(name)
        .map(Behaviour::Builtin)
        .ok_or_else(|| MissionError::UnknownBehaviour {
            file: ctx.file.to_string(),
            line: at.line,
            section: at.section.to_string(),
            key: at.key.to_string(),
            behaviour: name.to_string(),
            known: ctx.catalog.names().join(", "),
        })
}

/// The agent executable at `name`, refused unless it is a file someone may run (a Python
/// file need only be readable: the interpreter runs it).
fn executable(ctx: &Ctx, at: At, name: &str) -> Result<PathBuf, MissionError> {
    use std::os::unix::fs::PermissionsExt;
    let path = ctx.path(name);
    let python = model::mission::is_python_path(name);
    let bad = |problem: &str| {
        let (file, line, section, key, path, problem) = (
            ctx.file.to_string(),
            at.line,
            at.section.to_string(),
            at.key.to_string(),
            path.display().to_string(),
            problem.to_string(),
        );
        if python {
            MissionError::BadPythonBehaviour {
                file,
                line,
                section,
                key,
                path,
                problem,
            }
        } else {
            MissionError::BadExecutable {
                file,
                line,
                section,
                key,
                path,
                problem,
            }
        }
    };
    let meta = std::fs::metadata(&path).map_err(|e| bad(&format!("cannot be read: {e}")))?;
    if !meta.is_file() {
        return Err(bad("is not a file"));
    }
    if python {
        return std::fs::File::open(&path)
            .map(|_| path.clone())
            .map_err(|e| bad(&format!("cannot be read: {e}")));
    }
    if meta.permissions().mode() & 0o111 == 0 {
        return Err(bad("is not executable"));
    }
    Ok(path)
}

/// A built-in behaviour's parameter of `kind`, written at `at`.
pub fn typed_param(
    ctx: &Ctx,
    at: At,
    kind: ParamKind,
    value: &str,
) -> Result<ParamValue, MissionError> {
    match kind {
        ParamKind::Bool => ctx.boolean(at, value).map(ParamValue::Bool),
        ParamKind::Number => ctx
            .in_range(at, value, bounds::PARAM_NUMBER, "a number")
            .map(ParamValue::Number),
        ParamKind::PositiveNumber => ctx
            .in_range(at, value, bounds::PARAM_POSITIVE, "a positive number")
            .map(ParamValue::Number),
        ParamKind::Points => {
            let range = bounds::COORDINATE_M;
            values::points3(value)
                .filter(|points| points.iter().flatten().all(|x| range.contains(*x)))
                .map(ParamValue::Points)
                .ok_or_else(|| {
                    let expected = "points 'x y z, x y z, ...' in metres";
                    ctx.out_of_range(at, expected, value, &format!("{range} each"))
                })
        }
    }
}

/// A value for a user's executable, which declares no types: typed when it reads as one,
/// else text.
fn inferred_param(value: &str) -> ParamValue {
    if let Some(b) = values::boolean(value) {
        ParamValue::Bool(b)
    } else if let Some(x) = values::number(value) {
        ParamValue::Number(x)
    } else if let Some(p) = values::points3(value) {
        ParamValue::Points(p)
    } else {
        ParamValue::Text(value.to_string())
    }
}

/// One agent's behaviour and where its keys stand: what [`Behaviours::take`] works on.
pub struct AgentBehaviour<'a> {
    /// The agent's keys: its `[UavAgents]` entry, or `[BaseStation]`.
    pub keys: &'a Keys<'a>,
    /// The keys of the agent itself; every other key is a behaviour parameter.
    pub core_keys: &'a [&'a str],
    /// The behaviour's name, as the agent's spec will hold it.
    pub name: &'a str,
    /// The behaviour.
    pub behaviour: &'a Behaviour,
    /// The kind of agent, for the built-ins that run only on one.
    pub role: RunsOn,
}

impl<'a> AgentBehaviour<'a> {
    /// The keys that are behaviour parameters, in file order.
    fn own(&self) -> impl Iterator<Item = &(&'a str, &'a Entry)> {
        let core = self.core_keys;
        self.keys
            .fields
            .iter()
            .filter(move |(f, _)| !core.iter().any(|k| k.eq_ignore_ascii_case(f)))
    }
}

/// `[Behaviour]`, the parameters' defaults for every agent, and what the agents took from
/// it: a key that no agent's behaviour takes is a typo, refused once every agent is read.
pub struct Behaviours<'a> {
    /// The section, when the mission has one.
    section: Option<&'a Section>,
    /// The keys (lowercase) some agent took.
    used: Vec<String>,
    /// True once an agent runs an executable: it takes every key, so none is refused.
    any_executable: bool,
    /// The behaviour of each agent read, to list the keys they take.
    names: Vec<String>,
}

impl<'a> Behaviours<'a> {
    /// Nothing taken yet from `section`.
    pub fn new(section: Option<&'a Section>) -> Self {
        Self {
            section,
            used: Vec::new(),
            any_executable: false,
            names: Vec::new(),
        }
    }

    /// The default written for `param`, with its section.
    pub fn default_of(&self, param: &str) -> Option<(&'a Section, &'a Entry)> {
        let section = self.section?;
        section.get(param).map(|e| (section, e))
    }

    /// The agent's parameters, and its executable's path for a user's behaviour; refuses a
    /// built-in on the wrong kind of agent.
    pub fn take(
        &mut self,
        ctx: &Ctx,
        agent: &AgentBehaviour,
    ) -> Result<(Params, Option<String>), MissionError> {
        let taken = match agent.behaviour {
            Behaviour::Builtin(specs) => (self.builtin_params(ctx, agent, specs)?, None),
            Behaviour::Executable(path) => (
                self.executable_params(agent),
                Some(path.display().to_string()),
            ),
        };
        self.any_executable |= taken.1.is_some();
        check_role(ctx, agent)?;
        self.names.push(agent.name.to_string());
        Ok(taken)
    }

    /// A built-in's parameters: every own key must be one of them.
    fn builtin_params(
        &mut self,
        ctx: &Ctx,
        agent: &AgentBehaviour,
        specs: &[ParamSpec],
    ) -> Result<Params, MissionError> {
        let known: Vec<&str> = agent
            .core_keys
            .iter()
            .copied()
            .chain(specs.iter().map(|s| s.name))
            .collect();
        agent.keys.refuse_unknown(ctx, &known)?;
        let mut params = Params::new();
        for spec in specs {
            if let Some(value) = self.builtin_param(ctx, agent, spec)? {
                params.insert(spec.name.to_string(), value);
            }
        }
        Ok(params)
    }

    /// One parameter: the agent's key, else `[Behaviour]`'s, else the behaviour's default;
    /// `None` for an optional one without a default (written as an empty default).
    fn builtin_param(
        &mut self,
        ctx: &Ctx,
        agent: &AgentBehaviour,
        spec: &ParamSpec,
    ) -> Result<Option<ParamValue>, MissionError> {
        let keys = agent.keys;
        if let Some((_, entry)) = agent.own().find(|(f, _)| f.eq_ignore_ascii_case(spec.name)) {
            return typed_param(ctx, keys.at(entry), spec.kind, &entry.value).map(Some);
        }
        if let Some((section, entry)) = self.default_of(spec.name) {
            self.used.push(entry.key.to_lowercase());
            return typed_param(ctx, At::of(section, entry), spec.kind, &entry.value).map(Some);
        }
        match spec.default {
            Some("") => Ok(None),
            Some(default) => {
                let at = At {
                    section: "Behaviour",
                    key: spec.name,
                    line: keys.line,
                };
                typed_param(ctx, at, spec.kind, default).map(Some)
            }
            None => Err(keys.missing(
                ctx,
                spec.name,
                &format!(
                    "{} (required by behaviour '{}'; or set it in [Behaviour])",
                    spec.doc, agent.name
                ),
            )),
        }
    }

    /// An executable's parameters: every `[Behaviour]` key, then the agent's own over them.
    fn executable_params(&self, agent: &AgentBehaviour) -> Params {
        let defaults = self.section.iter().flat_map(|s| &s.entries);
        let defaults = defaults.map(|e| (e.key.as_str(), e));
        defaults
            .chain(agent.own().copied())
            .map(|(key, e)| (key.to_string(), inferred_param(&e.value)))
            .collect()
    }

    /// Refuses the first `[Behaviour]` key no agent took, listing the keys their behaviours
    /// take.
    pub fn refuse_unused(&self, ctx: &Ctx) -> Result<(), MissionError> {
        let Some(section) = self.section else {
            return Ok(());
        };
        if self.any_executable {
            return Ok(());
        }
        let Some(entry) = section
            .entries
            .iter()
            .find(|e| !self.used.contains(&e.key.to_lowercase()))
        else {
            return Ok(());
        };
        let mut expected: Vec<&str> = Vec::new();
        for name in ctx.catalog.names() {
            let used = self.names.iter().any(|b| b == name);
            if let (true, Some(specs)) = (used, ctx.catalog.params_of(name)) {
                expected.extend(specs.iter().map(|s| s.name));
            }
        }
        expected.sort();
        expected.dedup();
        Err(ctx.unknown_key(At::of(section, entry), &expected))
    }
}

/// Refuses a built-in behaviour on the wrong kind of agent.
fn check_role(ctx: &Ctx, agent: &AgentBehaviour) -> Result<(), MissionError> {
    let Behaviour::Builtin(_) = agent.behaviour else {
        return Ok(());
    };
    let runs_on = ctx.catalog.runs_on(agent.name);
    if runs_on == RunsOn::Both || runs_on == agent.role {
        return Ok(());
    }
    let keys = agent.keys;
    let key = format!("{}behaviour", keys.prefix());
    let line = keys.section.get(&key).map_or(keys.line, |e| e.line);
    Err(MissionError::WrongRole {
        file: ctx.file.to_string(),
        line,
        section: keys.section.name.clone(),
        behaviour: agent.name.to_string(),
        runs_on: match runs_on {
            RunsOn::Uav => "UAVs".to_string(),
            _ => "the base station".to_string(),
        },
    })
}
