//! `hiirl replay`: run the protocol to the end with a teacher that answers at once (the
//! automated expert, or a saved session's recorded answers), without the TUI.
//!
//! As ripgrep splits low-level from high-level arguments, [`ReplayArgs`] is what clap checked
//! and [`Plan`] what to do, decided once: watch, or replay from a fresh, resumed or re-run start.

use super::args::{float_flag, progress, ranged, RunArgs, Variants};
use anyhow::Result;
use clap::Args;
use hiirl::store::{MapSource, SessionLock};
use hiirl::teach::driver::{Progress, Run, RunError};
use hiirl::teach::experiment::Overrides;
use hiirl::teach::protocol::ROUNDS;
use hiirl::teach::{Need, Teacher};
use hiirl::world::{limits, World};
use std::path::PathBuf;
use std::process::ExitCode;

/// Run the teaching protocol to the end with the automated expert answering (no TUI).
#[derive(Debug, Args)]
#[command(mut_arg("map", |a| a.default_value("maps/grid16.ron")))]
pub struct ReplayArgs {
    #[command(flatten)]
    run: RunArgs,
    /// Stop after this many training rounds (save with --save, go on later with --load).
    #[arg(long, value_parser = ranged::<usize>(0, ROUNDS.end() + 1))]
    rounds: Option<usize>,
    #[command(flatten)]
    tuning: Tuning,
    /// Print a machine summary as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Save the run when it stops, to saves/NAME.ron (weights beside it).
    #[arg(long, value_name = "NAME")]
    save: Option<String>,
    /// Go on from a saved session (its map, method and settings; saved back in place
    /// unless --save names another).
    #[arg(long, value_name = "PATH", conflicts_with = "session")]
    load: Option<PathBuf>,
    /// Re-run a saved session's recorded answers from the start, without a person.
    #[arg(long, value_name = "PATH")]
    session: Option<PathBuf>,
    /// Show the run live in the teaching TUI (the same as `hiirl teach --auto`); takes only
    /// --map, --method, --net, --seed and --teacher.
    #[arg(long, conflicts_with_all = WATCH_CONFLICTS)]
    watch: bool,
}

impl ReplayArgs {
    /// Whether it shows the run in the TUI (`--watch`).
    pub fn watches(&self) -> bool {
        self.watch
    }
}

/// Every flag of `replay` but the [`RunArgs`]: `--watch` takes none of them.
const WATCH_CONFLICTS: [&str; 15] = [
    "rounds",
    "protocol_rounds",
    "step_thr",
    "iters",
    "lambda",
    "lambda_min",
    "lr",
    "attempt_starts",
    "subgoals",
    "protocol",
    "solver",
    "json",
    "save",
    "load",
    "session",
];

/// The flags over a map's protocol and training settings (each range-checked here).
#[derive(Debug, Clone, Copy, Args)]
pub struct Tuning {
    /// The protocol's number of interaction rounds T (default 10; 0 is refused).
    #[arg(long, value_parser = ranged::<usize>(*ROUNDS.start(), *ROUNDS.end()))]
    protocol_rounds: Option<usize>,
    /// Extra steps beyond the shortest path before the agent counts as struggling.
    #[arg(long, value_parser = ranged::<u32>(0, limits::MAX_STEP_THR as usize))]
    step_thr: Option<u32>,
    /// Training iterations per round.
    #[arg(long, value_parser = ranged::<usize>(limits::MIN_ITERS, limits::MAX_ITERS))]
    iters: Option<usize>,
    /// Initial IRLFF lambda (theta_f = feature difference / lambda).
    #[arg(long, allow_hyphen_values = true, value_parser = |s: &str| float_flag(s, limits::check_lambda))]
    lambda: Option<f64>,
    /// IRLFF lambda's floor.
    #[arg(long, allow_hyphen_values = true, value_parser = |s: &str| float_flag(s, |v| limits::check_lambda_min(v, f64::MAX)))]
    lambda_min: Option<f64>,
    /// Adam learning rate of the reward net.
    #[arg(long, allow_hyphen_values = true, value_parser = |s: &str| float_flag(s, limits::check_lr))]
    lr: Option<f64>,
    #[command(flatten)]
    variants: Variants,
}

impl From<Tuning> for Overrides {
    fn from(t: Tuning) -> Self {
        Overrides {
            rounds: t.protocol_rounds,
            step_thr: t.step_thr,
            iters: t.iters,
            lambda: t.lambda,
            lambda_min: t.lambda_min,
            lr: t.lr,
            attempt_starts: t.variants.attempt_starts,
            subgoals: t.variants.subgoals,
            solver: t.variants.solver,
            protocol: t.variants.protocol,
        }
    }
}

/// Where a replay starts.
#[derive(Debug)]
enum Start {
    /// A fresh run of the map, with the flags over its settings.
    Fresh(RunArgs, Overrides),
    /// Go on from a saved session (saved back in place unless --save names another).
    Resume(PathBuf),
    /// Re-run a saved session's recorded answers from the start (the source stays free).
    Rerun(PathBuf),
}

/// What `replay` was asked to do.
#[derive(Debug)]
enum Plan {
    /// Watch the run in the TUI.
    Watch(RunArgs),
    /// Replay from `start` for `rounds` more rounds (all by default), saving to `save`.
    Replay {
        start: Start,
        rounds: Option<usize>,
        save: Option<PathBuf>,
        json: bool,
    },
}

impl ReplayArgs {
    /// The one decision of what to do (clap has already refused the conflicting flags).
    fn plan(self) -> Plan {
        if self.watch {
            return Plan::Watch(self.run);
        }
        let start = match (self.load, self.session) {
            (Some(path), _) => Start::Resume(path),
            (None, Some(path)) => Start::Rerun(path),
            (None, None) => Start::Fresh(self.run, self.tuning.into()),
        };
        Plan::Replay {
            start,
            rounds: self.rounds,
            save: self.save.map(|n| hiirl::store::save_path(&n)),
            json: self.json,
        }
    }
}

/// A replay ready to go: the world, the run and its teacher (`None`: the run's own automated
/// teacher, whose stream a save records), and where it saves.
struct Prepared {
    world: World,
    run: Run,
    teacher: Option<Box<dyn Teacher>>,
    map: MapSource,
    to: Option<PathBuf>,
    lock: Option<SessionLock>,
}

impl Start {
    /// Load what the start needs; `save` is where the flags say to save.
    fn prepare(self, save: Option<PathBuf>) -> Result<Prepared> {
        Ok(match self {
            Start::Fresh(args, over) => {
                let map = MapSource::read(&args.map)?;
                let world = map.world()?;
                let (pcfg, tcfg) = over.configs(&world, args.net)?;
                let run = Run::new(&world, args.method, pcfg, tcfg, args.seed)?
                    .with_teacher(args.teacher);
                Prepared {
                    world,
                    run,
                    teacher: None,
                    map,
                    to: save,
                    lock: None,
                }
            }
            Start::Resume(path) => {
                let loaded = hiirl::store::load(&path)?;
                Prepared {
                    world: loaded.world,
                    run: loaded.run,
                    teacher: None,
                    map: loaded.map,
                    to: Some(save.unwrap_or(path)),
                    lock: loaded.lock,
                }
            }
            Start::Rerun(path) => {
                let loaded = hiirl::store::load(&path)?;
                let file = hiirl::store::read_session_file(&path)?;
                let (pcfg, tcfg) = hiirl::store::configs_of(&file);
                let run = Run::new(&loaded.world, file.protocol.method(), pcfg, tcfg, file.seed)?
                    .with_teacher(file.teacher);
                // Replaying from the start writes elsewhere (or nowhere): the source stays free.
                drop(loaded.lock);
                Prepared {
                    world: loaded.world,
                    run,
                    teacher: Some(Box::new(hiirl::teach::Recorded::new(&file))),
                    map: loaded.map,
                    to: save,
                    lock: None,
                }
            }
        })
    }
}

/// Watch, or replay and print the summary.
pub fn run(args: ReplayArgs) -> Result<ExitCode> {
    match args.plan() {
        Plan::Watch(run) => super::teach::watch(run),
        Plan::Replay {
            start,
            rounds,
            save,
            json,
        } => {
            drive(start.prepare(save)?, rounds, json)?;
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// Drive the run with its teacher to the end (or `rounds` more rounds), a progress bar on
/// stderr, a summary on stdout; then save if asked. A failed save still prints the summary
/// first, then fails.
fn drive(mut p: Prepared, rounds: Option<usize>, json: bool) -> Result<()> {
    let world = &p.world;
    let method = p.run.protocol.method();
    let pcfg = *p.run.protocol.config();
    let iters = p.run.trainer.config().iters;
    let left = pcfg.rounds + 1 - p.run.protocol.curve().len().min(pcfg.rounds + 1);
    let bar = progress((rounds.unwrap_or(left).min(left) * iters) as u64, "it");
    bar.set_message(format!("{} on {}", method.label(), world.name));
    let mut on_event = |e: Progress| match e {
        Progress::Iter { .. } => bar.inc(1),
        Progress::Round {
            round,
            demo_steps,
            test_steps,
        } => {
            bar.set_message(format!(
                "round {round}: {demo_steps} demo steps, test {test_steps:.1}"
            ));
        }
    };
    let outcome = match p.teacher.as_mut() {
        Some(t) => p.run.run(world, t.as_mut(), rounds, &mut on_event),
        None => p.run.run_own(world, rounds, &mut on_event),
    };
    bar.finish_and_clear();
    match outcome {
        Ok(()) => {}
        // A recorded session ends when its answers do.
        Err(RunError::Teacher(_)) if !matches!(p.run.protocol.need(), Need::Train) => {
            eprintln!(
                "the recorded answers end here; the protocol now needs: {}",
                describe(world, &p.run.protocol.need())
            );
        }
        Err(e) => return Err(e.into()),
    }
    let saved = match &p.to {
        Some(path) => {
            let r = hiirl::store::save(path, &p.map, &p.run, &mut p.lock);
            if r.is_ok() {
                eprintln!("saved to {}", path.display());
            }
            r
        }
        None => Ok(()),
    };
    let summary = p.run.summary(world);
    if json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        let teacher = if summary.teacher.is_expert() {
            String::new()
        } else {
            format!(", teacher {}", summary.teacher)
        };
        println!(
            "{} on {} ({} net, seed {}{teacher}): {} rounds in {:.1} s",
            method.label(),
            world.name,
            summary.net.name(),
            summary.seed,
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
    saved?;
    Ok(())
}

/// A short description of what the protocol needs.
fn describe(world: &World, need: &Need) -> String {
    match need {
        Need::FullDemo { from } => {
            format!("a full demonstration from {}", world.state_label(*from))
        }
        Need::Subgoals => "the subgoals".into(),
        Need::Train => "a training round".into(),
        Need::PartialDemo(r) => format!(
            "a partial demonstration from {} to {}",
            world.state_label(r.from),
            r.to.map_or("the goal".to_string(), |t| world.state_label(t))
        ),
        Need::Done => "nothing (done)".into(),
    }
}
