//! Map files: the bundled grid maps load with the reference numbers, and every kind of bad
//! map is refused with an exact `path:line:col: message`.

use crate::support;
use hiirl::world::limits;
use hiirl::world::map_file::{load_world, parse_world};
use hiirl::world::paths::{self, Predecessors, UNREACHED};
use hiirl::world::{grid, Geometry, World, N_ACTIONS};
use proptest::prelude::*;
use std::path::Path;

fn load(path: &str) -> World {
    load_world(Path::new(path)).unwrap_or_else(|e| panic!("{path} should load: {e}"))
}

fn grid_of(world: &World) -> &grid::GridLayout {
    match &world.layout {
        Geometry::Grid(g) => g,
        _ => panic!("{} is not a grid map", world.name),
    }
}

/// Every bundled grid map against the reference numbers and the teaching-protocol rules.
fn check_grid_map(path: &str, states: usize, optimal: u32) {
    let w = load(path);
    let mdp = &w.mdp;
    assert_eq!(mdp.n_states, states, "{path}: states");
    assert_eq!(mdp.goals.len(), 1, "{path}: one goal");
    assert_eq!(
        paths::step_min(mdp, mdp.start, &mdp.goals),
        Some(optimal),
        "{path}: optimal steps"
    );

    // Test and training starts.
    assert!(
        w.task.test_starts.len() >= 5,
        "{path}: at least 5 test starts"
    );
    assert!(
        w.task.train_starts.len() >= 5,
        "{path}: the start plus at least 4 training starts"
    );
    assert_eq!(
        w.task.train_starts[0], mdp.start,
        "{path}: the start is the first training start"
    );
    for s in &w.task.test_starts {
        assert!(
            !w.task.train_starts.contains(s),
            "{path}: test start {s} is also a training start"
        );
    }
    let preds = Predecessors::new(mdp);
    let to_goal = paths::distances_to(mdp, &preds, &mdp.goals);
    for &s in w.task.test_starts.iter().chain(&w.task.train_starts) {
        assert_ne!(
            to_goal[s as usize], UNREACHED,
            "{path}: the goal is reachable from {s}"
        );
    }

    // Subgoals: on every shortest path from the start, in path order, and critical
    // (exactly one cell at that distance lies on a shortest path).
    let from_start = paths::distances_from(mdp, mdp.start);
    let on_shortest =
        |s: usize| from_start[s] != UNREACHED && from_start[s] + to_goal[s] == optimal;
    let mut last = 0;
    for &g in &w.task.subgoals {
        let g = g as usize;
        assert!(
            on_shortest(g),
            "{path}: subgoal {} is on a shortest path",
            w.state_label(g as u32)
        );
        assert!(from_start[g] > last, "{path}: subgoals are in path order");
        last = from_start[g];
        let same_depth = (0..mdp.n_states)
            .filter(|&s| on_shortest(s) && from_start[s] == from_start[g])
            .count();
        assert_eq!(
            same_depth,
            1,
            "{path}: every shortest path passes {}",
            w.state_label(g as u32)
        );
    }
    let expert = paths::shortest_path(mdp, mdp.start, &mdp.goals).expect("a path");
    let mut visits = expert.states.iter();
    for g in &w.task.subgoals {
        assert!(
            visits.any(|s| s == g),
            "{path}: the expert path meets the subgoals in order"
        );
    }
}

#[test]
fn grid12_loads() {
    check_grid_map("maps/grid12.ron", 76, 24);
    let w = load("maps/grid12.ron");
    let g = grid_of(&w);
    assert_eq!((g.rows, g.cols), (12, 12));
    assert_eq!(g.cell_of(w.mdp.start), (3, 2));
    assert_eq!(g.cell_of(w.mdp.goals[0]), (8, 3));
    let cells: Vec<_> = w.task.subgoals.iter().map(|&s| g.cell_of(s)).collect();
    assert_eq!(cells, vec![(3, 6), (6, 9), (9, 10)]);
}

#[test]
fn grid16_loads() {
    check_grid_map("maps/grid16.ron", 152, 37);
    let w = load("maps/grid16.ron");
    let g = grid_of(&w);
    assert_eq!(g.cell_of(w.mdp.start), (2, 2));
    assert_eq!(g.cell_of(w.mdp.goals[0]), (11, 4));
}

#[test]
fn grid32_loads() {
    check_grid_map("maps/grid32.ron", 909, 34);
    let w = load("maps/grid32.ron");
    let g = grid_of(&w);
    assert_eq!(g.cell_of(w.mdp.start), (3, 6));
    assert_eq!(g.cell_of(w.mdp.goals[0]), (16, 27));
}

#[test]
fn grid_moves_into_walls_stay_and_table_is_consistent() {
    let w = load("maps/grid12.ron");
    let g = grid_of(&w);
    let mdp = &w.mdp;
    assert_eq!(mdp.next.len(), mdp.n_states * N_ACTIONS);
    // (1, 1) is a corner: up and left are walls, down and right are free.
    let s = g.state_at_cell(1, 1).expect("free");
    assert_eq!(mdp.step(s, 0), s);
    assert_eq!(mdp.step(s, 1), s);
    assert_eq!(mdp.step(s, 3), s);
    assert_eq!(mdp.step(s, 2), g.state_at_cell(2, 1).expect("free"));
    assert_eq!(mdp.step(s, 4), g.state_at_cell(1, 2).expect("free"));
    let offsets = [(0i64, 0i64), (-1, 0), (1, 0), (0, -1), (0, 1)];
    for s in 0..mdp.n_states as u32 {
        let (r, c) = g.cell_of(s);
        assert!(!g.is_wall(r as usize, c as usize));
        assert_eq!(g.state_at_cell(r as usize, c as usize), Some(s));
        for (a, (dr, dc)) in offsets.iter().enumerate() {
            let (nr, nc) = (r as i64 + dr, c as i64 + dc);
            let expected = if nr < 0 || nc < 0 || g.is_wall(nr as usize, nc as usize) {
                s
            } else {
                g.state_at_cell(nr as usize, nc as usize)
                    .expect("free neighbour")
            };
            assert_eq!(mdp.step(s, a), expected, "state {s} action {a}");
        }
    }
}

/// The error text of a bad fixture.
fn error_of(name: &str) -> String {
    let path = format!("tests/bad_maps/{name}.ron");
    match load_world(Path::new(&path)) {
        Ok(_) => panic!("{path} should be refused"),
        Err(e) => e.to_string(),
    }
}

macro_rules! bad_map {
    ($($name:ident => $msg:expr,)*) => {
        $(
            #[test]
            fn $name() {
                assert_eq!(error_of(stringify!($name)), format!("tests/bad_maps/{}.ron{}", stringify!($name), $msg));
            }
        )*
    };
}

bad_map! {
    syntax_error => ":4:5: cannot parse the map: Expected comma",
    bad_version => ":3:14: map format version 7 is not supported; this build reads version 1",
    unknown_field => ":17:5: cannot parse the map: Unexpected field named `train_strats` in `MapFile`, expected one of `version`, `name`, `description`, `world`, `subgoals`, `test_starts`, `train_starts`, or `settings` instead",
    unknown_cell_char => ":9:17: unknown cell character 'x' in row 2, column 3; the legend is '#' wall, '.' free, 'S' start, 'G' goal",
    terrain_unknown_char => ":10:16: unknown cell character 'x' in row 3, column 2; the legend is '#' wall, '.' free, 'S' start, 'G' goal, 'm' mud, '~' water",
    terrain_no_cost => ":16:13: terrain class 1 (\"water\") has no cost; write `cost: 4.0`, the cost of entering one of its cells",
    terrain_negative_cost => ":16:46: terrain class 1 (\"water\"): cost = -2 is out of range: it must be a finite number from 0.001 to 1000000 (a smaller cost is lost in the rounding of a path's total, and the expert could not plan on it)",
    terrain_zero_cost => ":16:46: terrain class 1 (\"water\"): cost = 0 is out of range: it must be a finite number from 0.001 to 1000000 (a smaller cost is lost in the rounding of a path's total, and the expert could not plan on it)",
    terrain_inf_cost => ":16:46: terrain class 1 (\"water\"): cost = inf is out of range: it must be a finite number from 0.001 to 1000000",
    terrain_tiny_cost => ":16:46: terrain class 1 (\"water\"): cost = 1e-300 is out of range: it must be a finite number from 0.001 to 1000000 (a smaller cost is lost in the rounding of a path's total, and the expert could not plan on it)",
    terrain_shadows_wall => ":16:20: terrain class 1 uses the character '#', which the legend keeps for itself ('#' wall, '.' free, 'S' start, 'G' goal); choose another",
    terrain_shadows_plain => ":16:20: terrain class 1 uses the character '.', which the legend keeps for itself ('#' wall, '.' free, 'S' start, 'G' goal); choose another",
    terrain_shadows_start => ":16:20: terrain class 1 uses the character 'S', which the legend keeps for itself ('#' wall, '.' free, 'S' start, 'G' goal); choose another",
    terrain_duplicate_char => ":16:20: terrain class 1 uses the character 'm', as terrain class 0 does; each class needs its own",
    terrain_duplicate_name => ":16:31: terrain class 1 is named \"mud\", as terrain class 0 is; names must differ",
    ragged_rows => ":10:13: row 3 has 6 cells but row 0 has 7; all rows must have the same length",
    no_rows => ":6:16: the grid has no rows; `cells` must list one string per row",
    no_start => ": the grid has no start cell 'S' (legend: '#' wall, '.' free, 'S' start, 'G' goal)",
    two_starts => ":11:19: a second start 'S' at Cell(4, 5); the first is at Cell(1, 1) and a map has exactly one start",
    no_goal => ": the grid has no goal cell 'G' (legend: '#' wall, '.' free, 'S' start, 'G' goal)",
    two_goals => ":11:17: a second goal 'G' at Cell(4, 3); the first is at Cell(3, 5) and a map has exactly one goal",
    goal_unreachable_from_start => ":8:15: the goal is not reachable from the start Cell(1, 1)",
    goal_unreachable_from_test_start => ":16:31: the goal is not reachable from test start Cell(1, 5)",
    goal_unreachable_from_train_start => ":17:32: the goal is not reachable from train start Cell(1, 5)",
    subgoal_unreachable => ":15:28: subgoal Cell(1, 5) is not reachable from the start Cell(1, 1)",
    subgoal_in_wall => ":15:28: subgoal Cell(2, 4) is in a wall",
    subgoal_off_grid => ":15:16: subgoal Cell(3, 7) is off the grid, which has 6 rows and 7 columns (0-based)",
    test_train_overlap => ":17:32: train start Cell(2, 1) is also a test start; test and training starts must be disjoint",
    test_start_is_start => ":16:31: test start Cell(1, 1) is the map's start, which is always a training start; test and training starts must be disjoint",
    test_starts_empty => ":16:18: `test_starts` is empty; list at least one start for the test tasks",
    duplicate_place => ":16:43: test start Cell(1, 2) is listed twice in `test_starts` (items 1 and 3, counting from 1)",
    wrong_place_kind => ":17:32: train start Pose(x: 2, y: 2, heading: 0) is a car pose, but this is a grid map; write grid places as Cell(row, col)",
    goal_as_test_start => ":16:31: test start Cell(4, 3) is already at the goal; a start must be away from it",
    parking_start_collides => ":9:16: the start pose Pose(x: 18, y: 12, heading: 0) collides: its 8x5 rectangle covers a parked car 'C' at x 20, y 12",
    parking_unknown_raster_char => ":16:21: unknown raster character 'x' at x 7, y 3; the legend is '.' free asphalt, 'y' centre-line paint, '#' white line or wall, 'C' parked car",
    grid_too_many_rows => ":264:13: the grid has 257 rows; the limit is 256",
    grid_row_too_long => ":10:13: row 2 has 300 cells; the limit is 256",
    too_many_subgoals => ":16:12304: `subgoals` lists 1025 places; the limit is 1024",
    parking_raster_too_wide => ":12:13: raster row 0 has 300 pixels; the limit is 256",
    parking_car_too_large => ":6:14: the car is 100000x1 pixels; the limit is 256 pixels each way (the raster's limit)",
    name_control_char => ":4:14: the map name contains the control character U+001B; control characters (escapes, tabs, newlines) are not allowed in it",
    description_control_char => ":5:30: the map description contains the control character U+009B; control characters (escapes, tabs, newlines) are not allowed in it",
    name_too_long => ":4:11: the map name has 65 characters; the limit is 64",
    subgoal_at_start => ":16:28: subgoal Cell(1, 1) is the map's start, which would make a subtask of zero steps; a subgoal lies between the start and the goal",
    subgoal_at_goal => ":16:16: subgoal Cell(4, 3) is at the goal, which would make a subtask of zero steps; a subgoal lies between the start and the goal",
    duplicate_subgoal => ":16:28: subgoal Cell(3, 4) is listed twice in `subgoals` (items 1 and 2, counting from 1)",
    settings_gamma_one => ":19:42: setting gamma = 1 is out of range: it must be greater than 0 and less than 1",
    settings_subgoal_tolerance_too_wide => ":19:54: setting subgoal_tolerance = 5 is out of range: it must be from 0 to 4 cells on a grid",
    settings_gamma_nan => ":19:23: setting gamma = NaN is out of range: it must be greater than 0 and less than 1",
    settings_lr_inf => ":19:20: setting lr = inf is out of range: it must be a finite number greater than 0",
    settings_lr_zero => ":19:20: setting lr = 0 is out of range: it must be a finite number greater than 0",
    settings_cost_thr_negative => ":19:26: setting cost_thr = -1 is out of range: it must be a finite number from 0 to 1000000",
    settings_iters_zero => ":19:23: setting iters = 0 is out of range: it must be from 1 to 100000",
    settings_iters_huge => ":19:23: setting iters = 18446744073709551615 is out of range: it must be from 1 to 100000",
    settings_step_thr_huge => ":19:26: setting step_thr = 4294967295 is out of range: it must be from 0 to 10000",
    settings_lambda_negative => ":19:24: setting lambda = -5 is out of range: it must be a finite number greater than 0",
    settings_alpha_lambda_two => ":19:30: setting alpha_lambda = 2 is out of range: it must be greater than 0 and at most 1",
    settings_lambda_min_above_lambda => ":19:48: setting lambda_min = 60 is out of range: it must be at most lambda, which is 50",
    invalid_utf8 => ":5:22: the map file is not valid UTF-8: byte 0xE9 at byte offset 128 starts no character; save the file as UTF-8",
    table_row_short => ":14:13: state 2's row lists 4 next states; every row must list 5, as state 0's does: one per action (write the state itself for an action that does nothing)",
    table_row_empty => ":12:13: state 0's row lists 0 next states, which sets the number of actions; it must be 1 to 32",
    table_row_too_long => ":12:13: state 0's row lists 33 next states, which sets the number of actions; it must be 1 to 32",
    table_next_out_of_range => ":16:20: state 4's next state for action 2 is 11, which is not a state: the table's states are 0 to 10",
    table_next_negative => ":17:20: state 5's next state for action 2 is -1, which is not a state: the table's states are 0 to 10",
    table_cost_count => ":24:15: `cost` lists 10 costs for 11 states; give one per state or none",
    table_cost_zero => ":24:25: state 3's cost = 0 is out of range: it must be a finite number from 0.001 to 1000000 (a smaller cost is lost in the rounding of a path's total, and the expert could not plan on it)",
    table_label_count => ":25:17: `labels` lists 10 labels for 11 states; give one per state or none",
    table_no_goal => ":27:16: the table has no goal; `goals` must list at least one state",
    table_start_out => ":26:16: the start is 12, which is not a state: the table's states are 0 to 10",
    table_place_kind => ":30:29: test start Cell(0, 6) is not a state id, but this is a table map; write places as State(id)",
    table_place_out => ":31:30: train start State(70) is not a state: the table's states are 0 to 10",
    table_goal_unreachable => ":26:16: the goal is not reachable from the start State(0)",
}

/// The bundled table map is the MDP its text writes, state by state: each row's next states,
/// the costs, the labels and the places as state ids.
#[test]
fn a_table_map_is_the_mdp_it_lists() {
    let w = load("maps/chain.ron");
    assert!(w.layout.is_table());
    let mdp = &w.mdp;
    assert_eq!(mdp.n_states, 11);
    assert_eq!(mdp.successors(0), &[0, 1, 5, 0, 0]);
    assert_eq!(mdp.successors(8), &[8, 10, 10, 7, 8]);
    assert_eq!(mdp.goals, [9]);
    assert_eq!(mdp.cost[3], 8.0);
    assert_eq!(mdp.path_cost(&[0, 1, 2, 3, 4, 9]), 12.0);
    assert_eq!(w.state_label(3), "bog");
    assert_eq!(
        (w.task.test_starts.clone(), w.task.subgoals.clone()),
        (vec![1, 6], vec![5])
    );
    assert_eq!(w.task.train_starts, [0, 2, 7]);
    assert_eq!(w.action_names(), ["a0", "a1", "a2", "a3", "a4"]);
    // The least-cost route is the longer, plain one.
    let best = hiirl::world::paths::shortest_path(mdp, mdp.start, &mdp.goals).unwrap();
    assert_eq!(best.states, [0, 5, 6, 7, 8, 10, 9]);
}

/// A table map without costs or labels costs 1 a step and names its states `s0`, `s1`, ...
#[test]
fn a_table_map_needs_only_its_next_states_start_and_goals() {
    let text = "(version: 1, name: \"t\", world: Table(next: [[0, 1, 0, 0, 0], [1, 2, 0, 1, 1], [2, 2, 2, 2, 2]], start: 0, goals: [2]), subgoals: [], test_starts: [State(1)])";
    let w = parse_world(text, "t").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((w.mdp.n_states, w.mdp.unit_costs()), (3, true));
    assert_eq!(w.state_label(1), "s1");
    // The convolutional nets have no picture to read; the tabular and linear rewards do.
    use hiirl::irl::net::{build_net, NetKind, NetShape};
    for kind in [NetKind::MapFcn, NetKind::StateCnn, NetKind::ClassFcn] {
        let err = build_net(kind, &w, NetShape::default(), 1)
            .err()
            .expect("refused");
        assert!(err.to_string().contains("use `--net tabular`"), "{err}");
    }
    for kind in [NetKind::Tabular, NetKind::Linear] {
        assert!(
            build_net(kind, &w, NetShape::default(), 1).is_ok(),
            "{kind:?}"
        );
    }
}

/// A table map has as many actions as its rows list: three here, and every pass (the expert,
/// the planner, a whole run) works with three.
#[test]
fn a_table_maps_rows_set_its_number_of_actions() {
    let text = "(version: 1, name: \"t\", world: Table(next: [[0, 1, 0], [1, 2, 0], [2, 2, 2], [3, 3, 1]], start: 0, goals: [2]), subgoals: [], test_starts: [State(3)])";
    let w = parse_world(text, "t").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((w.mdp.n_states, w.mdp.n_actions), (4, 3));
    assert_eq!(w.action_names(), ["a0", "a1", "a2"]);
    let plan = hiirl::irl::soft_value_iteration(&w.mdp, &[0.0, 0.0, 1.0, 0.0], &Default::default());
    assert_eq!((plan.policy.len(), plan.n_actions()), (12, 3));
    assert_eq!(
        plan.greedy_action(3),
        2,
        "from s3 only a2 moves towards the goal"
    );
    let mut run = hiirl::Run::new(
        &w,
        hiirl::Method::HiIrl,
        hiirl::ProtocolConfig::for_world(&w),
        hiirl::TrainConfig::for_world_net(&w, hiirl::NetKind::Tabular),
        1,
    )
    .unwrap();
    run.run(&w, &mut hiirl::AutoExpert, Some(3), &mut |_| {})
        .unwrap();
    let last = run.protocol.curve().last().unwrap();
    assert_eq!(
        last.eval.reached, 1,
        "the agent reaches the goal from the test start"
    );
}

/// A table map of one action, and one of the most actions a table may have, load and plan.
#[test]
fn a_table_map_takes_one_to_thirty_two_actions() {
    for k in [1usize, hiirl::world::limits::MAX_ACTIONS] {
        // A corridor of 3 states, the goal at its end: action 0 moves right, the rest stay.
        let row = |s: usize| {
            let mut r = vec![s; k];
            r[0] = (s + 1).min(2);
            format!("{r:?}")
        };
        let rows: Vec<String> = (0..3).map(row).collect();
        let text = format!("(version: 1, name: \"t\", world: Table(next: [{}], start: 0, goals: [2]), subgoals: [], test_starts: [State(1)])", rows.join(", "));
        let w = parse_world(&text, "t").unwrap_or_else(|e| panic!("{k} actions: {e}"));
        assert_eq!(w.mdp.n_actions, k);
        let plan = hiirl::irl::soft_value_iteration(&w.mdp, &[0.0, 0.0, 1.0], &Default::default());
        assert_eq!(
            (plan.n_actions(), plan.greedy_action(1)),
            (k, 0),
            "{k} actions"
        );
        let best = hiirl::world::paths::shortest_path(&w.mdp, 1, &w.mdp.goals).unwrap();
        assert_eq!(best.states, [1, 2]);
    }
}

/// grid12's text with its line endings and start changed must load as the same world.
fn loads_like_grid12(src: &str) {
    let w = parse_world(src, "m").unwrap_or_else(|e| panic!("{e}"));
    let reference = load("maps/grid12.ron");
    assert_eq!(w.name, reference.name);
    assert_eq!(w.description, reference.description);
    assert_eq!(w.mdp.next, reference.mdp.next);
    assert_eq!(w.task.subgoals, reference.task.subgoals);
    assert_eq!(w.task.test_starts, reference.task.test_starts);
    assert_eq!(w.task.train_starts, reference.task.train_starts);
}

#[test]
fn a_bom_crlf_and_cr_only_endings_are_accepted() {
    let src = std::fs::read_to_string("maps/grid12.ron").expect("read");
    assert!(src.contains('\n') && !src.contains('\r'));
    loads_like_grid12(&format!("\u{feff}{src}"));
    loads_like_grid12(&src.replace('\n', "\r\n"));
    loads_like_grid12(&src.replace('\n', "\r"));
    // Positions stay right: a bad cell on line 4 of a BOM + CR-only file is at 4:col.
    let bad = "\u{feff}(\rversion: 1,\rname: \"t\",\rworld: Grid(cells: [\"#Sx#\"]),\rtest_starts: [],\r)";
    let err = parse_world(bad, "t").unwrap_err().to_string();
    assert!(
        err.starts_with("t:4:24: unknown cell character 'x'"),
        "{err}"
    );
}

#[test]
fn a_bom_is_skipped_in_file_bytes_too() {
    let mut bytes = "\u{feff}".as_bytes().to_vec();
    bytes.extend(std::fs::read("maps/grid12.ron").expect("read"));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bom.ron");
    std::fs::write(&path, &bytes).unwrap();
    let w = load_world(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(w.mdp.n_states, load("maps/grid12.ron").mdp.n_states);
}

#[test]
fn a_file_over_the_size_cap_is_refused_unread() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("huge.ron");
    let file = std::fs::File::create(&path).expect("create");
    // A sparse file: its length is over the cap, but nothing has to be written or read.
    file.set_len(limits::MAX_MAP_BYTES + 1).expect("set_len");
    let start = std::time::Instant::now();
    let err = load_world(&path).unwrap_err().to_string();
    assert_eq!(
        err,
        format!(
            "{}: the map file is larger than the limit of 4194304 bytes (4 MiB)",
            path.display()
        )
    );
    assert!(start.elapsed().as_secs() < 2, "{:?}", start.elapsed());
    // Text over the cap handed to the parser directly is refused the same way.
    let text = " ".repeat(limits::MAX_MAP_BYTES as usize + 1);
    let err = parse_world(&text, "t").unwrap_err().to_string();
    assert!(
        err.starts_with("t: the map file is larger than the limit"),
        "{err}"
    );
}

#[test]
fn a_directory_is_refused() {
    let err = load_world(Path::new("tests/bad_maps"))
        .unwrap_err()
        .to_string();
    assert_eq!(
        err,
        "tests/bad_maps: the map path is a directory, not a map file; give a regular file or a pipe"
    );
}

#[test]
fn settings_within_range_load() {
    let src = std::fs::read_to_string("maps/grid12.ron").expect("read");
    let tail = src.rfind(')').expect("closing paren");
    let with = |settings: &str| {
        format!(
            "{},\n    settings: ({settings}),\n)",
            src[..tail].trim_end().trim_end_matches(',')
        )
    };
    let w = parse_world(
        &with("step_thr: Some(10000), gamma: Some(0.5), lr: Some(1e-4), iters: Some(100000), lambda: Some(200.0), alpha_lambda: Some(1.0), lambda_min: Some(200.0)"),
        "m",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(w.settings.iters, Some(100_000));
    assert_eq!(w.settings.alpha_lambda, Some(1.0));
    // lambda_min is compared with the default lambda (1000) when the map gives none.
    let err = parse_world(&with("lambda_min: Some(1000.5)"), "m")
        .unwrap_err()
        .to_string();
    assert!(
        err.ends_with(
            "setting lambda_min = 1000.5 is out of range: it must be at most lambda, which is 1000"
        ),
        "{err}"
    );
}

#[test]
fn a_missing_file_is_an_io_error() {
    let err = load_world(Path::new("tests/bad_maps/does_not_exist.ron"))
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("tests/bad_maps/does_not_exist.ron: cannot read the map file: "),
        "{err}"
    );
}

#[test]
fn the_start_is_prepended_to_train_starts() {
    let src = std::fs::read_to_string("maps/grid12.ron").expect("read");
    let src = src.replace(
        "train_starts: [Cell(3, 2), Cell(2, 2),",
        "train_starts: [Cell(2, 2),",
    );
    let w = parse_world(&src, "m").expect("valid");
    let g = grid_of(&w);
    let cells: Vec<_> = w.task.train_starts.iter().map(|&s| g.cell_of(s)).collect();
    assert_eq!(cells, vec![(3, 2), (2, 2), (4, 2), (3, 1), (3, 3)]);
    let src = src.replace(
        "train_starts: [Cell(2, 2),",
        "train_starts: [Cell(2, 2), Cell(3, 2),",
    );
    let w = parse_world(&src, "m").expect("valid");
    let cells: Vec<_> = w.task.train_starts.iter().map(|&s| g.cell_of(s)).collect();
    assert_eq!(cells, vec![(3, 2), (2, 2), (4, 2), (3, 1), (3, 3)]);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(support::fuzz_cases()))]

    /// Any mutation of a valid map is loaded or refused, never a panic; a refusal names the path.
    #[test]
    fn mutated_maps_never_panic(edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<char>(), 0u8..3), 1..6)) {
        let mut src: Vec<char> = std::fs::read_to_string("maps/grid12.ron").expect("read").chars().collect();
        for (at, ch, op) in edits {
            if src.is_empty() {
                break;
            }
            let i = at.index(src.len());
            match op {
                0 => src[i] = ch,
                1 => src.insert(i, ch),
                _ => { src.remove(i); }
            }
        }
        let src: String = src.into_iter().collect();
        if let Err(e) = parse_world(&src, "fuzz.ron") {
            prop_assert!(e.to_string().starts_with("fuzz.ron"));
        }
    }

    /// Edits that keep the RON mostly valid (cell and digit characters) reach the semantic
    /// checks; they too load or refuse, never panic.
    #[test]
    fn cell_and_digit_edits_never_panic(edits in proptest::collection::vec((any::<prop::sample::Index>(), prop::sample::select(vec!['#', '.', 'S', 'G', 'x', '0', '1', '2', '3', '9'])), 1..8)) {
        let mut src: Vec<char> = std::fs::read_to_string("maps/grid12.ron").expect("read").chars().collect();
        for (at, ch) in edits {
            let i = at.index(src.len());
            if src[i] == '#' || src[i] == '.' || src[i] == 'S' || src[i] == 'G' || src[i].is_ascii_digit() {
                src[i] = ch;
            }
        }
        let src: String = src.into_iter().collect();
        if let Err(e) = parse_world(&src, "fuzz.ron") {
            prop_assert!(e.to_string().starts_with("fuzz.ron"));
        }
    }

    /// Arbitrary text never panics.
    #[test]
    fn arbitrary_text_never_panics(src in "[()\\[\\]:,\"#./*a-zSG0-9 \n]{0,200}") {
        let _ = parse_world(&src, "fuzz.ron");
    }
}

/// grid12's text with a `settings: (...)` entry added before its closing parenthesis.
fn grid12_with_settings(settings: &str) -> String {
    let src = std::fs::read_to_string("maps/grid12.ron").expect("read");
    let tail = src.rfind(')').expect("closing paren");
    let body = src[..tail].trim_end().trim_end_matches(',');
    format!("{body},\n    settings: ({settings}),\n)\n")
}

/// A float as RON writes it (`NaN`, `inf`, `-inf`, `0.5`, `1e300`).
fn ron_float(v: f64) -> String {
    ron::to_string(&v).expect("a float serialises")
}

/// Values a hostile settings block might hold: non-finite, zero, negative, tiny, huge, normal.
fn wild_float() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(1.0),
        Just(f64::MAX),
        Just(f64::MIN_POSITIVE),
        -1e6f64..1e6,
        0.0f64..1.0,
    ]
}

/// A small parking lot with the given car, step, start, target and tolerance.
fn small_parking(
    car: (i32, i32),
    step: i32,
    start: (i32, i32, u8),
    target: (i32, i32, u8),
    tolerance: i32,
) -> String {
    let rows: Vec<String> = (0..6).map(|_| "\"............\"".to_string()).collect();
    format!(
        "(version: 1, name: \"p\", world: Parking(car: (length: {}, width: {}), step: {step}, start: (x: {}, y: {}, heading: {}), target: (x: {}, y: {}, heading: {}), tolerance: {tolerance}, raster: [{}]), test_starts: [Pose(x: {}, y: {}, heading: 0)])",
        car.0, car.1, start.0, start.1, start.2, target.0, target.1, target.2, rows.join(", "), start.0.wrapping_add(1), start.1
    )
}

fn wild_i32() -> impl Strategy<Value = i32> {
    prop_oneof![
        Just(i32::MAX),
        Just(i32::MIN),
        Just(0),
        Just(-1),
        -3i32..20,
        any::<i32>()
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(support::fuzz_cases()))]

    /// A grid with more rows or longer rows than the limit is refused (never built, never a panic).
    #[test]
    fn oversized_grids_are_refused(big in (limits::MAX_GRID_SIDE + 1)..(2 * limits::MAX_GRID_SIDE), small in 1usize..4, tall in any::<bool>()) {
        let (rows, cols) = if tall { (big, small) } else { (small, big) };
        let mut cells: Vec<String> = (0..rows).map(|_| ".".repeat(cols)).collect();
        cells[0].replace_range(0..1, "S");
        let last = cells.len() - 1;
        cells[last].replace_range(cols - 1.., "G");
        let cells: Vec<String> = cells.iter().map(|r| format!("{r:?}")).collect();
        let src = format!("(version: 1, name: \"big\", world: Grid(cells: [{}]), test_starts: [Cell(0, 0)])", cells.join(","));
        let err = parse_world(&src, "fuzz.ron").map(|_| ()).unwrap_err().to_string();
        prop_assert!(err.starts_with("fuzz.ron:") && err.ends_with("the limit is 256"), "{}", err);
    }

    /// Every float setting is accepted exactly when its range in `limits` allows it, and a
    /// refusal names the setting; NaN, infinities and negatives never get through.
    #[test]
    fn float_settings_follow_the_limits(key in 0usize..5, v in wild_float()) {
        let lambda = hiirl::irl::irlff::TrainConfig::default().lambda;
        let (name, ok) = match key {
            0 => ("gamma", limits::check_gamma(v)),
            1 => ("lr", limits::check_lr(v)),
            2 => ("lambda", limits::check_lambda(v)),
            3 => ("alpha_lambda", limits::check_alpha_lambda(v)),
            _ => ("lambda_min", limits::check_lambda_min(v, lambda)),
        };
        let src = grid12_with_settings(&format!("{name}: Some({})", ron_float(v)));
        match (parse_world(&src, "fuzz.ron"), ok) {
            (Ok(w), Ok(())) => prop_assert!(v.is_finite() && v > 0.0, "{} accepted {}", name, w.name),
            (Err(e), Err(why)) => prop_assert!(e.to_string().ends_with(&format!("setting {why}")), "{}", e),
            (Ok(_), Err(why)) => prop_assert!(false, "accepted although {}", why),
            (Err(e), Ok(())) => prop_assert!(false, "{} = {} refused: {}", name, v, e),
        }
    }

    /// Integer settings likewise, over their whole type.
    #[test]
    fn integer_settings_follow_the_limits(iters in prop_oneof![Just(0u64), Just(u64::MAX), 0u64..200_000, any::<u64>()], step_thr in prop_oneof![Just(u32::MAX), 0u32..20_000, any::<u32>()]) {
        let src = grid12_with_settings(&format!("iters: Some({iters}), step_thr: Some({step_thr})"));
        let ok = limits::check_iters(iters as usize).is_ok() && limits::check_step_thr(step_thr).is_ok();
        let got = parse_world(&src, "fuzz.ron");
        prop_assert_eq!(got.is_ok(), ok, "{:?}", got.err().map(|e| e.to_string()));
    }

    /// A name or description with a control character anywhere is refused; without one it loads.
    #[test]
    fn control_characters_in_text_are_refused(chars in proptest::collection::vec(prop::sample::select(vec!['a', 'Z', ' ', 'é', '→', '\u{1b}', '\u{7}', '\u{9b}', '\n', '\t', '\r', '\u{7f}', '\0']), 1..12), in_name in any::<bool>()) {
        let text: String = chars.iter().collect();
        let escaped: String = chars.iter().map(|c| format!("\\u{{{:x}}}", u32::from(*c))).collect();
        let src = std::fs::read_to_string("maps/grid12.ron").expect("read");
        let src = if in_name {
            src.replacen("name: \"grid12\"", &format!("name: \"{escaped}\""), 1)
        } else {
            let start = src.find("description: \"").expect("description") + "description: \"".len();
            let end = start + src[start..].find('"').expect("end quote");
            format!("{}{escaped}{}", &src[..start], &src[end..])
        };
        let control = text.chars().any(char::is_control);
        match parse_world(&src, "fuzz.ron") {
            Ok(w) => {
                prop_assert!(!control);
                prop_assert!(!w.name.chars().chain(w.description.chars()).any(char::is_control));
            }
            Err(e) => {
                let e = e.to_string();
                prop_assert!(control || text.trim().is_empty(), "{}", e);
            }
        }
    }

    /// Extreme car sizes, steps, poses and tolerances in a parking map load or are refused,
    /// never a panic or an overflow.
    #[test]
    fn extreme_parking_numbers_never_panic(car in (wild_i32(), wild_i32()), step in wild_i32(), start in (wild_i32(), wild_i32(), 0u8..6), target in (wild_i32(), wild_i32(), 0u8..6), tolerance in wild_i32()) {
        let src = small_parking(car, step, start, target, tolerance);
        if let Err(e) = parse_world(&src, "fuzz.ron") {
            prop_assert!(e.to_string().starts_with("fuzz.ron"));
        }
    }
}

/// The expert's least-cost paths on a unit-cost map are exactly the breadth-first paths of
/// before (lowest action first), from every start to the goal and to every subgoal.
fn check_dijkstra_matches_bfs(path: &str) {
    let w = load(path);
    let mdp = &w.mdp;
    assert!(mdp.unit_costs(), "{path}: a unit-cost map");
    let preds = Predecessors::new(mdp);
    let mut target_sets = vec![mdp.goals.clone()];
    target_sets.extend(w.task.subgoals.iter().map(|&g| vec![g]));
    for targets in &target_sets {
        let bfs = paths::distances_to(mdp, &preds, targets);
        let cost = paths::dijkstra_to(mdp, &preds, targets);
        assert_eq!(paths::costs_to(mdp, &preds, targets), cost);
        for s in 0..mdp.n_states {
            let d = bfs[s];
            let expected = if d == UNREACHED {
                f64::INFINITY
            } else {
                f64::from(d)
            };
            assert_eq!(cost[s], expected, "{path}: cost-to-go of state {s}");
        }
        for &s in w
            .task
            .test_starts
            .iter()
            .chain(&w.task.train_starts)
            .chain(&w.task.subgoals)
        {
            let old = paths::path_along(mdp, &bfs, s);
            let new = paths::shortest_path(mdp, s, targets);
            assert_eq!(new, old, "{path}: the expert's path from state {s}");
            if let Some(p) = &new {
                assert_eq!(mdp.path_cost(&p.states), p.len() as f64);
            }
        }
    }
}

#[test]
fn dijkstra_paths_equal_bfs_paths_on_every_unit_cost_map() {
    for map in [
        "maps/grid12.ron",
        "maps/grid16.ron",
        "maps/grid32.ron",
        "maps/parking.ron",
    ] {
        check_dijkstra_matches_bfs(map);
    }
}

/// A bundled terrain map: its states, classes, least costs from the start and the test starts,
/// and the place rules (starts reach the goal, test and training starts disjoint, the expert
/// path from the start meets the subgoals in order).
fn check_terrain_map(path: &str, states: usize, start_cost: f64, test_costs: &[f64]) -> World {
    let w = load(path);
    let mdp = &w.mdp;
    let g = grid_of(&w);
    assert_eq!(mdp.n_states, states, "{path}: states");
    let names: Vec<(char, &str, f64)> = g
        .terrains
        .iter()
        .map(|t| (t.ch, t.name.as_str(), t.cost))
        .collect();
    assert_eq!(
        names,
        vec![
            ('m', "mud", 4.0),
            ('r', "river", 20.0),
            ('=', "bridge", 1.0)
        ]
    );
    assert!(!mdp.unit_costs(), "{path}: has costs");
    assert_eq!(
        paths::cost_min(mdp, mdp.start, &mdp.goals),
        Some(start_cost),
        "{path}: optimal cost from the start"
    );
    let oracle = hiirl::teach::eval::oracle_cost(&w);
    assert_eq!(oracle, test_costs, "{path}: optimal test costs");
    assert_eq!(w.task.train_starts[0], mdp.start);
    assert!(w.task.train_starts.len() >= 5 && w.task.test_starts.len() >= 5);
    for s in &w.task.test_starts {
        assert!(!w.task.train_starts.contains(s), "{path}: {s} is both");
    }
    for &s in w.task.test_starts.iter().chain(&w.task.train_starts) {
        assert!(paths::cost_min(mdp, s, &mdp.goals).is_some());
    }
    let expert = paths::shortest_path(mdp, mdp.start, &mdp.goals).expect("a path");
    assert_eq!(mdp.path_cost(&expert.states), start_cost);
    let mut visits = expert.states.iter();
    for sg in &w.task.subgoals {
        assert!(visits.any(|s| s == sg), "{path}: subgoals in path order");
    }
    // The learners' costs are hidden, but the nets see the class of each cell.
    let river = g.terrain.iter().filter(|k| **k == Some(1)).count();
    assert!(river > 0, "{path}: has river cells");
    w
}

#[test]
fn terrain16_loads_with_the_research_costs() {
    let w = check_terrain_map(
        "maps/terrain16.ron",
        211,
        45.0,
        &[40.0, 38.0, 37.0, 46.0, 44.0, 40.0],
    );
    let mean = hiirl::teach::eval::oracle_cost_mean(&w);
    assert!((mean - 40.83).abs() < 0.005, "oracle mean cost {mean}");
    assert_eq!(hiirl::teach::eval::eval_cost_cap(&w), 138.0);
    let g = grid_of(&w);
    let cells: Vec<_> = w.task.subgoals.iter().map(|&s| g.cell_of(s)).collect();
    assert_eq!(cells, vec![(10, 7)]);
}

#[test]
fn terrain32_loads_with_the_research_costs() {
    let w = check_terrain_map(
        "maps/terrain32.ron",
        962,
        89.0,
        &[76.0, 74.0, 76.0, 89.0, 88.0, 85.0],
    );
    let mean = hiirl::teach::eval::oracle_cost_mean(&w);
    assert!((mean - 81.33).abs() < 0.005, "oracle mean cost {mean}");
    assert_eq!(hiirl::teach::eval::eval_cost_cap(&w), 267.0);
    let g = grid_of(&w);
    let cells: Vec<_> = w.task.subgoals.iter().map(|&s| g.cell_of(s)).collect();
    assert_eq!(cells, vec![(17, 16), (20, 31)]);
}

proptest! {
    /// A terrain class's cost and the `cost_thr` setting load exactly when the limits allow
    /// them, and are refused otherwise at their place with the limit's sentence.
    #[test]
    fn terrain_costs_and_cost_thr_follow_the_limits(cost in wild_float(), thr in wild_float()) {
        let text = std::fs::read_to_string("tests/bad_maps/terrain_no_cost.ron").unwrap();
        let src = text
            .replace("name: \"water\")", &format!("name: \"water\", cost: {})", ron_float(cost)))
            .replace("    test_starts:", &format!("    settings: (cost_thr: Some({})),\n    test_starts:", ron_float(thr)));
        let cost_ok = limits::check_terrain_cost(cost);
        let thr_ok = limits::check_cost_thr(thr);
        match parse_world(&src, "fuzz.ron") {
            Ok(w) => {
                prop_assert!(cost_ok.is_ok() && thr_ok.is_ok(), "accepted {} {}", cost, thr);
                prop_assert_eq!(w.settings.cost_thr, Some(thr));
            }
            Err(e) => {
                let e = e.to_string();
                let why = thr_ok.err().map(|w| format!("setting {w}")).or(cost_ok.err());
                prop_assert!(why.is_some_and(|w| e.ends_with(&w)), "{}", e);
            }
        }
    }
}

#[test]
fn grid_subgoals_are_exact_unless_the_map_sets_a_radius() {
    for name in ["grid12", "grid16", "grid32", "terrain16", "terrain32"] {
        let w = load_world(Path::new(&format!("maps/{name}.ron"))).unwrap();
        assert!(w.mdp.near.is_empty(), "{name}");
        for &g in &w.task.subgoals {
            assert_eq!(w.mdp.region(g), vec![g], "{name}");
        }
    }
    let text = std::fs::read_to_string("maps/grid12.ron").unwrap();
    let end = text
        .trim_end()
        .strip_suffix(')')
        .expect("a map ends with ')'");
    let text = format!("{end}    settings: (subgoal_tolerance: Some(1)),\n)\n");
    let w = parse_world(&text, "grid12-wide.ron").unwrap();
    let Geometry::Grid(g) = &w.layout else {
        panic!("grid12 is a grid")
    };
    for s in 0..w.mdp.n_states as u32 {
        let (r, c) = g.cell_of(s);
        let mut want: Vec<u32> = (0..w.mdp.n_states as u32)
            .filter(|&t| {
                let (tr, tc) = g.cell_of(t);
                t != s && tr.abs_diff(r) <= 1 && tc.abs_diff(c) <= 1
            })
            .collect();
        want.sort_unstable();
        assert_eq!(w.mdp.near[s as usize], want, "state {s}");
    }
}

#[test]
fn parking_subgoals_are_reached_within_the_success_tolerance() {
    let w = load_world(Path::new("maps/parking.ron")).unwrap();
    let Geometry::Parking(p) = &w.layout else {
        panic!("parking is a parking lot")
    };
    let brute = |t: u32| -> Vec<u32> {
        let pt = p.poses[t as usize];
        let mut v: Vec<u32> = (0..w.mdp.n_states as u32)
            .filter(|&s| {
                let ps = p.poses[s as usize];
                ps.heading == pt.heading && p.corner_distance(ps, pt) <= i64::from(p.tolerance)
            })
            .collect();
        v.sort_unstable();
        v
    };
    for &g in &w.task.subgoals {
        let mut region = w.mdp.region(g);
        assert_eq!(region[0], g);
        region.sort_unstable();
        assert_eq!(region, brute(g));
        assert!(
            region.len() > 1,
            "a subgoal pose has neighbours within tolerance"
        );
    }
    // The goal is the same rule around the target pose.
    let target = p.state_of(p.target).expect("the target pose is a state");
    let mut region = w.mdp.region(target);
    region.sort_unstable();
    assert_eq!(region, w.mdp.goals);
}

/// The one way into a map hashes the file's bytes as read, byte-order mark and CRLF kept: a
/// shard's record, a session's `MapRef` and the SHA-256 of the file agree.
#[test]
fn a_map_source_hashes_the_file_bytes_for_shards_and_saves_alike() {
    use hiirl::world::map_file::{sha256_hex, MapSource};
    assert_eq!(
        sha256_hex(b"abc"),
        "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
    );
    let text = std::fs::read_to_string("maps/grid12.ron").unwrap();
    let odd = format!("\u{feff}{}", text.replace('\n', "\r\n"));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("odd.ron");
    std::fs::write(&path, &odd).unwrap();
    let of_bytes = sha256_hex(&std::fs::read(&path).unwrap());
    let (world, record) = hiirl::teach::shard::load_map(&path).unwrap();
    let source = MapSource::read(&path).unwrap();
    assert_eq!(world.name, "grid12");
    assert_eq!(record.sha256, of_bytes);
    assert_eq!(source.sha256, of_bytes);
    assert_eq!(hiirl::store::MapRef::of(&source).sha256, of_bytes);
    assert_eq!(source.text.as_bytes(), odd.as_bytes());
}

/// L8: map and terrain-class names holding a bidirectional control or a zero-width character
/// are refused at the character's line:col (they would print reordered or look like another).
#[test]
fn names_with_bidi_or_zero_width_characters_are_refused() {
    let src = std::fs::read_to_string("maps/grid12.ron").expect("read");
    for (ch, kind) in [
        ('\u{202E}', "a bidirectional control"),
        ('\u{2066}', "a bidirectional control"),
        ('\u{200F}', "a bidirectional control"),
        ('\u{200B}', "a zero-width character"),
        ('\u{FEFF}', "a zero-width character"),
    ] {
        let bad = src.replacen("name: \"grid12\"", &format!("name: \"gr{ch}id\""), 1);
        assert_ne!(bad, src);
        let line = bad.lines().position(|l| l.contains("name: \"gr")).unwrap() + 1;
        let text = bad.lines().nth(line - 1).unwrap();
        let col = text[..text.find(ch).unwrap()].chars().count() + 1;
        let err = parse_world(&bad, "m.ron").unwrap_err().to_string();
        assert_eq!(
            err,
            format!(
                "m.ron:{line}:{col}: the map name contains U+{:04X}, {kind}, at character 3; invisible formatting characters are not allowed in a name (they change how it prints)",
                u32::from(ch)
            )
        );
    }
    // The escaped form is refused the same way.
    let bad = src.replacen("name: \"grid12\"", "name: \"evil\\u{202e}gnp.ron\"", 1);
    let err = parse_world(&bad, "m.ron").unwrap_err().to_string();
    assert!(err.contains("the map name contains U+202E"), "{err}");

    let terrain = std::fs::read_to_string("maps/terrain16.ron").expect("read");
    let w = parse_world(&terrain, "t.ron").expect("terrain16 loads");
    let Geometry::Grid(g) = &w.layout else {
        panic!("grid")
    };
    let name = g.terrains[0].name.clone();
    let needle = format!("name: \"{name}\"");
    assert!(terrain.contains(&needle), "{needle}");
    let bad = terrain.replacen(&needle, &format!("name: \"{name}\u{200B}\""), 1);
    let err = parse_world(&bad, "t.ron").unwrap_err().to_string();
    assert!(
        err.contains("the name of terrain class 0 contains U+200B, a zero-width character"),
        "{err}"
    );
    assert!(err.starts_with("t.ron:"), "{err}");
}

/// L4: a setting that does not parse is named, with what to write, at its value's line:col
/// (serde alone says "Integer is out of bounds" or "Expected option").
#[test]
fn settings_parse_errors_name_the_setting() {
    let src = grid12_with_settings("subgoal_tolerance: Some(-1)");
    let line = src.lines().position(|l| l.contains("settings:")).unwrap() + 1;
    let col = src.lines().nth(line - 1).unwrap().find("Some(-1)").unwrap() + 1;
    let err = parse_world(&src, "m.ron").unwrap_err().to_string();
    assert!(
        err.starts_with(&format!("m.ron:{line}:{col}: setting subgoal_tolerance ")),
        "{err}"
    );
    assert!(
        err.contains("a whole number") && err.contains("Some(3)"),
        "{err}"
    );

    let src = grid12_with_settings("step_thr: Some(4), cost_thr: 3.0");
    let col = src.lines().nth(line - 1).unwrap().find("3.0").unwrap() + 1;
    let err = parse_world(&src, "m.ron").unwrap_err().to_string();
    assert!(
        err.starts_with(&format!("m.ron:{line}:{col}: setting cost_thr ")),
        "{err}"
    );
    assert!(err.ends_with("write Some(3.0)"), "{err}");

    // A bare whole number for a whole-number setting only lacks its Some(..).
    let err = parse_world(&grid12_with_settings("iters: 50"), "m.ron")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("setting iters ") && err.ends_with("write Some(50)"),
        "{err}"
    );
    // Errors that are not in a setting's value read as before.
    let err = parse_world(&grid12_with_settings("bogus: Some(1)"), "m.ron")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("cannot parse the map: Unexpected field named `bogus`"),
        "{err}"
    );
}

// --- Generated worlds and the benchmark of worlds (issue 29) ---

/// Every family, as `hiirl generate` names it.
const FAMILIES: [&str; 6] = ["open", "gated", "rooms", "maze", "classes", "tworoutes"];

/// `hiirl generate FAMILY` writes, for every family, a file the real loader reads from disk with
/// test starts and stars, and `hiirl info` checks it.
#[test]
fn every_generated_family_writes_a_map_the_loader_and_info_read() {
    let dir = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_hiirl");
    for family in FAMILIES {
        let path = dir.path().join(format!("{family}.ron"));
        let out = std::process::Command::new(bin)
            .args([
                "generate", family, "--seed", "11", "--size", "18x14", "--out",
            ])
            .arg(&path)
            .output()
            .unwrap();
        support::assert_ok(&out);
        let w = load_world(&path).unwrap();
        assert_eq!(w.name, format!("{family}-11"));
        assert!(
            !w.task.test_starts.is_empty() && !w.task.subgoals.is_empty(),
            "{family}"
        );
        let info = std::process::Command::new(bin)
            .arg("info")
            .arg(&path)
            .output()
            .unwrap();
        support::assert_ok(&info);
    }
}

/// docs/tools/suite.py reads results.json and prints, per family and method, the share of runs
/// ending within 5% of the oracle, the worst final ratio, the median steps to a stable oracle
/// (over the runs that reached it) and each failing run's worst test start.
#[test]
fn the_suite_table_counts_final_shares_worst_runs_and_stable_steps() {
    let dir = tempfile::tempdir().unwrap();
    let run = |map: &str, method: &str, seed: u64, curve: &str, extra: &str| {
        format!(
            r#"{{"map": "{map}", "method": "{method}", "net": "map-fcn", "seed": {seed}, "protocol": "robust",
               "oracle_steps": 9.0, "curve": [], "oracle_cost": 10.0, "cost_curve": {curve},
               "requests": {}{extra}}}"#,
            u64::from(method == "hiirl")
        )
    };
    let runs = [
        run(
            "open-1",
            "maxent",
            1,
            "[[5, 12.0], [10, 10.2], [15, 10.4]]",
            "",
        ),
        run(
            "open-2",
            "maxent",
            2,
            "[[5, 10.0], [10, 13.0]]",
            r#", "test_start_costs": [{"start": "(1, 2)", "cost": 12.0, "optimum": 10.0},
                                      {"start": "(3, 4)", "cost": 30.0, "optimum": 10.0}]"#,
        ),
        run("open-1", "hiirl", 1, "[[5, 11.0], [8, 10.0]]", ""),
        run("rooms-3", "hiirl", 1, "[[6, 10.0], [9, 10.6]]", ""),
    ];
    let doc = format!(
        r#"{{"command": "x", "wall_seconds": 12.5, "runs": [{}]}}"#,
        runs.join(",")
    );
    std::fs::create_dir(dir.path().join("runs")).unwrap();
    std::fs::write(dir.path().join("runs/results.json"), doc).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/tools/suite.py");
    let out = std::process::Command::new("python3")
        .arg(&script)
        .arg(dir.path())
        .output()
        .expect("python3 runs docs/tools/suite.py");
    support::assert_ok(&out);
    let table = String::from_utf8(out.stdout).unwrap();
    for line in [
        "| open | maxent | 2 | 50% (1) | 1.30 (open-2 s2) | 10 (1/2) | 0 |",
        "| open | hiirl | 1 | 100% (1) | 1.00 (open-1 s1) | 8 (1/1) | 1 |",
        "| rooms | hiirl | 1 | 0% (0) | 1.06 (rooms-3 s1) | never (0/1) | 1 |",
        "| **all** | hiirl | 2 | 50% (1) | 1.06 (rooms-3 s1) | 8 (1/2) | 1 |",
        "- open-2 maxent seed 2: 1.300; worst test start (3, 4) 30 vs 10",
        "- rooms-3 hiirl seed 1: 1.060",
    ] {
        assert!(
            table.lines().any(|l| l == line),
            "no line {line:?} in\n{table}"
        );
    }
    assert!(
        table.contains("4 runs (map-fcn; protocol robust); experiments' wall time 12 s"),
        "{table}"
    );
}
