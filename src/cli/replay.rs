//! `hiirl replay`: run the protocol to the end with a teacher that answers at once (the
//! automated expert, or a saved session's recorded answers), without the TUI.
//!
//! As ripgrep splits low-level from high-level arguments, [`ReplayArgs`] is what clap checked
//! and [`Plan`] what to do, decided once: watch, or replay from a fresh, resumed or re-run start.

use super::args::{progress, ranged, RunArgs};
use anyhow::Result;
use clap::Args;
use hiirl::store::SessionLock;
use hiirl::teach::driver::{describe_need, Progress, Run, RunError, RunSummary};
use hiirl::teach::effort::Ledger;
use hiirl::teach::experiment::Overrides;
use hiirl::teach::protocol::ROUNDS;
use hiirl::teach::recorded::Tally;
use hiirl::teach::{Method, Need, Recorded};
use hiirl::world::map_file::MapSource;
use hiirl::world::World;
use std::path::PathBuf;
use std::process::ExitCode;

/// Run the teaching protocol to the end with the automated expert answering (no TUI).
#[derive(Debug, Args)]
#[command(mut_arg("map", |a| a.default_value("maps/grid16.ron")))]
#[command(mut_arg("rounds", |a| a.long("protocol-rounds")))]
pub struct ReplayArgs {
    #[command(flatten)]
    run: RunArgs,
    /// Stop after this many training rounds (save with --save, go on later with --load).
    #[arg(id = "stop_rounds", long = "rounds", value_name = "N", value_parser = ranged::<usize>(0, ROUNDS.end() + 1))]
    rounds: Option<usize>,
    /// The flags over the map's settings (`--rounds` of the list is `--protocol-rounds` here).
    #[command(flatten)]
    tuning: Overrides,
    /// Print a machine summary as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Save the run when it stops, to saves/NAME.ron (weights beside it).
    #[arg(long, value_name = "NAME")]
    save: Option<String>,
    /// Go on from a saved session (its map, method and settings; saved back in place
    /// unless --save names another).
    #[arg(long, value_name = "PATH", conflicts_with = "session", conflicts_with_all = saved_conflicts())]
    load: Option<PathBuf>,
    /// Re-run a saved session's recorded answers from the start, without a person. With run
    /// settings (--net, --method, --protocol, --iters, ...) the learner changes: a recorded
    /// answer is given whenever it asks for the same piece, the automated teacher answers the rest.
    #[arg(long, value_name = "PATH", conflicts_with = "map")]
    session: Option<PathBuf>,
    /// Show the run live in the teaching TUI (the same as `hiirl teach --auto`); takes only
    /// --map, --method, --net, --seed and --teacher.
    #[arg(long, conflicts_with_all = watch_conflicts())]
    watch: bool,
}

impl ReplayArgs {
    /// Whether it shows the run in the TUI (`--watch`).
    pub fn watches(&self) -> bool {
        self.watch
    }
}

/// Every run setting's clap id (the one list, `Overrides`) and then `more`.
fn setting_ids_and(more: &[&'static str]) -> Vec<clap::Id> {
    use clap::Args as _;
    Overrides::augment_args(clap::Command::new("hiirl"))
        .get_arguments()
        .map(|a| a.get_id().clone())
        .chain(more.iter().map(|&s| clap::Id::from(s)))
        .collect()
}

/// Every flag of `replay` but the [`RunArgs`]: `--watch` takes none of them.
fn watch_conflicts() -> Vec<clap::Id> {
    setting_ids_and(&["stop_rounds", "json", "save", "load", "session"])
}

/// What a saved session already decides: `--load` and `--session` go on with the saved map,
/// method, net, seed, teacher and settings, so these flags would be silently dropped.
fn saved_conflicts() -> Vec<clap::Id> {
    setting_ids_and(&["map", "method", "net", "seed", "teacher"])
}

/// Where a replay starts.
#[derive(Debug)]
enum Start {
    /// A fresh run of the map, with the flags over its settings.
    Fresh(RunArgs, Overrides),
    /// Go on from a saved session (saved back in place unless --save names another).
    Resume(PathBuf),
    /// Re-run a saved session's recorded answers from the start (the source stays free), with
    /// the learner changed by the run flags given (`None`: none given).
    Rerun(PathBuf, Option<Box<(RunArgs, Overrides)>>),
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
            (None, Some(path)) => {
                let run = &self.run;
                let given = run.method.is_some()
                    || run.net.is_some()
                    || run.seed.is_some()
                    || run.teacher.is_some()
                    || self.tuning != Overrides::default();
                Start::Rerun(path, given.then(|| Box::new((self.run, self.tuning))))
            }
            (None, None) => Start::Fresh(self.run, self.tuning),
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
/// teacher, whose stream a save records; else a session's recorded answers), and where it saves.
struct Prepared {
    world: World,
    run: Run,
    teacher: Option<Recorded>,
    map: MapSource,
    to: Option<PathBuf>,
    lock: Option<SessionLock>,
    /// The person's effort a save carries on (a loaded session's, or the session a rerun with
    /// its own learner gives again; `None` for a fresh run and a changed learner).
    effort: Option<Ledger>,
}

impl Start {
    /// Load what the start needs; `save` is where the flags say to save.
    fn prepare(self, save: Option<PathBuf>) -> Result<Prepared> {
        Ok(match self {
            Start::Fresh(args, over) => {
                let map = MapSource::read(&args.map)?;
                let world = map.world()?;
                let (pcfg, tcfg) = over.configs(
                    &world,
                    over.net_or_default(args.net, std::slice::from_ref(&world)),
                )?;
                let run = Run::new(&world, args.method(), pcfg, tcfg, args.seed())?
                    .with_teacher(args.teacher());
                Prepared {
                    world,
                    run,
                    teacher: None,
                    map,
                    to: save,
                    lock: None,
                    effort: None,
                }
            }
            Start::Resume(path) => {
                let loaded = hiirl::store::load(&path)?;
                map_note(&path, &loaded);
                Prepared {
                    world: loaded.world,
                    run: loaded.run,
                    teacher: None,
                    map: loaded.map,
                    to: Some(save.unwrap_or(path)),
                    lock: loaded.lock,
                    effort: loaded.effort,
                }
            }
            Start::Rerun(path, changes) => rerun(path, save, changes.map(|c| *c))?,
        })
    }
}

/// Prepare a rerun of the session at `path` (saving to `save`, never to `path`): with the
/// learner it was taught with, or with `changes` (the run flags given), a fresh run of the
/// session's map with the flags over the map's settings and the session's method, net, seed
/// and teacher unless the flags say.
fn rerun(
    path: PathBuf,
    save: Option<PathBuf>,
    changes: Option<(RunArgs, Overrides)>,
) -> Result<Prepared> {
    // Only read: another process (a teach session) may have it open. It is never written: a
    // --save naming the same file is refused.
    if save.as_deref().is_some_and(|to| same_file(to, &path)) {
        anyhow::bail!(
            "--save names {}, the session --session reruns: it is only read; save the rerun under another name",
            path.display()
        );
    }
    let loaded = hiirl::store::load_read_only(&path)?;
    map_note(&path, &loaded);
    let file = hiirl::store::read_session_file(&path)?;
    let effort = changes.is_none().then(|| file.effort.clone()).flatten();
    let (run, teacher) = match changes {
        None => {
            let (pcfg, tcfg) = hiirl::store::configs_of(&file);
            let run = Run::new(&loaded.world, file.protocol.method(), pcfg, tcfg, file.seed)?
                .with_teacher(file.teacher);
            (run, Recorded::new(&file.protocol))
        }
        Some((args, over)) => {
            let net = args.net.unwrap_or(file.train.net);
            let (pcfg, tcfg) = over.configs(&loaded.world, net)?;
            let method = args.method.unwrap_or(file.protocol.method());
            let mut run = Run::new(
                &loaded.world,
                method,
                pcfg,
                tcfg,
                args.seed.unwrap_or(file.seed),
            )?
            .with_teacher(args.teacher.unwrap_or(file.teacher));
            let fallback = run.take_teacher();
            (run, Recorded::rerun(&file.protocol, fallback))
        }
    };
    // Replaying from the start writes elsewhere (or nowhere): the source stays free.
    Ok(Prepared {
        world: loaded.world,
        run,
        teacher: Some(teacher),
        map: loaded.map,
        to: save,
        lock: None,
        effort,
    })
}

/// Tell on stderr which map a loaded session goes on with, when it is not the map file as it was.
fn map_note(path: &std::path::Path, loaded: &hiirl::store::Loaded) {
    if let Some(note) = loaded.map_note() {
        eprintln!("{}: {note}", path.display());
    }
}

/// Whether `a` and `b` name the same file (the same path, or both resolve to one file).
fn same_file(a: &std::path::Path, b: &std::path::Path) -> bool {
    a == b
        || matches!(
            (std::fs::canonicalize(a), std::fs::canonicalize(b)),
            (Ok(x), Ok(y)) if x == y
        )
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
            if let Some(path) = &save {
                hiirl::store::check_save_path(path)?;
            }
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
        Some(t) => p.run.run(world, t, rounds, &mut on_event),
        None => p.run.run_own(world, rounds, &mut on_event),
    };
    bar.finish_and_clear();
    // A changed learner's automated teacher goes back to the run (its kind and stream are saved).
    let changed = p.teacher.as_ref().is_some_and(Recorded::has_fallback);
    if let Some(t) = p.teacher.as_mut().and_then(Recorded::take_fallback) {
        *p.run.teacher_mut() = t;
    }
    // `run` comes back Ok before the end only when `--rounds` stopped it.
    let stopped = outcome.is_ok() && p.run.protocol.need() != Need::Done;
    match outcome {
        Ok(()) => {}
        // A recorded session ends when its answers do; an automated teacher (`None`) that
        // cannot answer is an error.
        Err(RunError::Teacher(_))
            if p.teacher.is_some() && !changed && !matches!(p.run.protocol.need(), Need::Train) =>
        {
            eprintln!(
                "the recorded answers end here; the protocol now needs: {}",
                describe_need(world, &p.run.protocol.need())
            );
        }
        Err(e) => return Err(e.into()),
    }
    let saved = match &p.to {
        Some(path) => {
            let (demos, rounds) = (p.run.protocol.demos().len(), p.run.protocol.curve().len());
            let effort = p.effort.as_ref().map(|l| l.kept(demos, rounds));
            let r = hiirl::store::save_with(path, &p.map, &p.run, effort.as_ref(), &mut p.lock);
            if r.is_ok() {
                eprintln!("saved to {}", path.display());
            }
            r
        }
        None => Ok(()),
    };
    let summary = p.run.summary(world);
    let answers = p.teacher.as_ref().map(Recorded::tally);
    if json {
        let doc = Json {
            summary: &summary,
            answers,
        };
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        print_summary(world, method, &summary);
        if let Some(a) = answers {
            println!("{}", answers_line(&a));
        }
    }
    saved?;
    if changed {
        // A changed learner asks for what it asks: the answers line says what it left.
        return Ok(());
    }
    unused_answers(&p, stopped)
}

/// `replay --json`: the run's summary, and for a rerun of a session where its answers came from.
#[derive(serde::Serialize)]
struct Json<'a> {
    #[serde(flatten)]
    summary: &'a RunSummary,
    #[serde(skip_serializing_if = "Option::is_none")]
    answers: Option<Tally>,
}

/// A rerun's answers in one line: `answers: 5 recorded (61 steps), 2 automated (14 steps)`, and
/// the recorded demonstrations the run did not ask for.
fn answers_line(a: &Tally) -> String {
    let mut line = format!(
        "answers: {} recorded ({} steps), {} automated ({} steps)",
        a.recorded, a.recorded_steps, a.automated, a.automated_steps
    );
    if a.unused > 0 {
        line.push_str(&format!(", {} recorded not asked for", a.unused));
    }
    line
}

/// A rerun of a session's recorded answers with its own learner must give every one of them
/// where it was given: any left once the run has ended (not `stopped` by `--rounds`) means the rerun is not the session, and is an
/// error naming them (after the summary, as a failed save is).
fn unused_answers(p: &Prepared, stopped: bool) -> Result<()> {
    let Some(recorded) = &p.teacher else {
        return Ok(());
    };
    let unused = recorded.unused();
    if unused.is_empty() {
        return Ok(());
    }
    let list = unused.iter().map(|n| n.to_string()).collect::<Vec<_>>();
    if stopped {
        eprintln!(
            "stopped by --rounds: {} recorded demonstrations not given yet",
            unused.len()
        );
        return Ok(());
    }
    anyhow::bail!(
        "the rerun ended without giving {} of the session's recorded demonstrations again (demonstration {} of its D): it does not reproduce the session",
        unused.len(),
        list.join(", ")
    )
}

/// The summary of a replayed run as text: what ran, the oracle, the curve (with the cost on
/// terrain, where runs are judged on it) and the verdict on the whole curve, in the words of
/// [`hiirl::teach::Verdict`]; then the test starts that end above their optimum.
fn print_summary(world: &World, method: Method, summary: &RunSummary) {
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
    let n = world.task.test_starts.len();
    let on_cost = summary.judged_on_cost();
    if on_cost {
        println!(
            "oracle: cost {:.1} (mean least cost from the {n} test starts; {:.1} steps by the shortest paths)",
            summary.oracle_cost, summary.oracle_steps
        );
        println!(
            "{:>6} {:>11} {:>11} {:>11}",
            "round", "demo steps", "test steps", "test cost"
        );
        for (i, ((d, t), (_, c))) in summary.curve.iter().zip(&summary.cost_curve).enumerate() {
            println!("{i:>6} {d:>11} {t:>11.1} {c:>11.1}");
        }
    } else {
        println!(
            "oracle: {:.1} steps (mean shortest path from the {n} test starts)",
            summary.oracle_steps
        );
        println!("{:>6} {:>11} {:>11}", "round", "demo steps", "test steps");
        for (i, (d, t)) in summary.curve.iter().enumerate() {
            println!("{i:>6} {d:>11} {t:>11.1}");
        }
    }
    for (name, value) in summary.verdict().detailed_rows() {
        println!("{name}: {value}");
    }
    print_starts_off(summary);
    for (round, starts) in &summary.kept {
        println!(
            "round {round}: the new reward failed from {}, which the one before passed: the reward before was kept",
            starts.join(", ")
        );
    }
}

/// The test starts whose last cost is above their optimum by more than the oracle's margin
/// (where a run that ends above the oracle goes wrong), if any.
fn print_starts_off(summary: &RunSummary) {
    use hiirl::teach::verdict::{within_oracle, within_words};
    let off: Vec<String> = summary
        .test_start_costs
        .iter()
        .filter(|s| !within_oracle(s.cost, s.optimum))
        .map(|s| format!("{} cost {:.1} against {:.1}", s.start, s.cost, s.optimum))
        .collect();
    if !off.is_empty() {
        println!(
            "test starts more than {} above their least cost: {}",
            within_words(),
            off.join("; ")
        );
    }
}
