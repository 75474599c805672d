//! The loop from Python: `replay` (the automated teacher, the same summary as `hiirl replay
//! --json`) and `teach` (a Python callable answers each request, through [`PyTeacher`]).

use crate::arrays;
use crate::passes::{net_kind, trajectory};
use crate::worlds::world_from;
use crate::{guard, value_error};
use hiirl::irl::optimal::Act;
use hiirl::irl::Solver;
use hiirl::teach::config::{Ask, AttemptStarts, ProtocolVariant, ROUNDS, VOLUNTEER};
use hiirl::teach::driver::{describe_need, Run, RunError};
use hiirl::teach::experiment::Overrides;
use hiirl::teach::imperfect::TeacherKind;
use hiirl::teach::protocol::Giver;
use hiirl::teach::settings::subgoals_flag;
use hiirl::world::limits;
use hiirl::world::{Teachable, World};
use hiirl::{Answer, Choice, Method, Need, Teacher};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::ops::RangeInclusive;

/// A method from its name, refused with the names there are.
fn method_of(name: &str) -> PyResult<Method> {
    Method::from_name(name).ok_or_else(|| {
        PyValueError::new_err(format!(
            "unknown method `{name}`: use one of {}",
            Method::names()
        ))
    })
}

/// A setting's integer, refused unless in `range` (the flag's own range on the command line).
fn int_in(key: &str, v: &Bound<'_, PyAny>, range: RangeInclusive<usize>) -> PyResult<usize> {
    let n: i64 = v
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("setting `{key}` takes an integer")))?;
    match usize::try_from(n) {
        Ok(n) if range.contains(&n) => Ok(n),
        _ => Err(PyValueError::new_err(format!(
            "setting `{key}` = {n} is out of range: it must be from {} to {}",
            range.start(),
            range.end()
        ))),
    }
}

/// A setting's number, checked as its flag checks it.
fn float_in(
    key: &str,
    v: &Bound<'_, PyAny>,
    check: impl Fn(f64) -> Result<(), String>,
) -> PyResult<f64> {
    let x: f64 = v
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("setting `{key}` takes a number")))?;
    check(x).map_err(|why| value_error(format!("setting `{key}`: {why}")))?;
    Ok(if x == 0.0 { 0.0 } else { x })
}

/// A setting's named choice, by the flag's names (`protocol="paper"`).
fn choice_of<T: Choice>(key: &str, v: &Bound<'_, PyAny>) -> PyResult<T> {
    let name: String = v.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "setting `{key}` takes a name: one of {}",
            T::names()
        ))
    })?;
    T::from_name(&name).ok_or_else(|| {
        PyValueError::new_err(format!(
            "setting `{key}`: unknown `{name}`: use one of {}",
            T::names()
        ))
    })
}

/// The run settings (`replay`'s flags over the map's: `rounds`, `iters`, `lr`, `protocol`,
/// ...) from Python's keyword arguments, by the flags' names (`_` for `-`) and values, each
/// checked in its flag's range; an unknown name is refused with the list.
fn overrides(settings: Option<&Bound<'_, PyDict>>) -> PyResult<Overrides> {
    let mut o = Overrides::default();
    let Some(settings) = settings else {
        return Ok(o);
    };
    for (k, v) in settings.iter() {
        let key: String = k.extract()?;
        let v = &v;
        match key.as_str() {
            "rounds" => o.rounds = Some(int_in(&key, v, ROUNDS)?),
            "step_thr" => {
                o.step_thr = Some(int_in(&key, v, 0..=limits::MAX_STEP_THR as usize)? as u32)
            }
            "iters" => o.iters = Some(int_in(&key, v, limits::MIN_ITERS..=limits::MAX_ITERS)?),
            "volunteer" => o.volunteer = Some(int_in(&key, v, VOLUNTEER)?),
            "lambda" => o.lambda = Some(float_in(&key, v, limits::check_lambda)?),
            "lambda_min" => {
                o.lambda_min = Some(float_in(&key, v, |x| {
                    limits::check_lambda_min(x, f64::MAX)
                })?)
            }
            "lr" => o.lr = Some(float_in(&key, v, limits::check_lr)?),
            "attempt_starts" => o.attempt_starts = Some(choice_of::<AttemptStarts>(&key, v)?),
            "solver" => o.solver = Some(choice_of::<Solver>(&key, v)?),
            "protocol" => o.protocol = Some(choice_of::<ProtocolVariant>(&key, v)?),
            "act" => o.act = Some(choice_of::<Act>(&key, v)?),
            "ask" => o.ask = Some(choice_of::<Ask>(&key, v)?),
            "subgoals" => {
                let name: String = v.extract().map_err(|_| {
                    PyTypeError::new_err("setting `subgoals` takes a name (`map`, `every:3`, ...)")
                })?;
                o.subgoals = Some(subgoals_flag(&name).map_err(value_error)?);
            }
            _ => {
                let names: Vec<&str> = o.values().into_iter().map(|(id, _)| id).collect();
                return Err(PyValueError::new_err(format!(
                    "unknown run setting `{key}`: use one of {}",
                    names.join(", ")
                )));
            }
        }
    }
    Ok(o)
}

/// A run of `method` on `world` as `hiirl replay` makes it: the settings over the map's, the
/// net by `--net`'s default when `net` is `None`.
fn new_run(
    world: &World,
    method: &str,
    net: Option<&str>,
    seed: u64,
    over: &Overrides,
) -> PyResult<Run> {
    let method = method_of(method)?;
    let net = net.map(net_kind).transpose()?;
    let net = over.net_or_default(net, std::slice::from_ref(world));
    let (pcfg, tcfg) = over.configs(world, net).map_err(value_error)?;
    Run::new(world, method, pcfg, tcfg, seed).map_err(value_error)
}

/// The run's summary as `replay --json` prints it, as a Python dict.
fn summary_dict<'py>(py: Python<'py>, world: &World, run: &Run) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(&run.summary(world)).map_err(value_error)?;
    py.import("json")?.call_method1("loads", (text,))
}

/// Run HI-IRL (or a baseline) to the end with an automated teacher: the same run, and the
/// same summary, as `hiirl replay --map ... --json` with the same flags.
#[pyfunction]
#[pyo3(signature = (map_or_world, method="hiirl", net=None, seed=1, teacher="expert", **settings))]
pub fn replay<'py>(
    py: Python<'py>,
    map_or_world: &Bound<'py, PyAny>,
    method: &str,
    net: Option<&str>,
    seed: u64,
    teacher: &str,
    settings: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let world = world_from(map_or_world)?;
    let over = overrides(settings)?;
    let kind = TeacherKind::parse(teacher).map_err(value_error)?;
    let run = guard(|| Ok(new_run(&world, method, net, seed, &over)?.with_teacher(kind)))?;
    let run = py.detach(|| {
        guard(|| {
            let mut run = run;
            run.run_own(&world, None, &mut |_| {})
                .map_err(value_error)?;
            Ok(run)
        })
    })?;
    summary_dict(py, &world, &run)
}

/// A [`Teacher`] over a Python callable: it gets each request as a dict and answers with a
/// list of states (`None`: it cannot). An exception it raises is kept and re-raised once the
/// run stops.
struct PyTeacher<'py> {
    callable: Bound<'py, PyAny>,
    error: Option<PyErr>,
}

impl PyTeacher<'_> {
    /// The request as Python sees it: `kind` (`full_demo`, `partial_demo`, `subgoals`), `start`,
    /// `subgoal` (a partial demonstration's target, `None`: any goal), `text` (in words) and,
    /// for a partial one, the agent's failed `attempt` and its `round`.
    fn need_dict<'py>(
        &self,
        py: Python<'py>,
        world: &dyn Teachable,
        need: &Need,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("text", describe_need(world, need))?;
        match need {
            Need::FullDemo { from } => {
                d.set_item("kind", "full_demo")?;
                d.set_item("start", *from)?;
                d.set_item("subgoal", py.None())?;
            }
            Need::PartialDemo(req) => {
                d.set_item("kind", "partial_demo")?;
                d.set_item("start", req.from)?;
                d.set_item("subgoal", req.to)?;
                d.set_item("attempt", req.attempt.states.clone())?;
                d.set_item("round", req.round)?;
            }
            Need::Subgoals => d.set_item("kind", "subgoals")?,
            Need::Train | Need::Done => d.set_item("kind", "none")?,
        }
        Ok(d)
    }

    /// Ask the callable and read its answer.
    fn ask(&self, world: &dyn Teachable, need: &Need) -> PyResult<Option<Answer>> {
        let py = self.callable.py();
        let reply = self.callable.call1((self.need_dict(py, world, need)?,))?;
        if reply.is_none() {
            return Ok(None);
        }
        let n = world.mdp().n_states;
        Ok(Some(match need {
            Need::Subgoals => {
                Answer::Subgoals(arrays::states(&reply, "the teacher's subgoals", n)?)
            }
            _ => {
                let what = "the teacher's demonstration";
                let states = arrays::states(&reply, what, n)?;
                Answer::Demo(trajectory(world.mdp(), &states, what)?, Giver::Person)
            }
        }))
    }
}

impl Teacher for PyTeacher<'_> {
    fn answer(&mut self, world: &dyn Teachable, need: &Need) -> Option<Answer> {
        if self.error.is_some() {
            return None;
        }
        match self.ask(world, need) {
            Ok(a) => a,
            Err(e) => {
                self.error = Some(e);
                None
            }
        }
    }
}

/// Run HI-IRL (or a baseline) to the end with `teacher(need) -> answer` answering every
/// demonstration and subgoal request (the GIL is held throughout: the callable runs between
/// training rounds); returns the summary `replay` gives.
#[pyfunction]
#[pyo3(signature = (world, teacher, method="hiirl", net=None, seed=1, **settings))]
pub fn teach<'py>(
    py: Python<'py>,
    world: &Bound<'py, PyAny>,
    teacher: &Bound<'py, PyAny>,
    method: &str,
    net: Option<&str>,
    seed: u64,
    settings: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    if !teacher.is_callable() {
        return Err(PyTypeError::new_err(
            "teacher must be a callable: teacher(need: dict) -> list of states or None",
        ));
    }
    let world = world_from(world)?;
    let over = overrides(settings)?;
    let mut run = guard(|| new_run(&world, method, net, seed, &over))?;
    let mut t = PyTeacher {
        callable: teacher.clone(),
        error: None,
    };
    let out = guard(|| Ok(run.run(&world, &mut t, None, &mut |_| {})))?;
    if let Some(e) = t.error {
        return Err(e);
    }
    match out {
        Ok(()) => summary_dict(py, &world, &run),
        Err(RunError::Teacher(what)) => Err(PyRuntimeError::new_err(format!(
            "the teacher gave no answer (None) to a request for {what}"
        ))),
        Err(e) => Err(value_error(e)),
    }
}
