//! The parking lot against the reference: state counts, path lengths, dynamics and the map's poses.
//!
//! The world is built from `maps/parking.ron`, read here with a local mirror of the map format so
//! these tests depend only on the parking module (not on the map loader).

use hiirl::world::parking::{
    build, CarSpec, ParkingError, ParkingLayout, Pose, BACK, FORWARD, STAY, TURN_CCW, TURN_CW,
};
use hiirl::world::paths::{distances_from, shortest_path, step_min, UNREACHED};
use hiirl::world::{Mdp, StateId, N_ACTIONS};
use serde::Deserialize;
use std::time::Instant;

#[derive(Debug, Deserialize)]
#[allow(dead_code)]
struct MapFile {
    version: u32,
    name: String,
    description: String,
    world: WorldSpec,
    subgoals: Vec<Place>,
    test_starts: Vec<Place>,
    train_starts: Vec<Place>,
}

#[derive(Debug, Deserialize)]
enum WorldSpec {
    Parking {
        car: CarSpec,
        step: i32,
        start: Pose,
        target: Pose,
        tolerance: i32,
        raster: Vec<String>,
    },
}

#[derive(Debug, Deserialize)]
enum Place {
    Pose { x: i32, y: i32, heading: u8 },
}

impl Place {
    fn pose(&self) -> Pose {
        let Place::Pose { x, y, heading } = *self;
        Pose::new(x, y, heading)
    }
}

struct Loaded {
    map: MapFile,
    raster: Vec<u8>,
    width: usize,
    height: usize,
}

fn load() -> Loaded {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/maps/parking.ron");
    let text = std::fs::read_to_string(path).expect("maps/parking.ron is readable");
    let map: MapFile = ron::from_str(&text).expect("maps/parking.ron parses");
    let WorldSpec::Parking { raster, .. } = &map.world;
    let height = raster.len();
    let width = raster[0].len();
    let bytes = raster.iter().flat_map(|r| r.bytes()).collect();
    Loaded {
        raster: bytes,
        width,
        height,
        map,
    }
}

fn build_map(l: &Loaded) -> (Mdp, ParkingLayout) {
    let WorldSpec::Parking {
        car,
        step,
        start,
        target,
        tolerance,
        ..
    } = l.map.world;
    ParkingLayout::new(
        l.raster.clone(),
        l.width,
        l.height,
        car,
        step,
        target,
        tolerance,
    )
    .and_then(|lot| build(lot, start))
    .expect("the parking map builds")
}

fn world() -> (Loaded, Mdp, ParkingLayout) {
    let l = load();
    let (mdp, layout) = build_map(&l);
    (l, mdp, layout)
}

fn id(layout: &ParkingLayout, x: i32, y: i32, h: u8) -> StateId {
    layout
        .state_of(Pose::new(x, y, h))
        .unwrap_or_else(|| panic!("pose ({x}, {y}, {h}) is reachable"))
}

/// An all-asphalt raster, for the dynamics without obstacles.
fn open_layout(size: usize, car: CarSpec) -> ParkingLayout {
    ParkingLayout::new(
        vec![b'.'; size * size],
        size,
        size,
        car,
        2,
        Pose::new(0, 0, 0),
        10,
    )
    .expect("an open lot is valid")
}

#[test]
fn map_header_matches_the_reference() {
    let l = load();
    assert_eq!(l.map.version, 1);
    assert_eq!(l.map.name, "parking");
    assert_eq!((l.width, l.height), (256, 256));
    let WorldSpec::Parking {
        car,
        step,
        start,
        target,
        tolerance,
        ref raster,
    } = l.map.world;
    assert!(raster.iter().all(|r| r.len() == 256));
    assert_eq!(
        car,
        CarSpec {
            length: 80,
            width: 50
        }
    );
    assert_eq!(step, 2);
    assert_eq!(start, Pose::new(30, 30, 0));
    assert_eq!(target, Pose::new(162, 152, 0));
    assert_eq!(tolerance, 10);
}

#[test]
fn reachable_states_match_the_reference_counts() {
    let (_, mdp, layout) = world();
    assert_eq!(mdp.n_states, 5255);
    assert_eq!(layout.poses.len(), 5255);
    assert_eq!(layout.index.len(), 5255);
    let mut by_heading = [0usize; 4];
    for p in &layout.poses {
        by_heading[p.heading as usize] += 1;
    }
    assert_eq!(by_heading, [1182, 1417, 1202, 1454]);
}

#[test]
fn state_ids_follow_heading_row_column_order() {
    let (_, mdp, layout) = world();
    assert!(layout
        .poses
        .windows(2)
        .all(|w| w[0].state_order_key() < w[1].state_order_key()));
    for (s, p) in layout.poses.iter().enumerate() {
        assert_eq!(layout.state_of(*p), Some(s as StateId));
        assert_eq!(layout.pose_of(s as StateId), Some(*p));
        assert!(!layout.collides(*p));
    }
    assert_eq!(layout.pose_of(mdp.start), Some(Pose::new(30, 30, 0)));
    assert_eq!(layout.pose_of(5255), None);
}

#[test]
fn path_lengths_match_the_reference() {
    let (_, mdp, layout) = world();
    assert_eq!(step_min(&mdp, mdp.start, &mdp.goals), Some(128));
    let target = id(&layout, 162, 152, 0);
    assert!(mdp.is_goal(target));
    assert_eq!(step_min(&mdp, mdp.start, &[target]), Some(129));
    let d = distances_from(&mdp, mdp.start);
    assert!(d.iter().all(|&d| d != UNREACHED));
    assert_eq!(d.iter().max(), Some(&133));

    let path = shortest_path(&mdp, mdp.start, &mdp.goals).expect("the goal is reachable");
    assert_eq!(path.len(), 128);
    assert!(path.is_consistent(&mdp));
    assert!(mdp.is_goal(path.last()));
    // The expert's path: 32 forwards, turn cw, 61 forwards down, turn ccw, 33 forwards.
    let mut expected = vec![FORWARD as u8; 32];
    expected.push(TURN_CW as u8);
    expected.extend([FORWARD as u8; 61]);
    expected.push(TURN_CCW as u8);
    expected.extend([FORWARD as u8; 33]);
    assert_eq!(path.actions, expected);
    assert_eq!(layout.pose_of(path.last()), Some(Pose::new(160, 152, 0)));
}

#[test]
fn goal_set_is_the_success_rule() {
    let (_, mdp, layout) = world();
    let goals: Vec<Pose> = mdp
        .goals
        .iter()
        .map(|&g| layout.poses[g as usize])
        .collect();
    // Same heading and |dx| + |dy| <= 2 (8 corner coordinates, tolerance 10), at the reachable parity.
    assert_eq!(
        goals,
        vec![
            Pose::new(162, 150, 0),
            Pose::new(160, 152, 0),
            Pose::new(162, 152, 0),
            Pose::new(162, 154, 0),
        ]
    );
    for (s, p) in layout.poses.iter().enumerate() {
        assert_eq!(mdp.is_goal(s as StateId), layout.is_success(*p));
    }
    let t = Pose::new(162, 152, 0);
    assert_eq!(layout.corner_distance(Pose::new(160, 152, 0), t), 8);
    assert!(layout.is_success(Pose::new(161, 153, 0)));
    assert!(!layout.is_success(Pose::new(163, 154, 0)));
    assert!(!layout.is_success(Pose::new(162, 152, 2)));
}

#[test]
fn next_state_table_is_consistent() {
    let (_, mdp, layout) = world();
    assert_eq!(mdp.next.len(), mdp.n_states * N_ACTIONS);
    let mut refused = 0;
    let mut turn_pairs = 0;
    for s in 0..mdp.n_states as StateId {
        let pose = layout.poses[s as usize];
        assert_eq!(mdp.step(s, STAY), s, "stay is the identity");
        for a in 1..N_ACTIONS {
            let t = mdp.step(s, a);
            match layout.moved(pose, a) {
                None => {
                    refused += 1;
                    assert_eq!(t, s, "a refused move stays");
                }
                Some(q) => {
                    assert_ne!(q, pose);
                    assert_eq!(layout.state_of(q), Some(t));
                }
            }
        }
        // Inverse pairs: when neither move is refused, the second undoes the first.
        for (a, b) in [
            (FORWARD, BACK),
            (BACK, FORWARD),
            (TURN_CW, TURN_CCW),
            (TURN_CCW, TURN_CW),
        ] {
            let t = mdp.step(s, a);
            if t != s && mdp.step(t, b) != t {
                assert_eq!(
                    mdp.step(t, b),
                    s,
                    "action {b} undoes action {a} from {pose:?}"
                );
                if a >= TURN_CW {
                    turn_pairs += 1;
                }
            }
        }
    }
    assert!(refused > 0);
    assert!(turn_pairs > 4000, "{turn_pairs} turn pairs checked");
}

#[test]
fn turns_are_exact_inverses_for_the_reference_car_but_not_for_every_car() {
    // 80 x 50: the corners' mean is a half pixel in both axes, so the pivot is the even-even pixel
    // next to the centre and is the same before and after the turn: cw then ccw is the identity.
    let lot = open_layout(
        300,
        CarSpec {
            length: 80,
            width: 50,
        },
    );
    for h in 0..4u8 {
        for y in 100..104 {
            for x in 100..104 {
                let p = Pose::new(x, y, h);
                for (a, b) in [(TURN_CW, TURN_CCW), (TURN_CCW, TURN_CW)] {
                    let q = lot.moved(p, a).expect("room to turn");
                    assert_eq!(lot.moved(q, b), Some(p));
                }
            }
        }
    }
    // 80 x 51: one axis has an integer mean and one a half, so after a turn the rounding can pick
    // another pivot and cw then ccw shifts the car by a pixel.
    let odd = open_layout(
        300,
        CarSpec {
            length: 80,
            width: 51,
        },
    );
    let shifted = (0..4u8)
        .flat_map(|h| (100..102).flat_map(move |y| (100..102).map(move |x| Pose::new(x, y, h))))
        .filter(|&p| {
            let q = odd.step_pose(p, TURN_CW);
            odd.step_pose(q, TURN_CCW) != p
        })
        .count();
    assert!(shifted > 0);
}

#[test]
fn one_forward_move_and_one_turn_by_hand() {
    let (_, _, layout) = world();
    let start = Pose::new(30, 30, 0);
    // The reference's start corners: x [30, 109, 30, 109], y [30, 30, 79, 79].
    assert_eq!(
        layout.corners(start),
        [(30, 30), (109, 30), (30, 79), (109, 79)]
    );
    assert_eq!(layout.center(start), (69.5, 54.5));
    // Mean (69.5, 54.5) rounds half to even to (70, 54).
    assert_eq!(layout.pivot(start), (70, 54));

    // Forward at heading 0: every corner + (2, 0).
    let f = layout.moved(start, FORWARD).expect("forward is free");
    assert_eq!(f, Pose::new(32, 30, 0));
    assert_eq!(
        layout.corners(f),
        [(32, 30), (111, 30), (32, 79), (111, 79)]
    );

    // Turn cw (+90 degrees) about (70, 54): (x, y) -> (70 - (y - 54), 54 + (x - 70)).
    let cw = layout.moved(start, TURN_CW).expect("the start can turn");
    assert_eq!(cw, Pose::new(45, 14, 1));
    assert_eq!(layout.corners(cw), [(94, 14), (94, 93), (45, 14), (45, 93)]);
    // Turn ccw (-90 degrees): (x, y) -> (70 + (y - 54), 54 - (x - 70)).
    let ccw = layout.moved(start, TURN_CCW).expect("the start can turn");
    assert_eq!(ccw, Pose::new(46, 15, 3));
    assert_eq!(
        layout.corners(ccw),
        [(46, 94), (46, 15), (95, 94), (95, 15)]
    );
    // Odd x and y: mean (70.5, 55.5) rounds to (70, 56).
    assert_eq!(layout.pivot(Pose::new(31, 31, 0)), (70, 56));
    assert_eq!(
        layout.step_pose(Pose::new(31, 31, 0), TURN_CW),
        Pose::new(46, 17, 1)
    );
    // Forward at headings 1, 2 and 3 moves +y, -x and -y.
    let lot = open_layout(300, layout.car());
    let p = Pose::new(100, 100, 1);
    assert_eq!(lot.step_pose(p, FORWARD), Pose::new(100, 102, 1));
    assert_eq!(
        lot.step_pose(Pose::new(100, 100, 2), FORWARD),
        Pose::new(98, 100, 2)
    );
    assert_eq!(
        lot.step_pose(Pose::new(100, 100, 3), BACK),
        Pose::new(100, 102, 3)
    );
}

#[test]
fn corner_labels_rotate_with_the_car() {
    let lot = open_layout(
        300,
        CarSpec {
            length: 80,
            width: 50,
        },
    );
    let mut p = Pose::new(100, 100, 0);
    for _ in 0..8 {
        let q = lot.step_pose(p, TURN_CW);
        assert_eq!(q.heading, (p.heading + 1) % 4);
        // Each labelled corner is the previous one rotated +90 degrees about the pivot.
        let (px, py) = lot.pivot(p);
        let rotated = lot.corners(p).map(|(x, y)| (px - (y - py), py + (x - px)));
        assert_eq!(lot.corners(q), rotated);
        p = q;
    }
}

#[test]
fn collisions_name_what_they_hit() {
    let (_, _, layout) = world();
    let on_car = Pose::new(150, 40, 0);
    assert_eq!(layout.pixel(219, 45), Some(b'C'));
    assert!(layout.collides(on_car));
    assert_eq!(
        layout.collision_reason(on_car).as_deref(),
        Some("covers a parked car ('C') at x 219, y 45")
    );
    let on_wall = Pose::new(100, 140, 0);
    assert_eq!(
        layout.collision_reason(on_wall).as_deref(),
        Some("covers a white line or wall ('#') at x 160, y 140")
    );
    let outside = Pose::new(200, 30, 0);
    let why = layout.collision_reason(outside).expect("outside the frame");
    assert!(why.contains("leaves the 256x256 frame"), "{why}");
    assert!(why.contains("x 279, y 30"), "{why}");
    assert!(layout.collision_reason(Pose::new(30, 30, 7)).is_some());
    assert!(layout
        .collision_reason(Pose::new(i32::MAX, i32::MIN, 0))
        .is_some());
    assert_eq!(layout.collision_reason(Pose::new(30, 30, 0)), None);
    // Yellow paint does not block: where the expert turns, the car covers the centre line.
    let over_paint = Pose::new(94, 30, 0);
    let painted = (30..80)
        .flat_map(|y| (94..174).map(move |x| (x, y)))
        .filter(|&(x, y)| layout.pixel(x, y) == Some(b'y'))
        .count();
    assert!(painted > 0);
    assert!(!layout.collides(over_paint));
    assert!(layout.state_of(over_paint).is_some());

    // The same sentences come back as build errors.
    let l = load();
    let WorldSpec::Parking {
        car,
        step,
        target,
        tolerance,
        ..
    } = l.map.world;
    let err = ParkingLayout::new(l.raster.clone(), 256, 256, car, step, target, tolerance)
        .and_then(|lot| build(lot, on_car))
        .unwrap_err();
    assert!(matches!(err, ParkingError::BadStart { .. }));
    assert_eq!(
        err.to_string(),
        "the start pose (x 150, y 40, heading 0) covers a parked car ('C') at x 219, y 45"
    );
    let err = ParkingLayout::new(l.raster.clone(), 256, 256, car, step, on_wall, tolerance)
        .and_then(|lot| build(lot, Pose::new(30, 30, 0)))
        .unwrap_err();
    assert!(matches!(err, ParkingError::BadTarget { .. }), "{err}");
    assert!(err
        .to_string()
        .contains("covers a white line or wall ('#') at x 160, y 140"));
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let l = load();
    let WorldSpec::Parking {
        car,
        step,
        start,
        target,
        tolerance,
        ..
    } = l.map.world;
    let run = |raster: Vec<u8>,
               w: usize,
               h: usize,
               car: CarSpec,
               step: i32,
               s: Pose,
               t: Pose,
               tol: i32| {
        ParkingLayout::new(raster, w, h, car, step, t, tol)
            .and_then(|lot| build(lot, s))
            .unwrap_err()
    };
    let r = || l.raster.clone();
    let e = run(
        r()[..1000].to_vec(),
        256,
        256,
        car,
        step,
        start,
        target,
        tolerance,
    );
    assert!(
        matches!(
            e,
            ParkingError::RasterSize {
                got: 1000,
                expected: 65536,
                ..
            }
        ),
        "{e}"
    );
    let e = run(Vec::new(), 0, 0, car, step, start, target, tolerance);
    assert!(matches!(e, ParkingError::EmptyRaster { .. }), "{e}");
    let e = run(r(), usize::MAX, 2, car, step, start, target, tolerance);
    assert!(matches!(e, ParkingError::RasterSize { .. }), "{e}");
    let mut bad = r();
    bad[3 * 256 + 7] = b'x';
    let e = run(bad, 256, 256, car, step, start, target, tolerance);
    assert_eq!(
        e.to_string(),
        "the raster pixel at x 7, y 3 is 'x', but a pixel must be '.' (asphalt), 'y' (yellow paint), '#' (white line or wall) or 'C' (parked car)"
    );
    let e = run(
        r(),
        256,
        256,
        CarSpec {
            length: 0,
            width: 50,
        },
        step,
        start,
        target,
        tolerance,
    );
    assert!(matches!(e, ParkingError::BadCar { .. }), "{e}");
    let e = run(r(), 256, 256, car, 0, start, target, tolerance);
    assert!(matches!(e, ParkingError::BadStep { step: 0 }), "{e}");
    let e = run(r(), 256, 256, car, step, start, target, -1);
    assert!(matches!(e, ParkingError::BadTolerance { .. }), "{e}");
    let e = run(
        r(),
        256,
        256,
        car,
        step,
        Pose::new(-1, 30, 0),
        target,
        tolerance,
    );
    assert!(
        e.to_string()
            .starts_with("the start pose (x -1, y 30, heading 0) leaves the 256x256 frame"),
        "{e}"
    );
    let e = run(
        r(),
        256,
        256,
        car,
        step,
        Pose::new(30, 30, 4),
        target,
        tolerance,
    );
    assert!(e.to_string().contains("has heading 4"), "{e}");
    // A free target that no reachable pose gets within 0 px of (reachable x, y are even at heading 0).
    let e = run(r(), 256, 256, car, step, start, Pose::new(161, 153, 0), 0);
    assert!(
        matches!(
            e,
            ParkingError::NoGoal {
                reachable: 5255,
                ..
            }
        ),
        "{e}"
    );
    assert!(
        e.to_string()
            .starts_with("none of the 5255 poses reachable from the start"),
        "{e}"
    );
    // A huge car never fits: the start collides, no overflow.
    let e = run(
        r(),
        256,
        256,
        CarSpec {
            length: i32::MAX,
            width: i32::MAX,
        },
        step,
        start,
        Pose::new(0, 0, 0),
        tolerance,
    );
    assert!(matches!(e, ParkingError::BadTarget { .. }), "{e}");
}

#[test]
fn moves_at_the_edge_of_the_integer_range_do_not_panic() {
    let (_, _, layout) = world();
    for p in [
        Pose::new(i32::MAX, i32::MAX, 0),
        Pose::new(i32::MIN, i32::MIN, 3),
        Pose::new(i32::MAX - 1, 0, 1),
        Pose::new(0, 0, 200),
    ] {
        for a in 0..7 {
            let _ = layout.moved(p, a);
            let _ = layout.step_pose(p, a);
        }
        let _ = layout.corners(p);
        let _ = layout.center(p);
        let _ = layout.pivot(p);
        let _ = layout.is_success(p);
        let _ = layout.locate(p);
    }
}

#[test]
fn build_is_fast() {
    let l = load();
    let t0 = Instant::now();
    let (mdp, _) = build_map(&l);
    let took = t0.elapsed();
    eprintln!("parking build: {} states in {took:?}", mdp.n_states);
    // The target is well under 100 ms; the bound is loose so a busy CI machine does not fail it.
    assert!(took.as_millis() < 1000, "build took {took:?}");
}

#[test]
fn locate_explains_unreachable_poses() {
    let (_, _, layout) = world();
    assert_eq!(
        layout.locate(Pose::new(30, 30, 0)),
        Ok(id(&layout, 30, 30, 0))
    );
    let why = layout.locate(Pose::new(31, 30, 0)).unwrap_err();
    assert!(
        why.starts_with("is free but not reachable from the start"),
        "{why}"
    );
    assert!(
        why.contains("x 30, y 30") || why.contains("x 32, y 30"),
        "{why}"
    );
    let why = layout.locate(Pose::new(150, 40, 0)).unwrap_err();
    assert_eq!(why, "covers a parked car ('C') at x 219, y 45");
}

#[test]
fn map_poses_are_reachable_and_on_the_way() {
    let (l, mdp, layout) = world();
    let to_ids = |v: &[Place]| -> Vec<StateId> {
        v.iter()
            .map(|p| {
                let pose = p.pose();
                layout
                    .locate(pose)
                    .unwrap_or_else(|why| panic!("{pose:?} {why}"))
            })
            .collect()
    };
    let subgoals = to_ids(&l.map.subgoals);
    let test = to_ids(&l.map.test_starts);
    let train = to_ids(&l.map.train_starts);
    assert!((2..=4).contains(&subgoals.len()));
    assert!(test.len() >= 5);
    assert!(train.len() >= 5);
    assert_eq!(train[0], mdp.start);
    assert!(
        test.iter().all(|t| !train.contains(t)),
        "test and train starts are disjoint"
    );
    for &s in test.iter().chain(&train) {
        let p = layout.poses[s as usize];
        assert_eq!(p.heading, 0, "{p:?}");
        assert!(p.x <= 80 && p.y <= 50, "{p:?} is in the top-left region");
    }
    // start -> subgoals in order -> goal is a shortest path from every train and test start.
    let after_subgoals = {
        let mut total = 0;
        for w in subgoals.windows(2) {
            total += step_min(&mdp, w[0], &[w[1]]).expect("subgoals follow each other");
        }
        total + step_min(&mdp, *subgoals.last().unwrap(), &mdp.goals).expect("the goal follows")
    };
    let mut lengths = Vec::new();
    for &s in test.iter().chain(&train) {
        let direct = step_min(&mdp, s, &mdp.goals).expect("every start has a path to the goal");
        let via =
            step_min(&mdp, s, &[subgoals[0]]).expect("subgoal 1 is reachable") + after_subgoals;
        assert_eq!(
            via, direct,
            "the subgoals are on a shortest path from {:?}",
            layout.poses[s as usize]
        );
        lengths.push(direct);
        // The automated expert itself passes every subgoal, in order.
        let path = shortest_path(&mdp, s, &mdp.goals).unwrap();
        let mut at = 0;
        for &g in &subgoals {
            at += path.states[at..]
                .iter()
                .position(|&t| t == g)
                .unwrap_or_else(|| {
                    panic!("the expert from {:?} passes {g}", layout.poses[s as usize])
                });
        }
    }
    assert_eq!(lengths.iter().min(), Some(&104));
    assert_eq!(lengths.iter().max(), Some(&138));
}

#[test]
fn subgoal_claims_hold() {
    let (_, mdp, layout) = world();
    // Turning 2 px later than x 94 on the top lane puts the car in x 111..160: 19 moves down it
    // stops against the white wall at (160, 133).
    let late = layout.step_pose(Pose::new(96, 30, 0), TURN_CW);
    assert_eq!(late, Pose::new(111, 14, 1));
    let mut p = late;
    let mut moves = 0;
    while let Some(q) = layout.moved(p, FORWARD) {
        p = q;
        moves += 1;
    }
    assert_eq!(moves, 19);
    let blocked = Pose::new(p.x, p.y + 2, 1);
    assert_eq!(
        layout.collision_reason(blocked).as_deref(),
        Some("covers a white line or wall ('#') at x 160, y 133")
    );
    // Turning ccw at y 134 / 136 / 138 / 140 gives the rows 150 / 152 / 154 / 156; 156 misses.
    for (y, row, reaches) in [
        (134, 150, true),
        (136, 152, true),
        (138, 154, true),
        (140, 156, false),
    ] {
        let q = layout.step_pose(Pose::new(109, y, 1), TURN_CCW);
        assert_eq!(q, Pose::new(94, row, 0));
        let s = layout.state_of(q).unwrap();
        let mut end = s;
        while mdp.step(end, FORWARD) != end {
            end = mdp.step(end, FORWARD);
        }
        assert_eq!(mdp.is_goal(end), reaches, "row {row}");
    }
    // Columns left of x 97 cannot turn into the bay row: the rear would cover a parked car.
    assert_eq!(layout.moved(Pose::new(95, 136, 1), TURN_CCW), None);
    // 28 shortest paths from the start, 14 through the lined-up pose.
    let from_start = count_shortest_paths(&mdp, mdp.start, None);
    assert_eq!(from_start, 28);
    for (pose, through) in [
        (Pose::new(109, 30, 1), 2),
        (Pose::new(109, 136, 1), 1),
        (Pose::new(94, 152, 0), 14),
    ] {
        let avoid = layout.state_of(pose).unwrap();
        let avoiding = count_shortest_paths(&mdp, mdp.start, Some(avoid));
        assert_eq!(from_start - avoiding, through, "{pose:?}");
    }
}

/// The number of shortest paths from `from` to the goal set (optionally avoiding one state).
fn count_shortest_paths(mdp: &Mdp, from: StateId, avoid: Option<StateId>) -> u64 {
    let preds = hiirl::world::paths::Predecessors::new(mdp);
    let to_goal = hiirl::world::paths::distances_to(mdp, &preds, &mdp.goals);
    let mut order: Vec<StateId> = (0..mdp.n_states as StateId)
        .filter(|&s| to_goal[s as usize] != UNREACHED)
        .collect();
    order.sort_by_key(|&s| to_goal[s as usize]);
    let mut ways = vec![0u64; mdp.n_states];
    for s in order {
        let d = to_goal[s as usize];
        if Some(s) == avoid {
            continue;
        }
        ways[s as usize] = if d == 0 {
            1
        } else {
            let mut succ: Vec<StateId> = mdp.successors(s).to_vec();
            succ.sort_unstable();
            succ.dedup();
            succ.iter()
                .filter(|&&t| to_goal[t as usize] + 1 == d)
                .map(|&t| ways[t as usize])
                .sum()
        };
    }
    ways[from as usize]
}
