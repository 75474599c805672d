//! Resolving the protocol's places (subgoals, test and training starts) to states, with checks.

use super::build::Built;
use super::schema::{MapFile, Place};
use super::Ctx;
use crate::world::grid::GridLayout;
use crate::world::paths::{self, Predecessors, UNREACHED};
use crate::world::{limits, Geometry, MapError, ParkingLayout, Pose, StateId};
use std::collections::HashMap;

/// The three place lists of a map file.
#[derive(Clone, Copy, PartialEq, Eq)]
enum List {
    Subgoals,
    TestStarts,
    TrainStarts,
}

impl List {
    fn key(self) -> &'static str {
        match self {
            List::Subgoals => "subgoals",
            List::TestStarts => "test_starts",
            List::TrainStarts => "train_starts",
        }
    }

    fn noun(self) -> &'static str {
        match self {
            List::Subgoals => "subgoal",
            List::TestStarts => "test start",
            List::TrainStarts => "train start",
        }
    }
}

/// The states of the three place lists; `train_starts` begins with the map's start.
pub(super) struct Places {
    pub(super) subgoals: Vec<StateId>,
    pub(super) test_starts: Vec<StateId>,
    pub(super) train_starts: Vec<StateId>,
}

/// The state of one place, or why it is not a usable state (a sentence naming the place).
fn place_state(layout: &Geometry, noun: &str, place: Place) -> Result<StateId, String> {
    match (layout, place) {
        (Geometry::Grid(g), Place::Cell(r, c)) => grid_state(g, noun, place, r as usize, c as usize),
        (Geometry::Grid(_), Place::Pose(_)) => Err(format!(
            "{noun} {place} is a car pose, but this is a grid map; write grid places as Cell(row, col)"
        )),
        (Geometry::Parking(_), Place::Cell(..)) => Err(format!(
            "{noun} {place} is a grid cell, but this is a parking map; write places as Pose(x: .., y: .., heading: ..)"
        )),
        (Geometry::Parking(p), Place::Pose(pose)) => parking_state(p, noun, place, pose),
        (Geometry::Table(t), Place::State(s)) => match t.labels.len() {
            n if (s as usize) < n => Ok(s),
            n => Err(format!("{noun} {place} is not a state: the table's states are 0 to {}", n - 1)),
        },
        (Geometry::Table(_), _) => Err(format!(
            "{noun} {place} is not a state id, but this is a table map; write places as State(id)"
        )),
        (_, Place::State(_)) => Err(format!(
            "{noun} {place} is a table map's state id; write grid places as Cell(row, col) and parking places as Pose(x: .., y: .., heading: ..)"
        )),
    }
}

fn grid_state(
    g: &GridLayout,
    noun: &str,
    place: Place,
    r: usize,
    c: usize,
) -> Result<StateId, String> {
    if r >= g.rows || c >= g.cols {
        return Err(format!(
            "{noun} {place} is off the grid, which has {} rows and {} columns (0-based)",
            g.rows, g.cols
        ));
    }
    g.state_at_cell(r, c)
        .ok_or_else(|| format!("{noun} {place} is in a wall"))
}

fn parking_state(
    p: &ParkingLayout,
    noun: &str,
    place: Place,
    pose: Pose,
) -> Result<StateId, String> {
    if pose.heading > 3 {
        return Err(format!(
            "{noun} {place} has heading {}; headings are 0, 1, 2 or 3 (quarter turns)",
            pose.heading
        ));
    }
    if let Some(why) = p.collision_reason(pose) {
        return Err(format!("{noun} {place} collides: {why}"));
    }
    p.state_of(pose)
        .ok_or_else(|| format!("{noun} {place} is not reachable from the start"))
}

/// Resolve and check the map's place lists against the built world.
pub(super) fn resolve_places(ctx: &Ctx, file: &MapFile, built: &Built) -> Result<Places, MapError> {
    let mdp = &built.mdp;
    let start = mdp.start;
    let preds = Predecessors::new(mdp);
    let to_goal = paths::distances_to(mdp, &preds, &mdp.goals);
    let from_start = paths::distances_from(mdp, start);
    if unreached(&to_goal, start) {
        return Err(ctx.at(
            built.start_at,
            format!(
                "the goal is not reachable from the start {}",
                built.start_label
            ),
        ));
    }
    check_list_sizes(ctx, file)?;
    let subgoals = resolve_list(ctx, built, List::Subgoals, &file.subgoals)?;
    let test_starts = resolve_list(ctx, built, List::TestStarts, &file.test_starts)?;
    let train_listed = resolve_list(ctx, built, List::TrainStarts, &file.train_starts)?;
    check_starts_disjoint(ctx, file, start, &test_starts, &train_listed)?;
    check_subgoals(ctx, file, built, (&from_start, &to_goal), &subgoals)?;
    for (list, states, places) in [
        (List::TestStarts, &test_starts, &file.test_starts),
        (List::TrainStarts, &train_listed, &file.train_starts),
    ] {
        check_starts_reach_goal(ctx, built, &to_goal, list, states, places)?;
    }
    let mut train_starts = Vec::with_capacity(train_listed.len() + 1);
    train_starts.push(start);
    train_starts.extend(train_listed.into_iter().filter(|&s| s != start));
    Ok(Places {
        subgoals,
        test_starts,
        train_starts,
    })
}

/// Whether `s` has no distance in `d` (off the table or never reached).
fn unreached(d: &[u32], s: StateId) -> bool {
    d.get(s as usize).is_none_or(|&d| d == UNREACHED)
}

/// No list holds more than [`limits::MAX_PLACES`] places (checked for all three before any is
/// resolved).
fn check_list_sizes(ctx: &Ctx, file: &MapFile) -> Result<(), MapError> {
    for (list, places) in [
        (List::Subgoals, &file.subgoals),
        (List::TestStarts, &file.test_starts),
        (List::TrainStarts, &file.train_starts),
    ] {
        if places.len() > limits::MAX_PLACES {
            return Err(ctx.at(
                ctx.loc
                    .item(ctx.loc.top_value(list.key()), limits::MAX_PLACES)
                    .or(ctx.loc.top_value(list.key())),
                format!(
                    "`{}` lists {} places; the limit is {}",
                    list.key(),
                    places.len(),
                    limits::MAX_PLACES
                ),
            ));
        }
    }
    Ok(())
}

/// One list's places as states: kind, bounds, walls, collisions, duplicates.
fn resolve_list(
    ctx: &Ctx,
    built: &Built,
    list: List,
    places: &[Place],
) -> Result<Vec<StateId>, MapError> {
    let list_at = ctx.loc.top_value(list.key());
    let mut seen: HashMap<StateId, usize> = HashMap::new();
    let mut out = Vec::with_capacity(places.len());
    for (i, &place) in places.iter().enumerate() {
        let at = || ctx.loc.item(list_at, i);
        let s = place_state(&built.layout, list.noun(), place).map_err(|msg| ctx.at(at(), msg))?;
        if let Some(&j) = seen.get(&s) {
            return Err(ctx.at(
                at(),
                format!(
                    "{} {place} is listed twice in `{}` (items {} and {}, counting from 1)",
                    list.noun(),
                    list.key(),
                    j + 1,
                    i + 1
                ),
            ));
        }
        seen.insert(s, i);
        out.push(s);
    }
    Ok(out)
}

/// There is a test start, none is the map's start, and no listed training start is a test
/// start.
fn check_starts_disjoint(
    ctx: &Ctx,
    file: &MapFile,
    start: StateId,
    test_starts: &[StateId],
    train_listed: &[StateId],
) -> Result<(), MapError> {
    if test_starts.is_empty() {
        return Err(ctx.at(
            ctx.loc.top_value("test_starts"),
            "`test_starts` is empty; list at least one start for the test tasks".to_string(),
        ));
    }
    for (i, &s) in test_starts.iter().enumerate() {
        if s == start {
            return Err(ctx.at(
                ctx.loc.item(ctx.loc.top_value("test_starts"), i),
                format!(
                    "test start {} is the map's start, which is always a training start; test and training starts must be disjoint",
                    file.test_starts[i]
                ),
            ));
        }
    }
    for (i, &s) in train_listed.iter().enumerate() {
        if test_starts.contains(&s) {
            return Err(ctx.at(
                ctx.loc.item(ctx.loc.top_value("train_starts"), i),
                format!(
                    "train start {} is also a test start; test and training starts must be disjoint",
                    file.train_starts[i]
                ),
            ));
        }
    }
    Ok(())
}

/// Each subgoal lies between the start and the goal: neither of them, reachable from the
/// start, and the goal reachable from it (`from_start`, `to_goal`: breadth-first steps).
fn check_subgoals(
    ctx: &Ctx,
    file: &MapFile,
    built: &Built,
    (from_start, to_goal): (&[u32], &[u32]),
    subgoals: &[StateId],
) -> Result<(), MapError> {
    let mdp = &built.mdp;
    let start = mdp.start;
    for (i, &s) in subgoals.iter().enumerate() {
        let at = || ctx.loc.item(ctx.loc.top_value("subgoals"), i);
        let at_goal = mdp.is_goal.get(s as usize).copied().unwrap_or(false);
        if s == start || at_goal {
            let what = if s == start {
                "the map's start"
            } else {
                "at the goal"
            };
            return Err(ctx.at(
                at(),
                format!(
                    "subgoal {} is {what}, which would make a subtask of zero steps; a subgoal lies between the start and the goal",
                    file.subgoals[i]
                ),
            ));
        }
        if unreached(from_start, s) {
            return Err(ctx.at(
                at(),
                format!(
                    "subgoal {} is not reachable from the start {}",
                    file.subgoals[i], built.start_label
                ),
            ));
        }
        if unreached(to_goal, s) {
            return Err(ctx.at(
                at(),
                format!(
                    "the goal is not reachable from subgoal {}",
                    file.subgoals[i]
                ),
            ));
        }
    }
    Ok(())
}

/// Every start of `list` (`states`, written as `places`) reaches the goal and is away from it.
fn check_starts_reach_goal(
    ctx: &Ctx,
    built: &Built,
    to_goal: &[u32],
    list: List,
    states: &[StateId],
    places: &[Place],
) -> Result<(), MapError> {
    for (i, &s) in states.iter().enumerate() {
        let at = || ctx.loc.item(ctx.loc.top_value(list.key()), i);
        if unreached(to_goal, s) {
            return Err(ctx.at(
                at(),
                format!(
                    "the goal is not reachable from {} {}",
                    list.noun(),
                    places[i]
                ),
            ));
        }
        if built.mdp.is_goal.get(s as usize).copied().unwrap_or(false) {
            return Err(ctx.at(
                at(),
                format!(
                    "{} {} is already at the goal; a start must be away from it",
                    list.noun(),
                    places[i]
                ),
            ));
        }
    }
    Ok(())
}
