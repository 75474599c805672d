//! The `hiirl` command line: inspect maps (and, later, teach, replay, run experiments).

use anyhow::Result;
use clap::{Parser, Subcommand};
use hiirl::irl::irlff::TrainConfig;
use hiirl::irl::net::NetKind;
use hiirl::teach::driver::{Event, Run};
use hiirl::teach::{AutoExpert, Method, ProtocolConfig};
use hiirl::world::map_file::load_world;
use hiirl::world::paths::{self, Predecessors, UNREACHED};
use hiirl::world::{Layout, MapError, StateId, World};
use indicatif::{ProgressBar, ProgressStyle};
use mimalloc::MiMalloc;
use serde::Serialize;
use std::path::PathBuf;
use std::process::ExitCode;

#[global_allocator]
static GLOBAL: MiMalloc = MiMalloc;

/// Exit code for a map file that cannot be loaded.
const EXIT_BAD_MAP: u8 = 2;

/// HI-IRL: human-interactive inverse reinforcement learning with subgoal supervision
/// (Pan et al., AAMAS 2018), in the terminal.
#[derive(Debug, Parser)]
#[command(name = "hiirl", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The subcommands; each variant's fields are its arguments.
#[derive(Debug, Subcommand)]
enum Command {
    /// Validate a map file and summarise it.
    ///
    /// Prints states, actions, start, goal, subgoals, test and training starts, and the
    /// optimal number of steps from the start and from each test start.
    Info {
        /// The map file (RON, format version 1), e.g. maps/grid12.ron.
        map: PathBuf,
        /// Print the summary as JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Run the teaching protocol to the end with the automated expert answering (no TUI).
    Replay {
        /// The map file.
        #[arg(long, default_value = "maps/grid16.ron")]
        map: PathBuf,
        /// The method: hiirl, wos (no subgoals), wr (random subgoals) or maxent (offline).
        #[arg(long, default_value = "hiirl")]
        method: String,
        /// The reward net: map-fcn or state-cnn.
        #[arg(long, default_value = "map-fcn")]
        net: String,
        /// The seed of every random choice.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Interaction rounds after the initial training (default: the protocol's).
        #[arg(long)]
        rounds: Option<usize>,
        /// Extra steps beyond the shortest path before the agent counts as struggling.
        #[arg(long)]
        step_thr: Option<u32>,
        /// Training iterations per round.
        #[arg(long)]
        iters: Option<usize>,
        /// Initial IRLFF lambda (theta_f = feature difference / lambda).
        #[arg(long)]
        lambda: Option<f64>,
        /// IRLFF lambda's floor.
        #[arg(long)]
        lambda_min: Option<f64>,
        /// Adam learning rate of the reward net.
        #[arg(long)]
        lr: Option<f64>,
        /// Print a machine summary as JSON on stdout.
        #[arg(long)]
        json: bool,
        /// Show the run live in the teaching TUI (the same as `hiirl teach --auto`).
        #[arg(long)]
        watch: bool,
    },
    /// Teach the agent interactively in the terminal (or watch the expert teach with --auto).
    Teach {
        /// The map file.
        #[arg(long, default_value = "maps/grid12.ron")]
        map: PathBuf,
        /// The method: hiirl, wos (no subgoals), wr (random subgoals) or maxent (offline).
        #[arg(long, default_value = "hiirl")]
        method: String,
        /// The reward net: map-fcn or state-cnn.
        #[arg(long, default_value = "map-fcn")]
        net: String,
        /// The seed of every random choice.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Watch mode: the automated expert answers every request.
        #[arg(long)]
        auto: bool,
    },
    /// Measure the speed of the tabular passes and of full training steps (run it with --release).
    Bench {
        /// Map files, comma-separated.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "maps/grid12.ron,maps/grid16.ron,maps/grid32.ron,maps/parking.ron"
        )]
        maps: Vec<PathBuf>,
        /// Reward nets to time, comma-separated (`map-fcn`, `state-cnn`).
        #[arg(long, value_delimiter = ',', default_value = "map-fcn")]
        nets: Vec<String>,
        /// Training steps to time per map and net.
        #[arg(long, default_value_t = 20)]
        steps: usize,
        /// Print the figures as JSON.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            if let Some(map_err) = err.downcast_ref::<MapError>() {
                eprintln!("error: {map_err}");
                ExitCode::from(EXIT_BAD_MAP)
            } else {
                eprintln!("error: {err:#}");
                ExitCode::FAILURE
            }
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Info { map, json } => info(&map, json),
        Command::Replay {
            map,
            method,
            net,
            seed,
            rounds,
            step_thr,
            iters,
            lambda,
            lambda_min,
            lr,
            json,
            watch,
        } => {
            if watch {
                let tuned = rounds.is_some()
                    || step_thr.is_some()
                    || iters.is_some()
                    || lambda.is_some()
                    || lambda_min.is_some()
                    || lr.is_some()
                    || json;
                if tuned {
                    anyhow::bail!("--watch takes only --map, --method, --net and --seed");
                }
                return teach(map, &method, &net, seed, true);
            }
            let world = load_world(&map)?;
            let (pcfg, mut tcfg) = configs(&world, &net, rounds, step_thr, iters)?;
            tcfg.lambda = lambda.unwrap_or(tcfg.lambda);
            tcfg.lambda_min = lambda_min.unwrap_or(tcfg.lambda_min);
            tcfg.lr = lr.unwrap_or(tcfg.lr);
            let method = Method::parse(&method).ok_or_else(|| {
                anyhow::anyhow!("unknown method `{method}` (use hiirl, wos, wr or maxent)")
            })?;
            replay(&world, method, pcfg, tcfg, seed, json)
        }
        Command::Teach {
            map,
            method,
            net,
            seed,
            auto,
        } => teach(map, &method, &net, seed, auto),
        Command::Bench {
            maps,
            nets,
            steps,
            json,
        } => bench(&maps, &nets, steps, json),
    }
}

/// `hiirl teach` (and `hiirl replay --watch`): the interactive teaching session.
fn teach(map: PathBuf, method: &str, net: &str, seed: u64, auto: bool) -> Result<()> {
    let method = Method::parse(method).ok_or_else(|| {
        anyhow::anyhow!("unknown method `{method}` (use hiirl, wos, wr or maxent)")
    })?;
    let net = NetKind::parse(net)
        .ok_or_else(|| anyhow::anyhow!("unknown net `{net}` (use map-fcn or state-cnn)"))?;
    hiirl::tui::run(hiirl::tui::TeachOptions {
        map,
        method,
        net,
        seed,
        auto,
    })
    .map_err(|e| match e {
        hiirl::tui::TuiError::Map(m) => anyhow::Error::new(m),
        other => anyhow::Error::new(other),
    })
}

/// The protocol and training settings for `world`, with the command line's overrides.
fn configs(
    world: &World,
    net: &str,
    rounds: Option<usize>,
    step_thr: Option<u32>,
    iters: Option<usize>,
) -> Result<(ProtocolConfig, TrainConfig)> {
    let kind = NetKind::parse(net)
        .ok_or_else(|| anyhow::anyhow!("unknown net `{net}` (use map-fcn or state-cnn)"))?;
    let mut pcfg = ProtocolConfig::for_world(world);
    if let Some(r) = rounds {
        pcfg.rounds = r;
    }
    if let Some(t) = step_thr {
        pcfg.step_thr = t;
    }
    let mut tcfg = TrainConfig::for_world(world);
    tcfg.net = kind;
    if let Some(i) = iters {
        tcfg.iters = i;
    }
    Ok((pcfg, tcfg))
}

/// `hiirl replay`: one method to the end with the automated expert, a progress bar on stderr.
fn replay(
    world: &World,
    method: Method,
    pcfg: ProtocolConfig,
    tcfg: TrainConfig,
    seed: u64,
    json: bool,
) -> Result<()> {
    let total = ((pcfg.rounds + 1) * tcfg.iters) as u64;
    let bar = ProgressBar::new(total).with_style(
        ProgressStyle::with_template(
            "{spinner} {msg:30} [{bar:30}] {pos}/{len} it  {elapsed_precise}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar.set_message(format!("{} on {}", method.label(), world.name));
    let mut run = Run::new(world, method, pcfg, tcfg, seed)?;
    let mut last = String::new();
    run.run(world, &mut AutoExpert, None, &mut |e| match e {
        Event::Iter { .. } => bar.inc(1),
        Event::Round {
            round,
            demo_steps,
            test_steps,
        } => {
            last = format!("round {round}: {demo_steps} demo steps, test {test_steps:.1}");
            bar.set_message(last.clone());
        }
    })?;
    bar.finish_and_clear();
    let summary = run.summary(world);
    if json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!(
            "{} on {} ({} net, seed {}): {} rounds in {:.1} s",
            method.label(),
            world.name,
            summary.net,
            seed,
            summary.rounds,
            summary.seconds
        );
        println!(
            "oracle: {:.1} steps (mean shortest path from the {} test starts)",
            summary.oracle_steps,
            world.test_starts.len()
        );
        println!("{:>6} {:>11} {:>11}", "round", "demo steps", "test steps");
        for (i, (d, t)) in summary.curve.iter().enumerate() {
            println!("{i:>6} {d:>11} {t:>11.1}");
        }
        match summary.demo_steps_to_oracle {
            Some(d) => println!("reached the oracle (within 5%) after {d} demonstration steps"),
            None => println!("did not reach the oracle (within 5%)"),
        }
    }
    Ok(())
}

/// `hiirl bench`: time the tabular passes and IRLFF training steps on each map.
fn bench(maps: &[PathBuf], nets: &[String], steps: usize, json: bool) -> Result<()> {
    let kinds = nets
        .iter()
        .map(|n| {
            NetKind::parse(n)
                .ok_or_else(|| anyhow::anyhow!("unknown net `{n}` (use map-fcn or state-cnn)"))
        })
        .collect::<Result<Vec<_>>>()?;
    if cfg!(debug_assertions) {
        eprintln!(
            "warning: this is a debug build; run `cargo run --release -- bench` for real figures"
        );
    }
    let cfg = TrainConfig::default();
    let mut lines = Vec::new();
    for path in maps {
        let world = load_world(path)?;
        let mut found =
            hiirl::bench::bench_tabular(&world, &cfg, std::time::Duration::from_millis(500))?;
        for &kind in &kinds {
            found.push(hiirl::bench::bench_train_step(&world, kind, &cfg, steps)?);
        }
        if !json {
            for l in &found {
                println!(
                    "{:<8} {:<44} {:>10.1} us  ({} reps; {})",
                    l.map, l.what, l.median_us, l.reps, l.note
                );
            }
        }
        lines.extend(found);
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&lines)?);
    }
    Ok(())
}

/// A place of the summary: its state id, a label, and its cell or pose.
#[derive(Debug, Serialize)]
struct PlaceInfo {
    state: StateId,
    label: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    cell: Option<(u32, u32)>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pose: Option<hiirl::world::Pose>,
}

/// The goal of the summary: the goal states and, for the parking lot, the target pose.
#[derive(Debug, Serialize)]
struct GoalInfo {
    count: usize,
    states: Vec<PlaceInfo>,
    #[serde(skip_serializing_if = "Option::is_none")]
    target: Option<hiirl::world::Pose>,
    #[serde(skip_serializing_if = "Option::is_none")]
    tolerance: Option<i32>,
}

/// Everything `hiirl info` reports about a map.
#[derive(Debug, Serialize)]
struct Info {
    name: String,
    description: String,
    kind: String,
    size: (usize, usize),
    states: usize,
    actions: Vec<&'static str>,
    start: PlaceInfo,
    goal: GoalInfo,
    optimal_steps: Option<u32>,
    subgoals: Vec<PlaceInfo>,
    test_starts: Vec<PlaceInfo>,
    train_starts: Vec<PlaceInfo>,
    test_optimal_steps: Vec<Option<u32>>,
}

fn place_info(world: &World, s: StateId) -> PlaceInfo {
    let (cell, pose) = match &world.layout {
        Layout::Grid(g) => (Some(g.cell_of(s)), None),
        Layout::Parking(p) => (None, p.poses.get(s as usize).copied()),
    };
    PlaceInfo {
        state: s,
        label: world.state_label(s),
        cell,
        pose,
    }
}

fn summarise(world: &World) -> Info {
    let mdp = &world.mdp;
    let preds = Predecessors::new(mdp);
    let to_goal = paths::distances_to(mdp, &preds, &mdp.goals);
    let steps = |s: StateId| to_goal.get(s as usize).copied().filter(|&d| d != UNREACHED);
    let places = |v: &[StateId]| v.iter().map(|&s| place_info(world, s)).collect::<Vec<_>>();
    let (kind, size, target, tolerance) = match &world.layout {
        Layout::Grid(g) => (
            format!("grid {}x{}", g.rows, g.cols),
            (g.rows, g.cols),
            None,
            None,
        ),
        Layout::Parking(p) => (
            format!("parking {}x{}", p.width, p.height),
            (p.width, p.height),
            Some(p.target),
            Some(p.tolerance),
        ),
    };
    Info {
        name: world.name.clone(),
        description: world.description.clone(),
        kind,
        size,
        states: mdp.n_states,
        actions: world.action_names().to_vec(),
        start: place_info(world, mdp.start),
        goal: GoalInfo {
            count: mdp.goals.len(),
            states: places(&mdp.goals),
            target,
            tolerance,
        },
        optimal_steps: steps(mdp.start),
        subgoals: places(&world.subgoals),
        test_starts: places(&world.test_starts),
        train_starts: places(&world.train_starts),
        test_optimal_steps: world.test_starts.iter().map(|&s| steps(s)).collect(),
    }
}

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

fn steps_text(steps: Option<u32>) -> String {
    steps.map_or_else(|| "unreachable".to_string(), |d| d.to_string())
}

fn info(map: &std::path::Path, json: bool) -> Result<()> {
    let world = load_world(map)?;
    let info = summarise(&world);
    if json {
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
    println!("test starts:   {}", labels(&info.test_starts));
    println!("train starts:  {}", labels(&info.train_starts));
    println!(
        "optimal steps: {} (from the start)",
        steps_text(info.optimal_steps)
    );
    println!("test optimal steps:");
    for (p, &d) in info.test_starts.iter().zip(&info.test_optimal_steps) {
        println!("  {:<22} {}", p.label, steps_text(d));
    }
    Ok(())
}
