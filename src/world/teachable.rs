//! What the teaching loop reads of a world: its MDP, its task, its picture when it has one, and
//! its states' names. A loaded [`World`] gives it, and so does a bare `(&Mdp, &Task)`.

use super::{Geometry, Mdp, StateId, Task, World};

/// What the protocol, the evaluation and the star rules read of a world, so that they run on an
/// MDP and a task of a researcher's own as on a map file's world. A bare task is taken as
/// given: [`Task::check`] says first whether it fits its MDP.
///
/// ```
/// use hiirl::world::{Mdp, Task, Teachable};
///
/// // A corridor of 4 states, the goal at its right end: next[state * 5 + action].
/// let next = (0..4u32).flat_map(|s| [s, s.saturating_sub(1), (s + 1).min(3), s, s]).collect();
/// let (mdp, task) = (Mdp::new(next, 0, vec![3]), Task { test_starts: vec![1], ..Task::default() });
/// let bare = (&mdp, &task);
/// assert_eq!((bare.mdp().n_states, bare.task().test_starts.len()), (4, 1));
/// assert_eq!((bare.layout().is_none(), bare.state_label(2)), (true, "s2".to_string()));
/// ```
pub trait Teachable {
    /// The dynamics, the start and the goals.
    fn mdp(&self) -> &Mdp;
    /// The stars, the test tasks' starts and the training starts.
    fn task(&self) -> &Task;
    /// The picture the jittered and suggested stars measure on (cells, car poses, terrain
    /// classes); `None` for an MDP alone, where they measure in steps on the MDP.
    fn layout(&self) -> Option<&Geometry> {
        None
    }
    /// A short name of state `s`, as the protocol's messages give it (`s7` unless the world
    /// names its states).
    fn state_label(&self, s: StateId) -> String {
        format!("s{s}")
    }
    /// Where demonstrations and the agent's attempts begin: the MDP's start, then the task's
    /// other training starts (a map file lists them so; a bare task may leave the start out).
    fn train_starts(&self) -> Vec<StateId> {
        let start = self.mdp().start;
        let others = self.task().train_starts.iter().copied();
        std::iter::once(start)
            .chain(others.filter(|&s| s != start))
            .collect()
    }
}

impl Teachable for World {
    fn mdp(&self) -> &Mdp {
        &self.mdp
    }
    fn task(&self) -> &Task {
        &self.task
    }
    fn layout(&self) -> Option<&Geometry> {
        Some(&self.layout)
    }
    fn state_label(&self, s: StateId) -> String {
        World::state_label(self, s)
    }
}

impl Teachable for (&Mdp, &Task) {
    fn mdp(&self) -> &Mdp {
        self.0
    }
    fn task(&self) -> &Task {
        self.1
    }
}

/// A shared world (the TUI and its training thread hold one) is read as the world itself.
impl<T: Teachable + ?Sized> Teachable for std::sync::Arc<T> {
    fn mdp(&self) -> &Mdp {
        (**self).mdp()
    }
    fn task(&self) -> &Task {
        (**self).task()
    }
    fn layout(&self) -> Option<&Geometry> {
        (**self).layout()
    }
    fn state_label(&self, s: StateId) -> String {
        (**self).state_label(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_start_is_always_the_first_training_start() {
        let next = (0..4u32)
            .flat_map(|s| [s, s.saturating_sub(1), (s + 1).min(3), s, s])
            .collect();
        let mdp = Mdp::new(next, 1, vec![3]);
        let bare = Task {
            train_starts: vec![2, 1, 0],
            test_starts: vec![3],
            ..Task::default()
        };
        assert_eq!((&mdp, &bare).train_starts(), [1, 2, 0]);
        let none = Task::default();
        assert_eq!((&mdp, &none).train_starts(), [1]);
        // A loaded world lists its start first already: its list is kept as it is.
        let world = crate::world::map_file::load_world("maps/grid16.ron".as_ref()).unwrap();
        assert_eq!(world.train_starts(), world.task.train_starts);
    }
}
