//! Imperfect automated teachers: an epsilon-noisy expert and a Boltzmann-rational one.
//!
//! [`TeacherKind`] names a teacher (`expert`, `noisy:EPS`, `boltzmann:BETA`; the same text on the
//! command line, in saves and in results.json) and [`TeacherKind::build`] makes a [`Teacher`] of
//! it from a seed. Every demonstration moves through the MDP's next-state table (never through a
//! wall) and ends at its target; a walk that wanders too long finishes on the expert's path (see
//! [`walk_cap`]). The cost-to-go the teachers follow is a [`CostToGo`]: by default the MDP's
//! entry costs ([`EntryCost`], Dijkstra), which on a unit-cost map is the step distance.

use super::protocol::{Answer, Giver, Need};
use super::teacher::{AutoExpert, Teacher};
use crate::world::limits::short_float;
use crate::world::{paths, Mdp, StateId, Target, Teachable, Trajectory};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Which automated teacher answers the protocol.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum TeacherKind {
    /// Today's automated expert: shortest paths, lowest action on ties ([`AutoExpert`]).
    #[default]
    Expert,
    /// With probability `eps` a uniformly random move, otherwise the expert's.
    Noisy {
        /// Probability of a random move per step, in `[0, 1]`.
        eps: f64,
    },
    /// Moves sampled with probability proportional to `exp(-beta * cost-to-go of the next state)`.
    Boltzmann {
        /// Rationality: finite and greater than 0 (large: the expert).
        beta: f64,
    },
}

/// The allowed forms, for error messages and help texts.
pub const TEACHER_FORMS: &str =
    "expert, noisy:EPS (0 <= EPS <= 1) or boltzmann:BETA (BETA a finite number > 0)";

/// A teacher description that does not parse.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown teacher `{input}`{why}: use {TEACHER_FORMS}")]
pub struct TeacherParseError {
    input: String,
    why: String,
}

impl TeacherKind {
    /// The text form (`expert`, `noisy:0.3`, `boltzmann:2`), which [`TeacherKind::parse`] reads
    /// back exactly (Rust's shortest round-trip float formatting).
    pub fn name(&self) -> String {
        match self {
            TeacherKind::Expert => "expert".into(),
            TeacherKind::Noisy { eps } => format!("noisy:{}", short_float(*eps)),
            TeacherKind::Boltzmann { beta } => format!("boltzmann:{}", short_float(*beta)),
        }
    }

    /// Parse `expert`, `noisy:EPS` (0 <= EPS <= 1) or `boltzmann:BETA` (finite, > 0).
    pub fn parse(s: &str) -> Result<Self, TeacherParseError> {
        let fail = |why: &str| TeacherParseError {
            input: s.to_string(),
            why: why.to_string(),
        };
        let number = |v: &str| {
            v.trim()
                .parse::<f64>()
                .map_err(|_| fail(&format!(" (`{v}` is not a number)")))
        };
        match s.trim().split_once(':') {
            None if s.trim() == "expert" => Ok(TeacherKind::Expert),
            Some(("noisy", v)) => {
                let eps = number(v)?;
                if (0.0..=1.0).contains(&eps) {
                    // `-0` is `0`: one teacher, one name.
                    let eps = if eps == 0.0 { 0.0 } else { eps };
                    Ok(TeacherKind::Noisy { eps })
                } else {
                    Err(fail(" (EPS must be from 0 to 1)"))
                }
            }
            Some(("boltzmann", v)) => {
                let beta = number(v)?;
                if beta.is_finite() && beta > 0.0 {
                    Ok(TeacherKind::Boltzmann { beta })
                } else {
                    Err(fail(" (BETA must be finite and greater than 0)"))
                }
            }
            _ => Err(fail("")),
        }
    }

    /// The teacher this names, its random choices drawn from a ChaCha8 stream seeded with `seed`
    /// (the expert draws nothing), following the MDP's entry costs ([`EntryCost`]).
    pub fn build(self, seed: u64) -> SimulatedTeacher {
        self.build_with(seed, Box::new(EntryCost))
    }

    /// As [`TeacherKind::build`], following `cost` instead of the entry costs.
    pub fn build_with(self, seed: u64, cost: Box<dyn CostToGo>) -> SimulatedTeacher {
        SimulatedTeacher {
            kind: self,
            rng: ChaCha8Rng::seed_from_u64(seed),
            cost,
        }
    }
}

impl fmt::Display for TeacherKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

impl FromStr for TeacherKind {
    type Err = TeacherParseError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        TeacherKind::parse(s)
    }
}

impl TryFrom<String> for TeacherKind {
    type Error = TeacherParseError;
    fn try_from(s: String) -> Result<Self, Self::Error> {
        TeacherKind::parse(&s)
    }
}

impl From<TeacherKind> for String {
    fn from(k: TeacherKind) -> String {
        k.name()
    }
}

/// What a teacher considers the remaining cost from each state to a set of targets, and the
/// expert's move on it (plug in a terrain cost here).
pub trait CostToGo: Send {
    /// Cost-to-go from every state to the nearest of `targets`: 0 exactly at the targets,
    /// positive elsewhere, infinite where none is reachable.
    fn field(&self, mdp: &Mdp, targets: &[StateId]) -> Vec<f64>;
    /// The expert's action at `s` (not a target, finite cost-to-go) on `field`: it must lead
    /// strictly downhill, so following it always reaches a target.
    fn expert_action(&self, mdp: &Mdp, field: &[f64], s: StateId) -> Option<usize>;
}

/// The step distance (breadth-first), with the expert's tie-break: the lowest action one step
/// closer, exactly as [`paths::shortest_path`] walks.
#[derive(Debug, Clone, Copy, Default)]
pub struct StepCost;

impl CostToGo for StepCost {
    fn field(&self, mdp: &Mdp, targets: &[StateId]) -> Vec<f64> {
        let preds = paths::Predecessors::new(mdp);
        paths::distances_to(mdp, &preds, targets)
            .into_iter()
            .map(|d| {
                if d == paths::UNREACHED {
                    f64::INFINITY
                } else {
                    f64::from(d)
                }
            })
            .collect()
    }

    fn expert_action(&self, mdp: &Mdp, field: &[f64], s: StateId) -> Option<usize> {
        let want = field[s as usize] - 1.0;
        (0..mdp.n_actions).find(|&a| field[mdp.step(s, a) as usize] == want)
    }
}

/// The MDP's entry costs (Dijkstra, [`paths::costs_to`]), with the expert's tie-break: the
/// lowest action on a least-cost path, exactly as [`paths::shortest_path`] walks. On a
/// unit-cost map this is [`StepCost`].
#[derive(Debug, Clone, Copy, Default)]
pub struct EntryCost;

impl CostToGo for EntryCost {
    fn field(&self, mdp: &Mdp, targets: &[StateId]) -> Vec<f64> {
        let preds = paths::Predecessors::new(mdp);
        paths::costs_to(mdp, &preds, targets)
    }

    fn expert_action(&self, mdp: &Mdp, field: &[f64], s: StateId) -> Option<usize> {
        paths::downhill_action(mdp, field, s)
    }
}

/// How many of its own moves an imperfect teacher makes before it finishes on the expert's path
/// from where it is: twice the expert's steps plus 16 (a noisy walk is otherwise unbounded; the
/// bound keeps a demonstration at most about three times the expert's).
pub fn walk_cap(expert_steps: usize) -> usize {
    2 * expert_steps + 16
}

/// What a run's seed is XORed with to seed its teacher's stream ([`teacher_seed`]): a stream
/// apart from the protocol's and the trainer's, so choosing a teacher changes none of their
/// draws and an `expert` run (which draws nothing) stays bit-identical to one without teachers.
pub const TEACHER_STREAM: u64 = 0x7465_6163_6865_7273; // "teachers"

/// The seed of the teacher of a run seeded with `seed`.
pub fn teacher_seed(seed: u64) -> u64 {
    seed ^ TEACHER_STREAM
}

impl TeacherKind {
    /// Whether this is today's expert (results.json and saves leave the field out then).
    pub fn is_expert(&self) -> bool {
        *self == TeacherKind::Expert
    }
}

/// An automated teacher of any [`TeacherKind`]; the map's subgoals whatever its kind.
pub struct SimulatedTeacher {
    kind: TeacherKind,
    rng: ChaCha8Rng,
    cost: Box<dyn CostToGo>,
}

impl SimulatedTeacher {
    /// Which teacher this is.
    pub fn kind(&self) -> TeacherKind {
        self.kind
    }

    /// The random stream as it stands (serde-serialisable), to save beside a session.
    pub fn rng(&self) -> &ChaCha8Rng {
        &self.rng
    }

    /// Continue from a saved random stream.
    pub fn set_rng(&mut self, rng: ChaCha8Rng) {
        self.rng = rng;
    }

    /// A demonstration from `from` to the nearest of `targets`, or `None` if none is reachable.
    pub fn demonstrate(
        &mut self,
        mdp: &Mdp,
        from: StateId,
        targets: &[StateId],
    ) -> Option<Trajectory> {
        if self.kind == TeacherKind::Expert {
            return paths::shortest_path(mdp, from, targets);
        }
        let field = self.cost.field(mdp, targets);
        if !field[from as usize].is_finite() {
            return None;
        }
        let mut probe = Trajectory::at(from);
        expert_finish(self.cost.as_ref(), mdp, &field, &mut probe)?;
        let cap = walk_cap(probe.len());
        let mut traj = Trajectory::at(from);
        for _ in 0..cap {
            let s = traj.last();
            if field[s as usize] == 0.0 {
                return Some(traj);
            }
            let a = self.choose(mdp, &field, s)?;
            traj.push(mdp, a);
        }
        expert_finish(self.cost.as_ref(), mdp, &field, &mut traj)?;
        Some(traj)
    }

    /// This teacher's move at `s`. Candidate moves are actions that leave `s` (no stay, no wall
    /// bump) towards a state from which a target is reachable, and not onto a goal that is not a
    /// target (a window ends at its first goal, so a partial demonstration through the goal
    /// would lose its end); the expert's move is always one.
    fn choose(&mut self, mdp: &Mdp, field: &[f64], s: StateId) -> Option<usize> {
        let expert = self.cost.expert_action(mdp, field, s)?;
        // Each move is weighed by what it costs from here: its entry cost plus the cost-to-go
        // (on a unit-cost map the cost-to-go plus 1, which draws the same moves).
        let moves: Vec<(usize, f64)> = (0..mdp.n_actions)
            .filter_map(|a| {
                let t = mdp.step(s, a);
                let c = field[t as usize];
                let allowed = t != s && c.is_finite() && (c == 0.0 || !mdp.is_goal(t));
                (allowed || a == expert).then_some((a, c + mdp.cost[t as usize]))
            })
            .collect();
        match self.kind {
            TeacherKind::Expert => Some(expert),
            TeacherKind::Noisy { eps } => {
                if self.rng.random::<f64>() < eps {
                    Some(moves[self.rng.random_range(0..moves.len())].0)
                } else {
                    Some(expert)
                }
            }
            TeacherKind::Boltzmann { beta } => Some(boltzmann_move(
                &moves,
                expert,
                field[mdp.step(s, expert) as usize] + mdp.step_cost(s, expert),
                beta,
                self.rng.random::<f64>(),
            )),
        }
    }
}

/// Extend `traj` along the expert's moves on `field` until it stands on a target (cost-to-go 0);
/// `None` if the expert has no move (a [`CostToGo`] that is not strictly downhill).
fn expert_finish(
    cost: &dyn CostToGo,
    mdp: &Mdp,
    field: &[f64],
    traj: &mut Trajectory,
) -> Option<()> {
    // A strictly downhill walk visits each state at most once.
    for _ in 0..=mdp.n_states {
        let s = traj.last();
        if field[s as usize] == 0.0 {
            return Some(());
        }
        traj.push(mdp, cost.expert_action(mdp, field, s)?);
    }
    None
}

/// A Boltzmann draw over the next states' cost-to-go: each move weighs
/// `exp(-beta (c - c_min))`; moves of equal cost-to-go share one outcome, taken by the lowest
/// action (the expert's action where it is among them), as the expert breaks ties. So the
/// randomness is only in how much progress a move makes, and a huge beta gives exactly the
/// expert's path. `u` is a uniform draw in `[0, 1)`.
fn boltzmann_move(
    moves: &[(usize, f64)],
    expert: usize,
    expert_cost: f64,
    beta: f64,
    u: f64,
) -> usize {
    let c_min = moves.iter().map(|m| m.1).fold(f64::INFINITY, f64::min);
    let weights: Vec<f64> = moves
        .iter()
        .map(|&(_, c)| (-beta * (c - c_min)).exp())
        .collect();
    let total: f64 = weights.iter().sum();
    let mut x = u * total;
    let mut cost = moves.last().map_or(expert_cost, |m| m.1);
    for (&(_, c), w) in moves.iter().zip(&weights) {
        if x < *w {
            cost = c;
            break;
        }
        x -= w;
    }
    if cost == expert_cost {
        return expert;
    }
    moves.iter().find(|m| m.1 == cost).map_or(expert, |m| m.0)
}

/// Demonstrations are recorded as [`Giver::Expert`] whatever the kind: the giver says whether a
/// person or the automated teacher drew it (what the TUI and the sessions list show), and one
/// run has one teacher, whose kind its session and summary record; a new `Giver` variant would
/// change every saved session's schema for a fact the session already holds.
impl Teacher for SimulatedTeacher {
    fn answer(&mut self, world: &dyn Teachable, need: &Need) -> Option<Answer> {
        let mdp = world.mdp();
        if self.kind == TeacherKind::Expert {
            return AutoExpert.answer(world, need);
        }
        match need {
            Need::FullDemo { from } => self
                .demonstrate(mdp, *from, &mdp.goals)
                .map(|t| Answer::Demo(t, Giver::Expert)),
            Need::PartialDemo(req) => {
                let targets = Target::from(req.to).states(mdp);
                self.demonstrate(mdp, req.from, &targets)
                    .map(|t| Answer::Demo(t, Giver::Expert))
            }
            // An imperfect teacher still marks the map's stars.
            Need::Subgoals => Some(Answer::Subgoals(world.task().subgoals.clone())),
            Need::Train | Need::Done => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_to_the_same_kind() {
        for k in [
            TeacherKind::Expert,
            TeacherKind::Noisy { eps: 0.0 },
            TeacherKind::Noisy { eps: 0.3 },
            TeacherKind::Noisy { eps: 1.0 },
            TeacherKind::Boltzmann { beta: 2.0 },
            TeacherKind::Boltzmann { beta: 0.1 + 0.2 },
        ] {
            assert_eq!(TeacherKind::parse(&k.name()), Ok(k), "{}", k.name());
            let json = serde_json::to_string(&k).unwrap();
            assert_eq!(json, format!("\"{}\"", k.name()));
            assert_eq!(serde_json::from_str::<TeacherKind>(&json).unwrap(), k);
        }
        assert_eq!("noisy:0.25".parse(), Ok(TeacherKind::Noisy { eps: 0.25 }));
    }

    #[test]
    fn bad_forms_are_refused_naming_the_allowed_ones() {
        for bad in [
            "",
            "Expert",
            "noisy",
            "noisy:",
            "noisy:x",
            "noisy:-0.1",
            "noisy:1.5",
            "noisy:NaN",
            "boltzmann:0",
            "boltzmann:-1",
            "boltzmann:inf",
            "boltzmann:NaN",
            "greedy:1",
            "expert:1",
        ] {
            let e = TeacherKind::parse(bad).unwrap_err().to_string();
            assert!(e.contains(&format!("`{bad}`")), "{e}");
            assert!(e.contains(TEACHER_FORMS), "{e}");
        }
        assert!(serde_json::from_str::<TeacherKind>("\"noisy:2\"").is_err());
    }

    #[test]
    fn boltzmann_ties_take_the_expert_move_and_costs_follow_beta() {
        // Two moves one step closer (actions 1, 3), one farther (action 2).
        let moves = [(1, 4.0), (2, 6.0), (3, 4.0)];
        for u in [0.0, 0.3, 0.6, 0.999] {
            assert_eq!(boltzmann_move(&moves, 1, 4.0, 1e6, u), 1);
        }
        // beta = ln 2: weights 1, 1/4, 1 of total 2.25; u in [1/2.25, 1.25/2.25) picks action 2.
        let beta = std::f64::consts::LN_2;
        assert_eq!(boltzmann_move(&moves, 1, 4.0, beta, 0.40), 1);
        assert_eq!(boltzmann_move(&moves, 1, 4.0, beta, 0.50), 2);
        assert_eq!(boltzmann_move(&moves, 1, 4.0, beta, 0.60), 1);
    }
}
