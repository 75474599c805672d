//! Subgoals the agent suggests from the demonstrations (the paper's future work): the states of
//! the first demonstration that a person would star, found from what the agent can see.
//!
//! The agent sees the map's moves, the terrain classes and the demonstrations, never the entry
//! costs. A terrain class that no demonstration enters is taken as one the teacher avoids, so
//! the searches below walk only the classes the demonstrations enter.

use crate::world::{paths, Geometry, StateId, Teachable, Trajectory};

/// How the suggested subgoals are found (see docs/protocol.md, "Subgoals the agent suggests").
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum SuggestRule {
    /// Shared bottlenecks: the demonstration's states whose removal (as a wall) lengthens the
    /// shortest path to the goal from its start and from every training start, one per run of
    /// consecutive such states (the most lengthening, narrowest one), spaced along it. Shared,
    /// because the protocol chains the same stars from every start: a star off another start's
    /// route sends that start astray.
    #[default]
    Bottleneck,
    /// Bottlenecks of the demonstration's own start only (as [`SuggestRule::Bottleneck`]
    /// without the training starts).
    StartBottleneck,
    /// Change points: where the demonstration enters another terrain class or turns.
    Changes,
}

/// The knobs of the suggestion (the defaults are what `--subgoals suggested` uses).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SuggestConfig {
    /// The rule.
    pub rule: SuggestRule,
    /// Least lengthening, in steps, for a bottleneck to count.
    pub min_gain: u32,
    /// Least distance, in demonstration steps, between two suggested subgoals.
    pub spacing: usize,
    /// Most subgoals suggested (the highest ranked are kept).
    pub max: usize,
}

impl Default for SuggestConfig {
    fn default() -> Self {
        SuggestConfig {
            rule: SuggestRule::Bottleneck,
            min_gain: 1,
            spacing: 3,
            max: 8,
        }
    }
}

/// Marks a removal that disconnects the start from the goal (an infinite lengthening).
const CUT: u32 = paths::UNREACHED;

/// The subgoals `rule` suggests from `demos` (with the default knobs), ordered along the first
/// demonstration; none without a demonstration.
pub fn suggest_subgoals(
    world: &(impl Teachable + ?Sized),
    demos: &[Trajectory],
    rule: SuggestRule,
) -> Vec<StateId> {
    suggest_with(
        world,
        demos,
        &SuggestConfig {
            rule,
            ..SuggestConfig::default()
        },
    )
}

/// [`suggest_subgoals`] with every knob given.
pub fn suggest_with(
    world: &(impl Teachable + ?Sized),
    demos: &[Trajectory],
    cfg: &SuggestConfig,
) -> Vec<StateId> {
    let Some(first) = demos.first() else {
        return Vec::new();
    };
    let walk = moving_states(first);
    if walk.len() < 3 {
        return Vec::new();
    }
    let allowed = entered_classes(world, demos);
    // (position along the walk, score): higher scores are kept first.
    let picks: Vec<(usize, (u32, u32))> = match cfg.rule {
        SuggestRule::Bottleneck | SuggestRule::StartBottleneck => {
            bottlenecks(world, &walk, &allowed, cfg)
        }
        SuggestRule::Changes => changes(world, &walk),
    };
    thin(picks, cfg.spacing, cfg.max)
        .into_iter()
        .map(|i| walk[i])
        .collect()
}

/// The demonstration's states without its stays (a stay re-enters the same state).
fn moving_states(t: &Trajectory) -> Vec<StateId> {
    let mut out: Vec<StateId> = Vec::with_capacity(t.states.len());
    for &s in &t.states {
        if out.last() != Some(&s) {
            out.push(s);
        }
    }
    out
}

/// The terrain class of `s` (`None`: plain, and every state of the parking lot or of an MDP alone).
fn class_of(world: &(impl Teachable + ?Sized), s: StateId) -> Option<u8> {
    match world.layout() {
        Some(Geometry::Grid(g)) => g.terrain.get(s as usize).copied().flatten(),
        Some(Geometry::Parking(_) | Geometry::Table(_)) | None => None,
    }
}

/// Per state: whether its terrain class is one some demonstration enters.
fn entered_classes(world: &(impl Teachable + ?Sized), demos: &[Trajectory]) -> Vec<bool> {
    let n = world.mdp().n_states;
    let mut seen: Vec<Option<u8>> = Vec::new();
    for d in demos {
        for &s in &d.states {
            let c = class_of(world, s);
            if !seen.contains(&c) {
                seen.push(c);
            }
        }
    }
    (0..n as StateId)
        .map(|s| seen.contains(&class_of(world, s)))
        .collect()
}

/// Rule (a): the bottlenecks of the walk, one per run of consecutive ones, scored by
/// (lengthening, narrowness).
fn bottlenecks(
    world: &(impl Teachable + ?Sized),
    walk: &[StateId],
    allowed: &[bool],
    cfg: &SuggestConfig,
) -> Vec<(usize, (u32, u32))> {
    let mdp = world.mdp();
    let start = walk[0];
    let preds = paths::Predecessors::new(mdp);
    let to_goal = steps_to_goal_field(world, allowed, &preds, None);
    let base = to_goal[start as usize];
    if base == CUT {
        return Vec::new();
    }
    // The starts whose paths a bottleneck must lengthen: the demonstration's, and for the
    // shared rule every training start that reaches the goal over the entered classes.
    let mut starts = vec![start];
    if cfg.rule == SuggestRule::Bottleneck {
        starts.extend(
            world
                .train_starts()
                .into_iter()
                .filter(|&t| t != start && to_goal[t as usize] != CUT),
        );
    }
    // Only a state alone in its layer of the shortest paths lies on every one of them, so
    // only such a state can lengthen the path when removed: the removal search runs for those.
    let from_start = paths::distances_from_within(mdp, start, |s| allowed[s as usize]);
    let mut layer = vec![0u32; base as usize + 1];
    for s in 0..mdp.n_states {
        let (f, b) = (from_start[s], to_goal[s]);
        if f != CUT && b != CUT && f.saturating_add(b) == base {
            layer[f as usize] += 1;
        }
    }
    let gain = |i: usize| -> u32 {
        let s = walk[i] as usize;
        let (f, b) = (from_start[s], to_goal[s]);
        if mdp.is_goal(walk[i]) || f == CUT || b == CUT || f + b != base || layer[f as usize] != 1 {
            return 0;
        }
        let without = steps_to_goal_field(world, allowed, &preds, Some(walk[i]));
        starts
            .iter()
            .filter(|&&t| t != walk[i])
            .map(|&t| match without[t as usize] {
                CUT => CUT,
                d => d.saturating_sub(to_goal[t as usize]),
            })
            .min()
            .unwrap_or(0)
    };
    let mut picks = Vec::new();
    let mut run: Option<(usize, (u32, u32))> = None;
    for i in 1..walk.len() - 1 {
        let g = gain(i);
        if g >= cfg.min_gain.max(1) {
            let score = (g, u32::from(narrow(world, allowed, walk, i)));
            if run.is_none_or(|(_, best)| score > best) {
                run = Some((i, score));
            }
        } else if let Some(best) = run.take() {
            picks.push(best);
        }
    }
    picks.extend(run);
    picks
}

/// Breadth-first steps from every state to the nearest goal over `allowed` states, never
/// through `banned` (never a goal: a goal is no bottleneck).
fn steps_to_goal_field(
    world: &(impl Teachable + ?Sized),
    allowed: &[bool],
    preds: &paths::Predecessors,
    banned: Option<StateId>,
) -> Vec<u32> {
    let pass = |s: StateId| allowed[s as usize] && Some(s) != banned;
    paths::distances_to_within(world.mdp(), preds, &world.mdp().goals, pass)
}

/// Whether the walk's state `i` is narrow: every move from it other than back or on along the
/// walk is blocked or enters a class the demonstrations avoid (a door in a wall, a bridge).
fn narrow(world: &(impl Teachable + ?Sized), allowed: &[bool], walk: &[StateId], i: usize) -> bool {
    let (p, s, n) = (walk[i - 1], walk[i], walk[i + 1]);
    world
        .mdp()
        .successors(s)
        .iter()
        .all(|&t| t == s || t == p || t == n || !allowed[t as usize])
}

/// Rule (b): where the walk enters another terrain class (score 2) or turns (score 1).
fn changes(world: &(impl Teachable + ?Sized), walk: &[StateId]) -> Vec<(usize, (u32, u32))> {
    let mdp = world.mdp();
    let action = |a: StateId, b: StateId| (0..mdp.n_actions).find(|&k| mdp.step(a, k) == b);
    (1..walk.len() - 1)
        .filter_map(|i| {
            let class = class_of(world, walk[i]) != class_of(world, walk[i - 1]);
            let turn = action(walk[i - 1], walk[i]) != action(walk[i], walk[i + 1]);
            match (class, turn) {
                (true, _) => Some((i, (2, 0))),
                (false, true) => Some((i, (1, 0))),
                _ => None,
            }
        })
        .collect()
}

/// Keep the best-scored picks (earlier on ties) at least `spacing` walk steps apart, at most
/// `max` of them, and return their positions in walk order.
fn thin(mut picks: Vec<(usize, (u32, u32))>, spacing: usize, max: usize) -> Vec<usize> {
    picks.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let mut kept: Vec<usize> = Vec::new();
    for (i, _) in picks {
        if kept.len() >= max {
            break;
        }
        if kept.iter().all(|&k| k.abs_diff(i) >= spacing.max(1)) {
            kept.push(i);
        }
    }
    kept.sort_unstable();
    kept
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{map_file::load_world, paths, World};
    use std::path::Path;

    fn world(name: &str) -> World {
        load_world(&Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("maps/{name}.ron"))).unwrap()
    }

    fn expert_demo(w: &World) -> Trajectory {
        paths::shortest_path(&w.mdp, w.mdp.start, &w.mdp.goals).unwrap()
    }

    #[test]
    fn the_bottlenecks_of_grid12_are_its_three_doors() {
        let w = world("grid12");
        let got = suggest_subgoals(&w, &[expert_demo(&w)], SuggestRule::Bottleneck);
        assert_eq!(got, w.task.subgoals);
    }

    #[test]
    fn the_start_only_rule_adds_the_starts_own_bridge_and_the_shared_rule_does_not() {
        let w = world("terrain16");
        let demo = [expert_demo(&w)];
        let shared = suggest_subgoals(&w, &demo, SuggestRule::Bottleneck);
        let own = suggest_subgoals(&w, &demo, SuggestRule::StartBottleneck);
        let Geometry::Grid(g) = &w.layout else {
            panic!("terrain16 is a grid")
        };
        let bridge = g.state_at_cell(6, 1).unwrap();
        assert!(
            own.contains(&bridge) && !shared.contains(&bridge),
            "{own:?} {shared:?}"
        );
        assert!(shared.iter().all(|s| own.contains(s)));
    }

    #[test]
    fn no_demonstration_no_suggestion_and_the_picks_lie_on_the_first_in_order() {
        let w = world("terrain16");
        assert!(suggest_subgoals(&w, &[], SuggestRule::Bottleneck).is_empty());
        let demo = expert_demo(&w);
        for rule in [SuggestRule::StartBottleneck, SuggestRule::Changes] {
            let got = suggest_subgoals(&w, std::slice::from_ref(&demo), rule);
            assert!(!got.is_empty(), "{rule:?}");
            let pos: Vec<usize> = got
                .iter()
                .map(|g| demo.states.iter().position(|s| s == g).unwrap())
                .collect();
            assert!(pos.windows(2).all(|p| p[0] < p[1]), "{rule:?}: {pos:?}");
            assert!(!got.contains(&demo.first()) && !got.contains(&demo.last()));
        }
    }

    #[test]
    fn thinning_keeps_the_best_apart_and_caps_the_count() {
        let picks = vec![
            (2, (1, 0)),
            (3, (5, 1)),
            (4, (5, 0)),
            (9, (2, 0)),
            (20, (1, 0)),
        ];
        assert_eq!(thin(picks.clone(), 3, 8), vec![3, 9, 20]);
        assert_eq!(thin(picks, 3, 2), vec![3, 9]);
    }
}
