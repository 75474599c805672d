//! Building a table world (`world: Table(..)`): a deterministic MDP given state by state, each
//! number checked where it is written.

use super::build::Built;
use super::schema::{Place, TableSpec};
use super::Ctx;
use crate::world::table::TableLayout;
use crate::world::{limits, Geometry, MapError, Mdp, StateId, Task, World};

/// Build the world of `spec`: `next` has one row of next states per state, as many in each as
/// in the first (the number of actions), each a state of the table; `cost` and `labels`, when
/// given, one per state; `start` and `goals` states.
pub(super) fn build_table(ctx: &Ctx, spec: &TableSpec) -> Result<Built, MapError> {
    let next_at = ctx.loc.world_value("next");
    let n = spec.next.len();
    if n == 0 {
        return Err(ctx.at(
            next_at,
            "the table has no states; `next` must list one row of next states per state".into(),
        ));
    }
    if n > limits::MAX_STATES {
        return Err(ctx.at(
            next_at,
            format!(
                "the table has {n} states; the limit is {}",
                limits::MAX_STATES
            ),
        ));
    }
    let (n_actions, next) = read_rows(ctx, spec, next_at, n)?;
    let start = state_in(
        ctx,
        ctx.loc.world_value("start"),
        spec.start,
        n,
        "the start",
    )?;
    let goals_at = ctx.loc.world_value("goals");
    if spec.goals.is_empty() {
        return Err(ctx.at(
            goals_at,
            "the table has no goal; `goals` must list at least one state".into(),
        ));
    }
    let goals = spec
        .goals
        .iter()
        .enumerate()
        .map(|(i, &g)| state_in(ctx, ctx.loc.item(goals_at, i), g, n, &format!("goal {i}")))
        .collect::<Result<Vec<_>, _>>()?;
    let cost = costs(ctx, spec, n)?;
    check_labels(ctx, &spec.labels, n)?;
    let mdp = Mdp::with_actions(n_actions, next, start, goals).with_costs(cost);
    Ok(Built {
        mdp,
        layout: Geometry::Table(TableLayout::new(n, &spec.labels)),
        start_at: ctx.loc.world_value("start"),
        start_label: Place::State(start).to_string(),
    })
}

/// The labels, when given: one per state, none holding a control character.
fn check_labels(ctx: &Ctx, labels: &[String], n: usize) -> Result<(), MapError> {
    let labels_at = ctx.loc.world_value("labels");
    if !labels.is_empty() && labels.len() != n {
        return Err(ctx.at(
            labels_at,
            format!(
                "`labels` lists {} labels for {n} states; give one per state or none",
                labels.len()
            ),
        ));
    }
    if let Some(i) = labels.iter().position(|l| l.chars().any(char::is_control)) {
        return Err(ctx.at(
            ctx.loc.item(labels_at, i),
            format!("label {i} holds a control character; labels are shown in the terminal"),
        ));
    }
    Ok(())
}

/// The entry costs: one per state, each a terrain class's range, 1 everywhere when left out.
fn costs(ctx: &Ctx, spec: &TableSpec, n: usize) -> Result<Vec<f64>, MapError> {
    let cost_at = ctx.loc.world_value("cost");
    if spec.cost.is_empty() {
        return Ok(vec![1.0; n]);
    }
    if spec.cost.len() != n {
        return Err(ctx.at(
            cost_at,
            format!(
                "`cost` lists {} costs for {n} states; give one per state or none",
                spec.cost.len()
            ),
        ));
    }
    for (s, &c) in spec.cost.iter().enumerate() {
        limits::check_terrain_cost(c)
            .map_err(|why| ctx.at(ctx.loc.item(cost_at, s), format!("state {s}'s {why}")))?;
    }
    Ok(spec.cost.clone())
}

/// The next-state table, row by row: the first row sets the number of actions (1 to
/// [`limits::MAX_ACTIONS`]) and every row lists as many states; returns it with the table.
fn read_rows(
    ctx: &Ctx,
    spec: &TableSpec,
    next_at: Option<usize>,
    n: usize,
) -> Result<(usize, Vec<StateId>), MapError> {
    let n_actions = spec.next[0].len();
    if n_actions == 0 || n_actions > limits::MAX_ACTIONS {
        return Err(ctx.at(
            ctx.loc.item(next_at, 0),
            format!(
                "state 0's row lists {n_actions} next states, which sets the number of actions; it must be 1 to {}",
                limits::MAX_ACTIONS
            ),
        ));
    }
    let mut next = Vec::with_capacity(n * n_actions);
    for (s, row) in spec.next.iter().enumerate() {
        let row_at = ctx.loc.item(next_at, s);
        if row.len() != n_actions {
            return Err(ctx.at(
                row_at,
                format!(
                    "state {s}'s row lists {} next states; every row must list {n_actions}, as state 0's does: one per action (write the state itself for an action that does nothing)",
                    row.len()
                ),
            ));
        }
        for (a, &t) in row.iter().enumerate() {
            let what = format!("state {s}'s next state for action {a}");
            next.push(state_in(ctx, ctx.loc.item(row_at, a), t, n, &what)?);
        }
    }
    Ok((n_actions, next))
}

/// `v` as a state of a table of `n` states, or why not, at `at`.
fn state_in(
    ctx: &Ctx,
    at: Option<usize>,
    v: i64,
    n: usize,
    what: &str,
) -> Result<StateId, MapError> {
    match usize::try_from(v) {
        Ok(s) if s < n => Ok(s as StateId),
        _ => Err(ctx.at(
            at,
            format!(
                "{what} is {v}, which is not a state: the table's states are 0 to {}",
                n - 1
            ),
        )),
    }
}

/// The map text of a table world: `mdp`'s next states, costs, start and goals (its states
/// labelled `s0`, `s1`, ...) and the task's places, as a `Table(..)` map file writes them, so a
/// world built in code goes through the same one door and the same checks as a file.
fn map_text(name: &str, mdp: &Mdp, task: &Task) -> String {
    let rows: Vec<String> = (0..mdp.n_states as StateId)
        .map(|s| format!("{:?}", mdp.successors(s)))
        .collect();
    let places = |v: &[StateId]| {
        let items: Vec<String> = v.iter().map(|s| format!("State({s})")).collect();
        format!("[{}]", items.join(", "))
    };
    let cost: Vec<String> = mdp.cost.iter().map(|c| format!("{c:?}")).collect();
    format!(
        "(\n    version: 1,\n    name: {name:?},\n    world: Table(\n        next: [\n            {}\n        ],\n        cost: [{}],\n        start: {},\n        goals: {:?},\n    ),\n    subgoals: {},\n    test_starts: {},\n    train_starts: {},\n)\n",
        rows.join(",\n            "),
        cost.join(", "),
        mdp.start,
        mdp.goals,
        places(&task.subgoals),
        places(&task.test_starts),
        places(&task.train_starts),
    )
}

/// A table world from an MDP built in code and its task, checked as a map file is (every
/// refusal a [`MapError`] naming `name`).
///
/// ```
/// use hiirl::world::{map_file::world_of, Mdp, Task};
///
/// // A corridor of 6 states, the goal at its right end: next[state * 5 + action].
/// let next = (0..6u32).flat_map(|s| [s, s.saturating_sub(1), (s + 1).min(5), s, s]).collect();
/// let task = Task { test_starts: vec![2], ..Task::default() };
/// let world = world_of("corridor", &Mdp::new(next, 0, vec![5]), &task)?;
/// assert_eq!((world.mdp.n_states, world.state_label(2)), (6, "s2".to_string()));
/// // A test start that is no state is refused in a sentence.
/// let bad = Task { test_starts: vec![9], ..Task::default() };
/// let next = (0..6u32).flat_map(|s| [s, s.saturating_sub(1), (s + 1).min(5), s, s]).collect();
/// let err = world_of("corridor", &Mdp::new(next, 0, vec![5]), &bad).unwrap_err();
/// assert!(err.to_string().contains("test start State(9) is not a state"), "{err}");
/// # Ok::<(), hiirl::world::MapError>(())
/// ```
pub fn world_of(name: &str, mdp: &Mdp, task: &Task) -> Result<World, MapError> {
    let text = map_text(name, mdp, task);
    super::parse_world(&text, name).map_err(|e| match e {
        MapError::At { at, msg } => MapError::Invalid { path: at.path, msg },
        other => other,
    })
}
