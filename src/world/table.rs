//! A world that is only its table: a deterministic MDP given state by state (a `Table(..)`
//! map), with no grid or parking lot to draw, for an MDP of a researcher's own.

use super::{StateId, N_ACTIONS};

/// Why a table world cannot be opened in a screen (`teach`, `edit`): it has no picture.
pub const NOT_DRAWN: &str = "this is a table map (`world: Table(..)`): it has no grid or parking lot to draw, so `teach` and `edit` cannot show it; edit it as text and teach it with `hiirl replay` or `hiirl experiment`";

/// The action names of a table world: its actions are only their indices.
pub const ACTION_NAMES: [&str; N_ACTIONS] = ["a0", "a1", "a2", "a3", "a4"];

/// What a table world keeps besides its MDP: a label per state (`s0`, `s1`, ... unless the
/// map names them).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TableLayout {
    /// One label per state, as `info` and the run's messages name states.
    pub labels: Vec<String>,
}

impl TableLayout {
    /// The layout of `n_states` states labelled `labels`, or `s0`, `s1`, ... when empty.
    pub fn new(n_states: usize, labels: &[String]) -> Self {
        let labels = if labels.is_empty() {
            (0..n_states).map(|s| format!("s{s}")).collect()
        } else {
            labels.to_vec()
        };
        TableLayout { labels }
    }

    /// The label of state `s` (its number when out of range).
    pub fn label(&self, s: StateId) -> String {
        self.labels
            .get(s as usize)
            .cloned()
            .unwrap_or_else(|| format!("s{s}"))
    }
}

/// The map text of a table world: `mdp`'s next states, costs, start and goals with `labels`
/// (none: `s0`, `s1`, ...) and the task's places, as a `Table(..)` map file writes them, so a
/// world built in code goes through the same one door and the same checks as a file.
pub fn map_text(name: &str, mdp: &super::Mdp, labels: &[String], task: &Task) -> String {
    let rows: Vec<String> = (0..mdp.n_states as StateId)
        .map(|s| format!("{:?}", mdp.successors(s)))
        .collect();
    let places = |v: &[StateId]| {
        let items: Vec<String> = v.iter().map(|s| format!("State({s})")).collect();
        format!("[{}]", items.join(", "))
    };
    let cost: Vec<String> = mdp.cost.iter().map(|c| format!("{c:?}")).collect();
    format!(
        "(\n    version: 1,\n    name: {name:?},\n    world: Table(\n        next: [\n            {}\n        ],\n        cost: [{}],\n        labels: {labels:?},\n        start: {},\n        goals: {:?},\n    ),\n    subgoals: {},\n    test_starts: {},\n    train_starts: {},\n)\n",
        rows.join(",\n            "),
        cost.join(", "),
        mdp.start,
        mdp.goals,
        places(&task.subgoals),
        places(&task.test_starts),
        places(&task.train_starts),
    )
}

/// The teaching task on a world's states: the stars, the test tasks' starts and the training
/// starts (the MDP's start is always the first training start).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Task {
    /// The critical subgoals, in the order a path from the start meets them.
    pub subgoals: Vec<StateId>,
    /// The test tasks' starts (disjoint from the training starts).
    pub test_starts: Vec<StateId>,
    /// Further training starts.
    pub train_starts: Vec<StateId>,
}

/// A table world from an MDP built in code and its task, checked as a map file is (every
/// refusal a [`MapError`](super::MapError) naming `name`).
///
/// ```
/// use hiirl::world::{table::{world_of, Task}, Mdp};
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
pub fn world_of(
    name: &str,
    mdp: &super::Mdp,
    task: &Task,
) -> Result<super::World, super::MapError> {
    let text = map_text(name, mdp, &[], task);
    super::map_file::parse_world(&text, name).map_err(|e| match e {
        super::MapError::At { at, msg } => super::MapError::Invalid { path: at.path, msg },
        other => other,
    })
}
