//! A world that is only its table: a deterministic MDP given state by state (a `Table(..)`
//! map), with no grid or parking lot to draw, for an MDP of a researcher's own.

use super::StateId;

/// The task of a table world is every world's ([`super::Task`]); named here as before.
pub use super::task::Task;

/// Why a table world cannot be opened in a screen (`teach`, `edit`): it has no picture.
pub const NOT_DRAWN: &str = "this is a table map (`world: Table(..)`): it has no grid or parking lot to draw, so `teach` and `edit` cannot show it; edit it as text and teach it with `hiirl replay` or `hiirl experiment`";

/// The name of a table world's action `a`: its actions are only their indices (`a0`, `a1`, ...).
pub fn action_name(a: usize) -> String {
    format!("a{a}")
}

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
