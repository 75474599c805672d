//! A shard's runs checked against the command they claim to be ([`check_run`]): the protocol
//! variant, the subgoal source, the rounds and every figure that follows from the map and the
//! curve, so a resealed shard whose runs were edited is refused rather than merged.

use crate::teach::driver::{steps_to_oracle, steps_to_stable_oracle, RunSummary};
use crate::teach::eval::{oracle_cost_mean, oracle_mean};
use crate::teach::experiment::Job;
use crate::teach::{Method, SubgoalSource};
use crate::world::World;

/// The oracle's figures of one map, computed once per merge.
#[derive(Debug, Clone, Copy)]
pub struct Oracle {
    /// [`oracle_mean`].
    pub steps: f64,
    /// [`oracle_cost_mean`].
    pub cost: f64,
}

impl Oracle {
    /// The oracle of `world`.
    pub fn of(world: &World) -> Self {
        Oracle {
            steps: oracle_mean(world),
            cost: oracle_cost_mean(world),
        }
    }
}

/// Why `run` is not what `job` (on a map with `oracle`) gives, if it is not: a protocol,
/// subgoal source or round count other than the command's, or a figure that disagrees with the
/// map or with the run's own curve.
pub fn check_run(run: &RunSummary, job: &Job, oracle: Oracle) -> Result<(), String> {
    let p = &job.protocol;
    if run.protocol != p.protocol {
        return Err(format!(
            "it ran protocol {}, but the command runs {}",
            run.protocol.name(),
            p.protocol.name()
        ));
    }
    let subgoals = if job.method == Method::HiIrl {
        p.subgoals
    } else {
        SubgoalSource::Map
    };
    if run.subgoals != subgoals {
        return Err(format!(
            "its subgoals are {}, but the command's are {}",
            run.subgoals.name(),
            subgoals.name()
        ));
    }
    let most = p.rounds + 1;
    if run.rounds == 0 || run.rounds > most || run.curve.len() != run.rounds {
        return Err(format!(
            "it trained {} rounds with {} curve points; the command trains 1 to {most}, one point each",
            run.rounds,
            run.curve.len()
        ));
    }
    figures(run, oracle)
}

/// The figures of `run` that follow from the map (`oracle`) and from its own cost curve.
fn figures(run: &RunSummary, oracle: Oracle) -> Result<(), String> {
    let points = run.curve.iter().chain(&run.cost_curve);
    if run.cost_curve.len() != run.curve.len()
        || points.clone().any(|&(_, v)| !v.is_finite() || v < 0.0)
        || !run.seconds.is_finite()
        || run.seconds < 0.0
    {
        return Err("its curves are not one finite, non-negative point per round".into());
    }
    let ratio = match run.cost_curve.last() {
        Some(&(_, c)) if oracle.cost > 0.0 => c / oracle.cost,
        _ => 0.0,
    };
    let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
    let agree = same(run.oracle_steps, oracle.steps)
        && same(run.oracle_cost, oracle.cost)
        && run.demo_steps_to_oracle == steps_to_oracle(&run.cost_curve, oracle.cost)
        && run.demo_steps_to_stable_oracle == steps_to_stable_oracle(&run.cost_curve, oracle.cost)
        && same(run.final_cost_ratio, ratio);
    if agree {
        Ok(())
    } else {
        Err(format!(
            "its figures (oracle {} steps, cost {}; to the oracle {:?}, stable {:?}; final ratio {}) are not what the map and its curve give",
            run.oracle_steps,
            run.oracle_cost,
            run.demo_steps_to_oracle,
            run.demo_steps_to_stable_oracle,
            run.final_cost_ratio
        ))
    }
}
