//! `hiirl info`: validate a map file and summarise it (text or JSON).

use anyhow::Result;
use clap::Args;
use hiirl::world::map_file::MapSource;
use hiirl::world::summary::{summarise, PlaceInfo};
use std::path::PathBuf;

/// Validate a map file and summarise it.
///
/// Prints states, actions, start, goal, subgoals, test and training starts, and the
/// optimal number of steps from the start and from each test start; on a terrain map also
/// the terrain classes (character, name, cost, cells) and the optimal costs.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The map file (RON, format version 1), e.g. maps/grid12.ron.
    map: PathBuf,
    /// Print the summary as JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// The labels of `places`, comma-separated.
fn labels(places: &[PlaceInfo]) -> String {
    if places.is_empty() {
        return "(none)".to_string();
    }
    places
        .iter()
        .map(|p| p.label.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// What `info` warns of in the map's stars: each star no least-cost route from the start passes
/// (through a state of the star's region), with the extra cost of passing it (a person's star
/// beside the path); and each pair of consecutive stars that no least-cost route passes in the
/// given order (every state of the later one's region on such a route comes earlier than any of
/// the earlier one's), with the two costs from the start.
fn star_warnings(world: &hiirl::world::World) -> Vec<String> {
    use hiirl::world::{paths, Target};
    let mdp = &world.mdp;
    let preds = paths::Predecessors::new(mdp);
    let to_goal = paths::costs_to(mdp, &preds, &mdp.goals);
    let from = paths::costs_from(mdp, mdp.start);
    let best = to_goal[mdp.start as usize];
    if !best.is_finite() {
        return Vec::new();
    }
    let mut warnings = Vec::new();
    // Per star on a least-cost route: the least and the greatest cost from the start at which
    // such a route can pass it.
    let mut spans: Vec<(String, Option<(f64, f64)>)> = Vec::new();
    for &g in &world.task.subgoals {
        let region = Target::State(g).states(mdp);
        let via = region
            .iter()
            .map(|&r| from[r as usize] + to_goal[r as usize])
            .fold(f64::INFINITY, f64::min);
        let label = world.state_label(g);
        if via > best + 1e-9 {
            warnings.push(format!(
                "subgoal {label} is not on a least-cost route from the start (through it costs {} more)",
                figure(via - best)
            ));
        }
        let on: Vec<f64> = region
            .iter()
            .filter(|&&r| from[r as usize] + to_goal[r as usize] <= best + 1e-9)
            .map(|&r| from[r as usize])
            .collect();
        let span = (!on.is_empty()).then(|| {
            let lo = on.iter().copied().fold(f64::INFINITY, f64::min);
            (lo, on.iter().copied().fold(lo, f64::max))
        });
        spans.push((label, span));
    }
    for pair in spans.windows(2) {
        if let [(a, Some((a_lo, _))), (b, Some((_, b_hi)))] = pair {
            if *b_hi + 1e-9 < *a_lo {
                warnings.push(format!(
                    "subgoals {a} and {b} are in an order no least-cost route takes: such a route passes {b} (at cost {} from the start) before {a} (at {}); list them in the order they are passed",
                    figure(*b_hi),
                    figure(*a_lo)
                ));
            }
        }
    }
    warnings
}

/// A cost as a person reads it: at most 6 decimals, trailing zeros dropped (`40.7`, not
/// `40.70000000000001`, the float sum's rounding).
fn figure(c: f64) -> String {
    let text = format!("{c:.6}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".into()
    } else {
        text.into()
    }
}

/// A step count, or `unreachable`.
fn steps_text(steps: Option<u32>) -> String {
    steps.map_or_else(|| "unreachable".to_string(), |d| d.to_string())
}

/// A cost, or `unreachable`.
fn cost_text(cost: Option<f64>) -> String {
    cost.map_or_else(|| "unreachable".to_string(), figure)
}

/// Print the summary of the map.
pub fn run(args: InfoArgs) -> Result<()> {
    let world = MapSource::read(&args.map)?.world()?;
    let info = summarise(&world);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&info)?);
        return Ok(());
    }
    println!("name:          {}", info.name);
    if !info.description.is_empty() {
        println!("description:   {}", info.description);
    }
    println!("kind:          {}", info.kind);
    println!("states:        {}", info.states);
    println!("actions:       {}", info.actions.join(", "));
    println!("start:         {}", info.start.label);
    match (info.goal.target, info.goal.tolerance) {
        (Some(t), Some(tol)) => println!(
            "goal:          {} goal states within tolerance {tol} of the target (x {}, y {}, h {})",
            info.goal.count, t.x, t.y, t.heading
        ),
        _ => println!("goal:          {}", labels(&info.goal.states)),
    }
    println!("subgoals:      {}", labels(&info.subgoals));
    for warning in star_warnings(&world) {
        eprintln!("warning: {warning}");
    }
    if info.subgoal_region_sizes.iter().any(|&n| n > 1) {
        let sizes: Vec<String> = info
            .subgoal_region_sizes
            .iter()
            .map(|n| n.to_string())
            .collect();
        println!(
            "subgoal regions: {} states reach each subgoal (within its tolerance)",
            sizes.join(", ")
        );
    }
    println!("test starts:   {}", labels(&info.test_starts));
    println!("train starts:  {}", labels(&info.train_starts));
    if info.terrain.is_empty() {
        println!(
            "optimal steps: {} (from the start)",
            steps_text(info.optimal_steps)
        );
        println!("test optimal steps:");
        for (p, &d) in info.test_starts.iter().zip(&info.test_optimal_steps) {
            println!("  {:<22} {}", p.label, steps_text(d));
        }
        return Ok(());
    }
    // A terrain map: what a route is judged by is its cost, so every figure is a least cost
    // (the fewest steps, a different route's, are in `--json`).
    println!(
        "least cost:    {} (from the start)",
        cost_text(info.optimal_cost)
    );
    println!("terrain:       '.' plain, cost 1 (also S and G)");
    for t in &info.terrain {
        println!(
            "               '{}' {}, cost {}, {} cells",
            t.char,
            t.name,
            hiirl::world::limits::short_float(t.cost),
            t.cells
        );
    }
    println!("test least costs:");
    for (p, &c) in info.test_starts.iter().zip(&info.test_optimal_cost) {
        println!("  {:<22} cost {}", p.label, cost_text(c));
    }
    println!("oracle mean cost: {:.2}", info.oracle_cost_mean);
    Ok(())
}
