//! The generator's invariants, family by family.

use super::*;

/// The sizes every family is checked at (columns, rows).
const SIZES: [(usize, usize); 5] = [(16, 16), (8, 8), (20, 12), (12, 20), (33, 17)];

/// The loaded world of a family's seed and size, with its text.
fn world(family: Family, seed: u64, (cols, rows): (usize, usize)) -> (World, String) {
    let text = generate(family, seed, cols, rows)
        .unwrap_or_else(|e| panic!("{} seed {seed} {cols}x{rows}: {e}", family.name()));
    (parse_world(&text, "t").unwrap(), text)
}

/// The grid layout of a generated world.
fn grid(w: &World) -> &crate::world::grid::GridLayout {
    let Geometry::Grid(g) = &w.layout else {
        panic!("a generated world is a grid")
    };
    g
}

/// The cell of state `s`.
fn cell(w: &World, s: u32) -> Cell {
    let (r, c) = grid(w).cell_of(s);
    (r as usize, c as usize)
}

/// The cell rows of a map's text.
fn cell_rows(text: &str) -> Vec<String> {
    let start = text.find("cells: [").unwrap();
    let end = start + text[start..].find("],").unwrap();
    text[start..end]
        .lines()
        .skip(1)
        .map(|l| l.trim().trim_end_matches(',').trim_matches('"').to_string())
        .filter(|l| !l.is_empty())
        .collect()
}

/// `text` with its cell rows replaced by `rows`.
fn with_rows(text: &str, rows: &[String]) -> String {
    let old = cell_rows(text);
    let mut out = text.to_string();
    for (o, n) in old.iter().zip(rows) {
        out = out.replacen(&format!("\"{o}\","), &format!("\"{n}\","), 1);
    }
    out
}

/// `text` without its stars and training starts, and one test start beside the start.
fn bare(text: &str) -> String {
    text.lines()
        .map(|l| match l.trim_start() {
            t if t.starts_with("subgoals:") => "    subgoals: [],".to_string(),
            t if t.starts_with("test_starts:") => "    test_starts: [Cell(0, 1)],".to_string(),
            t if t.starts_with("train_starts:") => "    train_starts: [],".to_string(),
            _ => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The start's least cost to the goal.
fn least_cost(w: &World) -> f64 {
    let preds = paths::Predecessors::new(&w.mdp);
    paths::costs_to(&w.mdp, &preds, &w.mdp.goals)[w.mdp.start as usize]
}

#[test]
fn open_and_gated_are_byte_identical_to_the_files_they_always_gave() {
    for (family, seed, cols, rows, pinned) in [
        (Family::Open, 1, 8, 8, include_str!("pinned/open-1-8x8.ron")),
        (
            Family::Gated,
            1,
            8,
            8,
            include_str!("pinned/gated-1-8x8.ron"),
        ),
        (
            Family::Open,
            101,
            16,
            16,
            include_str!("pinned/open-101-16x16.ron"),
        ),
        (
            Family::Gated,
            205,
            20,
            12,
            include_str!("pinned/gated-205-20x12.ron"),
        ),
    ] {
        assert_eq!(generate(family, seed, cols, rows).unwrap(), pinned);
    }
}

#[test]
fn every_family_loads_is_deterministic_and_differs_by_seed() {
    for family in Family::ALL {
        for size in SIZES {
            let (_, a) = world(family, 3, size);
            assert_eq!(a, generate(family, 3, size.0, size.1).unwrap());
            assert_ne!(a, generate(family, 4, size.0, size.1).unwrap());
        }
        let (w, _) = world(family, 1, (20, 12));
        assert_eq!((grid(&w).cols, grid(&w).rows), (20, 12));
        assert!(!w.mdp.unit_costs(), "{}: terrain costs", family.name());
        assert!(generate(family, 1, 7, 16).is_err());
        assert!(generate(family, 1, 16, 65).is_err());
    }
}

/// Over seeds 1-30 at every size: the start reaches the goal, there are test starts and none is
/// on the start's least-cost route, the stars are on it (or, on `gated`, the gap every route
/// takes), and the training starts are the start and cells off the route (on the new families
/// at least two besides the start).
#[test]
fn every_family_keeps_test_starts_off_the_route_and_stars_on_it() {
    for family in Family::ALL {
        for size in SIZES {
            for seed in 1..=30 {
                let (w, text) = world(family, seed, size);
                let route: Vec<Cell> = paths::shortest_path(&w.mdp, w.mdp.start, &w.mdp.goals)
                    .expect("the start reaches the goal")
                    .states
                    .iter()
                    .map(|&s| cell(&w, s))
                    .collect();
                assert!(!w.task.test_starts.is_empty(), "{text}");
                if !matches!(family, Family::Open | Family::Gated) {
                    assert!(
                        w.task.train_starts.len() >= 3,
                        "training starts beside\n{text}"
                    );
                }
                for &s in w.task.test_starts.iter().chain(&w.task.train_starts[1..]) {
                    assert!(
                        !route.contains(&cell(&w, s)),
                        "{:?} on the route\n{text}",
                        cell(&w, s)
                    );
                }
                assert!(
                    !w.task.subgoals.is_empty() || route.len() <= OPEN_STAR_EVERY + 1,
                    "{text}"
                );
                if family != Family::Gated {
                    let on: Vec<usize> = w
                        .task
                        .subgoals
                        .iter()
                        .map(|&s| {
                            route
                                .iter()
                                .position(|&p| p == cell(&w, s))
                                .expect("a star on the route")
                        })
                        .collect();
                    assert!(
                        on.windows(2).all(|p| p[0] < p[1]),
                        "stars in route order\n{text}"
                    );
                }
            }
        }
    }
}

#[test]
fn the_gated_star_is_on_every_route_and_open_has_no_walls() {
    let (w, text) = world(Family::Gated, 5, (16, 16));
    let preds = paths::Predecessors::new(&w.mdp);
    let to_goal = paths::costs_to(&w.mdp, &preds, &w.mdp.goals);
    let to_star = paths::costs_to(&w.mdp, &preds, &w.task.subgoals);
    for &s in w.task.test_starts.iter().chain(&w.task.train_starts) {
        assert!(to_goal[s as usize].is_finite() && to_star[s as usize].is_finite());
    }
    let (gr, gc) = cell(&w, w.task.subgoals[0]);
    let belt_walls = (0..grid(&w).cols)
        .filter(|&c| grid(&w).is_wall(gr, c))
        .count();
    assert_eq!(belt_walls, grid(&w).cols - 1);
    // Walling the gap cuts the goal off: it is every route's bottleneck.
    let mut rows = cell_rows(&text);
    rows[gr].replace_range(gc..=gc, "#");
    assert!(parse_world(&with_rows(&text, &rows), "t").is_err());
    let (o, _) = world(Family::Open, 5, (16, 16));
    assert!(grid(&o).walls.iter().all(|w| !w));
    assert!(o.task.subgoals.len() >= 2);
}

/// `rooms`: two wall lines each way, a spanning tree of doors and two more in them, and every
/// star one of those doors.
#[test]
fn rooms_are_joined_by_doors_and_the_stars_are_doors() {
    for seed in 1..=20 {
        let (w, text) = world(Family::Rooms, seed, (16, 16));
        let g = grid(&w);
        let (wr, wc) = ([5, 10], [5, 10]);
        let on_line = |r: usize, c: usize| {
            (wr.contains(&r) || wc.contains(&c)) && !(wr.contains(&r) && wc.contains(&c))
        };
        let doors: Vec<Cell> = (0..16)
            .flat_map(|r| (0..16).map(move |c| (r, c)))
            .filter(|&(r, c)| on_line(r, c) && !g.is_wall(r, c))
            .collect();
        assert_eq!(doors.len(), 8 + 2, "{text}");
        assert!(
            w.task
                .subgoals
                .iter()
                .all(|&s| doors.contains(&cell(&w, s))),
            "{text}"
        );
        assert!(
            w.task.subgoals.len() >= 2,
            "S and G are rooms apart\n{text}"
        );
    }
}

/// `maze`: more corridor openings than a tree of its cells has (so there are loops), mud in the
/// corridors, and walls everywhere else.
#[test]
fn mazes_have_loops_and_mud_in_their_corridors() {
    for seed in 1..=20 {
        let (w, text) = world(Family::Maze, seed, (16, 16));
        let g = grid(&w);
        let openings = (0..15)
            .flat_map(|r| (0..15).map(move |c| (r, c)))
            .filter(|&(r, c)| (r + c) % 2 == 1 && !g.is_wall(r, c))
            .count();
        assert!(openings > 8 * 8 - 1, "no loop\n{text}");
        assert!(
            (0..16).all(|i| g.is_wall(15, i) && g.is_wall(i, 15)),
            "{text}"
        );
        let odd_odd = |r: usize, c: usize| r % 2 == 1 && c % 2 == 1;
        assert!((0..16).all(|r| (0..16).all(|c| !odd_odd(r, c) || g.is_wall(r, c))));
        assert!(g.terrain.iter().any(|t| t.is_some()), "{text}");
    }
}

/// `classes`: sand, mud and swamp at their costs, each on the field.
#[test]
fn classes_lays_three_terrain_classes_of_different_costs() {
    let (w, text) = world(Family::Classes, 2, (16, 16));
    let g = grid(&w);
    let costs: Vec<f64> = g.terrains.iter().map(|t| t.cost).collect();
    assert_eq!(costs, [SAND_COST, MUD_COST, SWAMP_COST]);
    for k in 0..3u8 {
        assert!(g.terrain.contains(&Some(k)), "class {k} unused\n{text}");
    }
}

/// `tworoutes`: the corridor alone and the detour alone cost 2 apart, the cheaper is the
/// world's least cost, both occur over the seeds, and the test starts lie in the band above the
/// wall block.
#[test]
fn tworoutes_has_two_routes_two_apart_and_test_starts_before_the_choice() {
    let mut cheaper = [0, 0];
    for (seed, size) in (1..=24).zip(SIZES.iter().cycle()) {
        let (w, text) = world(Family::TwoRoutes, seed, *size);
        let rows = cell_rows(&text);
        let top = rows.iter().position(|r| r.contains('#')).unwrap();
        let span = rows[top].rfind('#').unwrap() + 1;
        let w0 = rows[top].find('#').unwrap();
        let strip = rows.iter().position(|r| r.contains('m')).unwrap();
        // The corridor alone: wall the last row under the block; the detour alone: wall the
        // strip's first row (on the map without its stars and starts, which may be there).
        let mut direct = rows.clone();
        let last = rows.len() - 1;
        direct[last].replace_range(w0..span, &"#".repeat(span - w0));
        let mut detour = rows.clone();
        detour[strip].replace_range(0..w0, &"#".repeat(w0));
        let cost =
            |r: &[String]| least_cost(&parse_world(&bare(&with_rows(&text, r)), "t").unwrap());
        let (d, o) = (cost(&direct), cost(&detour));
        assert_eq!((d - o).abs(), 2.0, "{text}");
        assert_eq!(least_cost(&w), d.min(o));
        cheaper[usize::from(d < o)] += 1;
        assert!(
            w.task.test_starts.iter().all(|&s| cell(&w, s).0 < top),
            "{text}"
        );
        assert!(top <= strip);
    }
    assert!(cheaper[0] > 0 && cheaper[1] > 0, "{cheaper:?}");
}
