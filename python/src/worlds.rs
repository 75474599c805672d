//! `hiirl.Mdp` (a layout-less MDP from numpy arrays) and `hiirl.World` (a map hiirl reads, or
//! an `Mdp` with its task), and the map loaders.

use crate::arrays::{self, check_shape, matrix, vec_states};
use crate::{guard, value_error};
use hiirl::world::map_file::world_of;
use hiirl::world::table::TableLayout;
use hiirl::world::{limits, Geometry, Mdp, Task, World};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

/// A deterministic tabular MDP: `next[state, action]`, a start, goals and entry costs.
#[pyclass(module = "hiirl", name = "Mdp", frozen)]
pub struct PyMdp {
    /// The table.
    pub mdp: Arc<Mdp>,
    /// The world it is the MDP of, when it came from one (so the reward nets can read the
    /// map's layout); `None` for an MDP built from arrays.
    pub world: Option<Arc<World>>,
}

/// Check and build an [`Mdp`] from Python's arguments; every refusal a `ValueError` or
/// `TypeError` in a sentence, so `Mdp::new`'s asserts never fire.
fn build_mdp(
    next: &Bound<'_, PyAny>,
    start: i64,
    goals: &Bound<'_, PyAny>,
    costs: Option<&Bound<'_, PyAny>>,
) -> PyResult<Mdp> {
    let read = arrays::ints(next, "next")?;
    let n = read.shape.first().copied().unwrap_or(0);
    let k = read.shape.get(1).copied().unwrap_or(0);
    if read.shape.len() != 2 || k == 0 || k > limits::MAX_ACTIONS {
        return Err(PyValueError::new_err(format!(
            "next must have shape (n_states, n_actions), with 1 to {} actions: next[state, \
             action] is the state that action leads to, one column per action; got shape {}",
            limits::MAX_ACTIONS,
            arrays::shape_text(&read.shape)
        )));
    }
    if n == 0 || n > u32::MAX as usize {
        return Err(PyValueError::new_err(format!(
            "next must have from 1 to {} states (rows), got {n}",
            u32::MAX
        )));
    }
    let mut table = Vec::with_capacity(read.data.len());
    for (i, &t) in read.data.iter().enumerate() {
        let t = arrays::state(t, n)
            .map_err(|why| PyValueError::new_err(format!("next[{}, {}]: {why}", i / k, i % k)))?;
        table.push(t);
    }
    let start = arrays::state(start, n).map_err(|why| value_error(format!("start: {why}")))?;
    let goals = arrays::states(goals, "goals", n)?;
    if goals.is_empty() {
        return Err(PyValueError::new_err("goals must name at least one state"));
    }
    let mut mdp = Mdp::with_actions(k, table, start, goals);
    if let Some(costs) = costs {
        let read = arrays::floats(costs, "costs")?;
        check_shape("costs", &read.shape, &[n])?;
        for (s, &c) in read.data.iter().enumerate() {
            limits::check_terrain_cost(c)
                .map_err(|why| value_error(format!("costs[{s}]: {why}")))?;
        }
        mdp = mdp.with_costs(read.data);
    }
    Ok(mdp)
}

/// `next[state, action]` as an int64 array of shape (n_states, n_actions).
fn next_array<'py>(py: Python<'py>, m: &Mdp) -> PyResult<Bound<'py, PyArray2<i64>>> {
    matrix(
        py,
        m.next.iter().map(|&s| s as i64).collect(),
        m.n_states,
        m.n_actions,
    )
}

impl PyMdp {
    /// The table.
    fn table(&self) -> &Mdp {
        &self.mdp
    }
}

impl PyWorld {
    /// The world's table.
    fn table(&self) -> &Mdp {
        &self.world.mdp
    }
}

#[pymethods]
impl PyMdp {
    /// Number of states.
    #[getter]
    fn n_states(&self) -> usize {
        self.table().n_states
    }
    /// Number of actions (5 in grid and parking worlds; a table's or an array's own).
    #[getter]
    fn n_actions(&self) -> usize {
        self.table().n_actions
    }
    /// `next[state, action]`: the state each action leads to, shape (n_states, n_actions).
    #[getter]
    fn next<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i64>>> {
        next_array(py, self.table())
    }
    /// The true cost of entering each state, shape (n_states,) (1 unless the map says).
    #[getter]
    fn costs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::vec_f64(py, self.table().cost.clone())
    }
    /// The start state.
    #[getter]
    fn start(&self) -> u32 {
        self.table().start
    }
    /// The goal states (sorted).
    #[getter]
    fn goals<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        vec_states(py, &self.table().goals)
    }
    /// An MDP from `next[state, action]` (integers, shape (n_states, n_actions)), the start, the
    /// goals and optionally the entry costs (one per state, default 1).
    #[new]
    #[pyo3(signature = (next, start, goals, costs=None))]
    fn new(
        next: &Bound<'_, PyAny>,
        start: i64,
        goals: &Bound<'_, PyAny>,
        costs: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let mdp = guard(|| build_mdp(next, start, goals, costs))?;
        Ok(PyMdp {
            mdp: Arc::new(mdp),
            world: None,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "hiirl.Mdp(n_states={}, start={}, goals={:?})",
            self.mdp.n_states, self.mdp.start, self.mdp.goals
        )
    }
}

/// A world: its MDP and the teaching task on it (stars, test and training starts).
#[pyclass(module = "hiirl", name = "World", frozen)]
pub struct PyWorld {
    /// The world.
    pub world: Arc<World>,
}

#[pymethods]
impl PyWorld {
    /// Number of states.
    #[getter]
    fn n_states(&self) -> usize {
        self.table().n_states
    }
    /// Number of actions (5 in grid and parking worlds; a table's or an array's own).
    #[getter]
    fn n_actions(&self) -> usize {
        self.table().n_actions
    }
    /// `next[state, action]`: the state each action leads to, shape (n_states, n_actions).
    #[getter]
    fn next<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i64>>> {
        next_array(py, self.table())
    }
    /// The true cost of entering each state, shape (n_states,) (1 unless the map says).
    #[getter]
    fn costs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::vec_f64(py, self.table().cost.clone())
    }
    /// The start state.
    #[getter]
    fn start(&self) -> u32 {
        self.table().start
    }
    /// The goal states (sorted).
    #[getter]
    fn goals<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        vec_states(py, &self.table().goals)
    }
    /// A table world from `mdp` and its task, checked as a map file is (a `ValueError` naming
    /// `name` otherwise): what `teach` and `replay` run on an MDP of one's own.
    #[staticmethod]
    #[pyo3(signature = (mdp, subgoals=Vec::new(), test_starts=Vec::new(), train_starts=Vec::new(), name="mdp"))]
    fn from_mdp(
        mdp: &Bound<'_, PyMdp>,
        subgoals: Vec<i64>,
        test_starts: Vec<i64>,
        train_starts: Vec<i64>,
        name: &str,
    ) -> PyResult<Self> {
        let m = &mdp.get().mdp;
        let n = m.n_states;
        let ids = |v: Vec<i64>, what: &str| -> PyResult<Vec<u32>> {
            v.into_iter()
                .map(|s| arrays::state(s, n).map_err(|why| value_error(format!("{what}: {why}"))))
                .collect()
        };
        let task = Task {
            subgoals: ids(subgoals, "subgoals")?,
            test_starts: ids(test_starts, "test_starts")?,
            train_starts: ids(train_starts, "train_starts")?,
        };
        let world = guard(|| world_of(name, m, &task).map_err(value_error))?;
        Ok(PyWorld {
            world: Arc::new(world),
        })
    }

    /// The map's short name.
    #[getter]
    fn name(&self) -> &str {
        &self.world.name
    }
    /// The map's description.
    #[getter]
    fn description(&self) -> &str {
        &self.world.description
    }
    /// The world's MDP, what the passes take (it remembers its world, so the reward nets can
    /// read the map's layout).
    #[getter]
    fn mdp(&self) -> PyMdp {
        PyMdp {
            mdp: Arc::new(self.world.mdp.clone()),
            world: Some(self.world.clone()),
        }
    }
    /// The critical subgoals (the map's stars), in the order a path from the start meets them.
    #[getter]
    fn subgoals<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        vec_states(py, &self.world.task.subgoals)
    }
    /// The test tasks' starts.
    #[getter]
    fn test_starts<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        vec_states(py, &self.world.task.test_starts)
    }
    /// The training starts (the map's start first).
    #[getter]
    fn train_starts<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        vec_states(py, &self.world.task.train_starts)
    }
    /// Whether this is a table world (no grid or parking lot: only the `tabular` and `linear`
    /// rewards read it).
    #[getter]
    fn is_table(&self) -> bool {
        self.world.layout.is_table()
    }
    /// The state's name on the map: `(row, col)` on a grid, `s7` on a table.
    fn state_label(&self, s: i64) -> PyResult<String> {
        let s = arrays::state(s, self.world.mdp.n_states).map_err(value_error)?;
        Ok(self.world.state_label(s))
    }

    fn __repr__(&self) -> String {
        format!(
            "hiirl.World(name={:?}, n_states={})",
            self.world.name, self.world.mdp.n_states
        )
    }
}

/// Read a map file (any map hiirl reads); a `ValueError` with `path:line:col: sentence` otherwise.
#[pyfunction]
pub fn load_world(path: PathBuf) -> PyResult<PyWorld> {
    let world = guard(|| hiirl::load_world(&path).map_err(value_error))?;
    Ok(PyWorld {
        world: Arc::new(world),
    })
}

/// Read a map from its text (`label` names it in errors, as a path would).
#[pyfunction]
#[pyo3(signature = (text, label="<text>"))]
pub fn parse_world(text: &str, label: &str) -> PyResult<PyWorld> {
    let world = guard(|| hiirl::parse_world(text, label).map_err(value_error))?;
    Ok(PyWorld {
        world: Arc::new(world),
    })
}

/// The MDP of `obj` (an `Mdp` or a `World`) and the world it belongs to, if any.
pub(crate) fn mdp_of(obj: &Bound<'_, PyAny>) -> PyResult<(Arc<Mdp>, Option<Arc<World>>)> {
    if let Ok(m) = obj.downcast::<PyMdp>() {
        let m = m.get();
        return Ok((m.mdp.clone(), m.world.clone()));
    }
    if let Ok(w) = obj.downcast::<PyWorld>() {
        let w = &w.get().world;
        return Ok((Arc::new(w.mdp.clone()), Some(w.clone())));
    }
    Err(PyTypeError::new_err(format!(
        "expected a hiirl.Mdp or hiirl.World, got {}",
        obj.get_type().name()?
    )))
}

/// The world a reward learner reads for `obj` (an `Mdp` or a `World`): its own world, or for an
/// MDP built from arrays a table world around it with no teaching task (the trainer and the
/// `tabular` and `linear` rewards read only the MDP and the states' count, never the task).
pub(crate) fn learner_world(obj: &Bound<'_, PyAny>) -> PyResult<Arc<World>> {
    let (mdp, world) = mdp_of(obj)?;
    if let Some(w) = world {
        return Ok(w);
    }
    let n = mdp.n_states;
    Ok(Arc::new(World {
        name: "mdp".into(),
        description: "an MDP from Python".into(),
        layout: Geometry::Table(TableLayout::new(n, &[])),
        task: Task {
            train_starts: vec![mdp.start],
            ..Task::default()
        },
        settings: Default::default(),
        mdp: (*mdp).clone(),
    }))
}

/// The world of `obj` (a `World`, a map path, or an `Mdp`: a table world with no task, which
/// the map checks refuse: `World.from_mdp` gives it one).
pub(crate) fn world_from(obj: &Bound<'_, PyAny>) -> PyResult<Arc<World>> {
    if let Ok(w) = obj.downcast::<PyWorld>() {
        return Ok(w.get().world.clone());
    }
    if let Ok(m) = obj.downcast::<PyMdp>() {
        let m = m.get();
        if let Some(w) = &m.world {
            return Ok(w.clone());
        }
        let world = guard(|| world_of("mdp", &m.mdp, &Task::default()).map_err(value_error))?;
        return Ok(Arc::new(world));
    }
    if let Ok(path) = obj.extract::<PathBuf>() {
        return Ok(load_world(path)?.world);
    }
    Err(PyTypeError::new_err(format!(
        "expected a hiirl.World, a map path or a hiirl.Mdp, got {}",
        obj.get_type().name()?
    )))
}
