//! The passes, numpy in and out with the GIL released while they run: soft value iteration,
//! state visitation, MaxEnt IRL (one IRLFF round without failures) and the least-cost path.

use crate::arrays::{self, check_shape, matrix, vec_f64};
use crate::worlds::{learner_world, mdp_of};
use crate::{guard, value_error};
use hiirl::irl::irlff::{TrainConfig, Trainer};
use hiirl::irl::net::NetKind;
use hiirl::irl::PlannerConfig;
use hiirl::world::{Mdp, Trajectory};
use hiirl::Choice;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// The planner's settings with `gamma` and `tol` checked.
fn planner(gamma: f64, tol: f64, absorbing_goals: bool) -> PyResult<PlannerConfig> {
    if !(gamma > 0.0 && gamma < 1.0) {
        return Err(PyValueError::new_err(format!(
            "gamma must be between 0 and 1 (both excluded), got {gamma}"
        )));
    }
    if !(tol > 0.0 && tol.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "tol must be a finite number above 0, got {tol}"
        )));
    }
    Ok(PlannerConfig {
        gamma,
        vi_tol: tol,
        absorbing_goals,
        ..PlannerConfig::default()
    })
}

/// Soft value iteration's answer to Python: the values (n_states,) and the policy
/// (n_states, n_actions).
type ValuesPolicy<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

/// Soft (maximum causal entropy) value iteration: `V(s) = r(s) + log sum_a exp(gamma V(next[s, a]))`
/// (absorbing goals: every action stays), returning `(values, policy[state, action])`.
#[pyfunction]
#[pyo3(signature = (mdp, reward, gamma=0.98, tol=1e-4, absorbing_goals=true))]
pub fn soft_value_iteration<'py>(
    py: Python<'py>,
    mdp: &Bound<'py, PyAny>,
    reward: &Bound<'py, PyAny>,
    gamma: f64,
    tol: f64,
    absorbing_goals: bool,
) -> PyResult<ValuesPolicy<'py>> {
    let (m, _) = mdp_of(mdp)?;
    let r = arrays::floats(reward, "reward")?;
    check_shape("reward", &r.shape, &[m.n_states])?;
    let cfg = planner(gamma, tol, absorbing_goals)?;
    let plan = py.detach(|| guard(|| Ok(hiirl::irl::soft_value_iteration(&m, &r.data, &cfg))))?;
    if !plan.converged {
        return Err(PyValueError::new_err(format!(
            "soft value iteration did not converge in {} sweeps (a reward too large for gamma {gamma}?)",
            plan.sweeps
        )));
    }
    let n = m.n_states;
    Ok((
        vec_f64(py, plan.v),
        matrix(py, plan.policy, n, m.n_actions)?,
    ))
}

/// Discounted state-visitation frequencies `sum_t gamma^t P(s_t = s)` of `policy` from `start`
/// (a state, or an initial distribution over the states), to where `gamma^t` falls below 1e-6.
#[pyfunction]
#[pyo3(signature = (mdp, policy, start, gamma=0.98, absorbing_goals=true))]
pub fn state_visitation<'py>(
    py: Python<'py>,
    mdp: &Bound<'py, PyAny>,
    policy: &Bound<'py, PyAny>,
    start: &Bound<'py, PyAny>,
    gamma: f64,
    absorbing_goals: bool,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (m, _) = mdp_of(mdp)?;
    let n = m.n_states;
    let p = arrays::floats(policy, "policy")?;
    let k = m.n_actions;
    check_shape("policy", &p.shape, &[n, k])?;
    if let Some(i) = p.data.iter().position(|&x| x < 0.0) {
        return Err(PyValueError::new_err(format!(
            "policy must hold probabilities: policy[{}, {}] is {}",
            i / k,
            i % k,
            p.data[i]
        )));
    }
    let p0 = match start.extract::<i64>() {
        Ok(s) => {
            let s = arrays::state(s, n).map_err(|why| value_error(format!("start: {why}")))?;
            let mut p0 = vec![0.0; n];
            p0[s as usize] = 1.0;
            p0
        }
        Err(_) => {
            let d = arrays::floats(start, "start")?;
            check_shape("start (an initial distribution)", &d.shape, &[n])?;
            d.data
        }
    };
    let cfg = planner(gamma, 1e-4, absorbing_goals)?;
    let horizon = cfg.svf_horizon();
    let d = py.detach(|| {
        guard(|| {
            Ok(hiirl::irl::state_visitation(
                &m, &p.data, &cfg, &p0, horizon,
            ))
        })
    })?;
    Ok(vec_f64(py, d))
}

/// The trajectory through `states` (each step by the lowest action that makes it).
pub(crate) fn trajectory(mdp: &Mdp, states: &[u32], what: &str) -> PyResult<Trajectory> {
    let Some(&first) = states.first() else {
        return Err(PyValueError::new_err(format!(
            "{what} is empty: give at least its start"
        )));
    };
    let mut t = Trajectory::at(first);
    for (i, w) in states.windows(2).enumerate() {
        let Some(a) = mdp.successors(w[0]).iter().position(|&s| s == w[1]) else {
            return Err(PyValueError::new_err(format!(
                "{what}: no action leads from state {} to state {} (step {})",
                w[0],
                w[1],
                i + 1
            )));
        };
        t.push(mdp, a);
    }
    Ok(t)
}

/// A reward net's kind from its name, refused with the names there are.
pub(crate) fn net_kind(name: &str) -> PyResult<NetKind> {
    NetKind::from_name(name).ok_or_else(|| {
        PyValueError::new_err(format!(
            "unknown net `{name}`: use one of {}",
            NetKind::names()
        ))
    })
}

/// MaxEnt IRL: a reward (one per state) under which `demos` (lists of states) are likely,
/// learned by `iters` Adam steps of hiirl's IRLFF trainer without failures.
#[pyfunction]
#[pyo3(signature = (mdp, demos, net="tabular", iters=None, lr=None, seed=1, gamma=None))]
#[allow(clippy::too_many_arguments)]
pub fn maxent_irl<'py>(
    py: Python<'py>,
    mdp: &Bound<'py, PyAny>,
    demos: Vec<Bound<'py, PyAny>>,
    net: &str,
    iters: Option<usize>,
    lr: Option<f64>,
    seed: u64,
    gamma: Option<f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let kind = net_kind(net)?;
    let world = learner_world(mdp)?;
    let m = &world.mdp;
    if demos.is_empty() {
        return Err(PyValueError::new_err(
            "demos is empty: give at least one demonstration",
        ));
    }
    let demos = demos
        .iter()
        .enumerate()
        .map(|(i, d)| {
            let what = format!("demos[{i}]");
            trajectory(m, &arrays::states(d, &what, m.n_states)?, &what)
        })
        .collect::<PyResult<Vec<_>>>()?;
    let mut cfg = TrainConfig::for_world_net(&world, kind);
    cfg.iters = iters.unwrap_or(cfg.iters);
    cfg.lr = lr.unwrap_or(cfg.lr);
    cfg.planner.gamma = gamma.unwrap_or(cfg.planner.gamma);
    cfg.validate().map_err(value_error)?;
    py.detach(|| {
        guard(|| {
            let mut trainer = Trainer::new(&world, cfg, seed).map_err(value_error)?;
            trainer
                .train_round(&world.mdp, &demos, &[], None, |_| {})
                .map_err(value_error)?;
            Ok(trainer.reward().to_vec())
        })
    })
    .map(|r| vec_f64(py, r))
}

/// The least-cost path from `start` to any of `targets` (default: the goals) as a list of
/// states, as hiirl's automated expert gives it; `None` when none is reachable.
#[pyfunction]
#[pyo3(signature = (mdp, start, targets=None))]
pub fn shortest_path(
    mdp: &Bound<'_, PyAny>,
    start: i64,
    targets: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<Vec<u32>>> {
    let (m, _) = mdp_of(mdp)?;
    let start =
        arrays::state(start, m.n_states).map_err(|why| value_error(format!("start: {why}")))?;
    let targets = match targets {
        Some(t) => arrays::states(t, "targets", m.n_states)?,
        None => m.goals.clone(),
    };
    guard(|| Ok(hiirl::world::paths::shortest_path(&m, start, &targets).map(|t| t.states)))
}
