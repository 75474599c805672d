//! The `hiirl` command line: inspect maps (and, later, teach, replay, run experiments).

use anyhow::Result;
use clap::{Parser, Subcommand};
use hiirl::irl::irlff::TrainConfig;
use hiirl::irl::net::NetKind;
use hiirl::teach::driver::{Event, Run};
use hiirl::teach::protocol::ROUNDS;
use hiirl::teach::{AutoExpert, Method, ProtocolConfig};
use hiirl::world::limits;
use hiirl::world::map_file::load_world;
use hiirl::world::paths::{self, Predecessors, UNREACHED};
use hiirl::world::{Layout, MapError, StateId, World};
use indicatif::{ProgressBar, ProgressStyle};
#[cfg(not(feature = "system-alloc"))]
use mimalloc::MiMalloc;
use serde::Serialize;
use std::path::PathBuf;
use std::process::ExitCode;

/// mimalloc: candle's CPU path allocates big temporaries all the time (see README for the
/// measured difference; `--features system-alloc` builds with the system allocator instead).
#[cfg(not(feature = "system-alloc"))]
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
    /// Teach the agent interactively in the terminal (or watch the expert teach with --auto).
    Teach {
        /// The map file.
        #[arg(long, default_value = "maps/grid12.ron")]
        map: PathBuf,
        /// The method: hiirl, wos (no subgoals), wr (random subgoals) or maxent (offline).
        #[arg(long, default_value = "hiirl", value_parser = parse_method)]
        method: Method,
        /// The reward net: map-fcn or state-cnn.
        #[arg(long, default_value = "map-fcn", value_parser = parse_net)]
        net: NetKind,
        /// The seed of every random choice.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Watch mode: the automated expert answers every request.
        #[arg(long)]
        auto: bool,
        /// Go on from a saved session.
        #[arg(long, value_name = "PATH")]
        load: Option<PathBuf>,
        /// Save to saves/NAME.ron (default: the loaded file, or saves/<map>-<method>-<time>.ron).
        #[arg(long, value_name = "NAME")]
        save: Option<String>,
    },
    /// Run the teaching protocol to the end with the automated expert answering (no TUI).
    Replay {
        /// The map file.
        #[arg(long, default_value = "maps/grid16.ron")]
        map: PathBuf,
        /// The method: hiirl, wos (no subgoals), wr (random subgoals) or maxent (offline).
        #[arg(long, default_value = "hiirl", value_parser = parse_method)]
        method: Method,
        /// The reward net: map-fcn or state-cnn.
        #[arg(long, default_value = "map-fcn", value_parser = parse_net)]
        net: NetKind,
        /// The seed of every random choice.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Stop after this many training rounds (save with --save, go on later with --load).
        #[arg(long, value_parser = ranged::<usize>(0, ROUNDS.end() + 1))]
        rounds: Option<usize>,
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
        /// Show the run live in the teaching TUI (the same as `hiirl teach --auto`).
        #[arg(long)]
        watch: bool,
    },
    /// List the saved sessions in saves/, newest first (damaged ones with the reason).
    Sessions {
        /// The folder to list.
        #[arg(long, default_value = "saves")]
        dir: PathBuf,
        /// Print as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Run every map x method x seed with the automated expert and write the paper's Figure 3.
    Experiment {
        /// Map files, comma-separated.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "maps/grid12.ron,maps/grid16.ron,maps/grid32.ron,maps/parking.ron"
        )]
        maps: Vec<PathBuf>,
        /// Methods, comma-separated.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "maxent,hiirl,wos,wr",
            value_parser = parse_method
        )]
        methods: Vec<Method>,
        /// The reward net: map-fcn or state-cnn.
        #[arg(long, default_value = "map-fcn", value_parser = parse_net)]
        net: NetKind,
        /// Seeds 1..=N.
        #[arg(long, default_value_t = 5, value_parser = ranged::<u64>(1, SEEDS_MAX))]
        seeds: u64,
        /// Interaction rounds per run (default: the protocol's).
        #[arg(long, value_parser = ranged::<usize>(*ROUNDS.start(), *ROUNDS.end()))]
        rounds: Option<usize>,
        /// Training iterations per round.
        #[arg(long, value_parser = ranged::<usize>(limits::MIN_ITERS, limits::MAX_ITERS))]
        iters: Option<usize>,
        /// Runs in parallel.
        #[arg(long, default_value_t = 2, value_parser = ranged::<usize>(1, JOBS_MAX))]
        jobs: usize,
        /// Output folder (results.json, summary.md, one SVG and PNG per map).
        #[arg(long, default_value = "results")]
        out: PathBuf,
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
        #[arg(long, value_delimiter = ',', default_value = "map-fcn", value_parser = parse_net)]
        nets: Vec<NetKind>,
        /// Training steps to time per map and net.
        #[arg(long, default_value_t = 20, value_parser = ranged::<usize>(1, BENCH_STEPS_MAX))]
        steps: usize,
        /// Print the figures as JSON.
        #[arg(long)]
        json: bool,
    },
}

/// Most seeds an experiment runs per map and method.
const SEEDS_MAX: usize = 1000;
/// Most parallel runs of an experiment.
const JOBS_MAX: usize = 64;
/// Most training steps `bench` times per map and net.
const BENCH_STEPS_MAX: usize = 100_000;

/// A clap parser of an integer flag in `lo..=hi`; clap's message gives the range.
fn ranged<T>(lo: usize, hi: usize) -> clap::builder::RangedU64ValueParser<T>
where
    T: TryFrom<u64> + Clone + Send + Sync + 'static,
    <T as TryFrom<u64>>::Error: std::fmt::Display,
{
    clap::builder::RangedU64ValueParser::<T>::new().range(lo as u64..=hi as u64)
}

/// Parse a float flag and check it with its `world::limits` check (the map's settings and the
/// saves use the same ones); the lambda_min <= lambda check comes once both are known.
fn float_flag(s: &str, check: impl Fn(f64) -> Result<(), String>) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    check(v)?;
    Ok(v)
}

/// Parse `--method` (the one message with the allowed values, for every subcommand).
fn parse_method(s: &str) -> Result<Method, String> {
    Method::parse(s).ok_or_else(|| format!("unknown method `{s}` (use hiirl, wos, wr or maxent)"))
}

/// Parse `--net`/`--nets` (the one message with the allowed values, for every subcommand).
fn parse_net(s: &str) -> Result<NetKind, String> {
    NetKind::parse(s).ok_or_else(|| format!("unknown net `{s}` (use map-fcn or state-cnn)"))
}

fn main() -> ExitCode {
    // Die quietly when stdout is a closed pipe (`hiirl sessions | head`), like other Unix tools,
    // instead of panicking in println!.
    #[cfg(unix)]
    // SAFETY: resetting SIGPIPE to its default action at start-up, before any thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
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
            protocol_rounds,
            step_thr,
            iters,
            lambda,
            lambda_min,
            lr,
            json,
            save,
            load,
            session,
            watch,
        } => {
            if watch {
                let tuned = rounds.is_some()
                    || protocol_rounds.is_some()
                    || step_thr.is_some()
                    || iters.is_some()
                    || lambda.is_some()
                    || lambda_min.is_some()
                    || lr.is_some()
                    || json
                    || save.is_some()
                    || load.is_some()
                    || session.is_some();
                if tuned {
                    anyhow::bail!("--watch takes only --map, --method, --net and --seed");
                }
                return teach(map, method, net, seed, true, None, None);
            }
            if let Some(path) = load {
                let loaded = hiirl::store::load(&path)?;
                let target = save.map(|n| hiirl::store::save_path(&n)).unwrap_or(path);
                return replay(
                    loaded.world,
                    Saving {
                        map: &loaded.map,
                        to: Some(target),
                        lock: loaded.lock,
                    },
                    loaded.run,
                    &mut AutoExpert,
                    rounds,
                    json,
                );
            }
            if let Some(path) = session {
                let loaded = hiirl::store::load(&path)?;
                let file = hiirl::store::read_session_file(&path)?;
                let (pcfg, tcfg) = hiirl::store::configs_of(&file);
                let run = Run::new(&loaded.world, file.protocol.method(), pcfg, tcfg, file.seed)?;
                let mut teacher = hiirl::teach::Recorded::new(&file);
                let target = save.map(|n| hiirl::store::save_path(&n));
                // Replaying from the start writes elsewhere (or nowhere): the source stays free.
                drop(loaded.lock);
                return replay(
                    loaded.world,
                    Saving {
                        map: &loaded.map,
                        to: target,
                        lock: None,
                    },
                    run,
                    &mut teacher,
                    rounds,
                    json,
                );
            }
            let source = hiirl::store::MapSource::read(&map)?;
            let world = source.world()?;
            let (pcfg, tcfg) = configs(
                &world,
                net,
                Overrides {
                    rounds: protocol_rounds,
                    step_thr,
                    iters,
                    lambda,
                    lambda_min,
                    lr,
                },
            )?;
            let run = Run::new(&world, method, pcfg, tcfg, seed)?;
            let target = save.map(|n| hiirl::store::save_path(&n));
            let saving = Saving {
                map: &source,
                to: target,
                lock: None,
            };
            replay(world, saving, run, &mut AutoExpert, rounds, json)
        }
        Command::Sessions { dir, json } => sessions(&dir, json),
        Command::Teach {
            map,
            method,
            net,
            seed,
            auto,
            load,
            save,
        } => teach(map, method, net, seed, auto, load, save),
        Command::Experiment {
            maps,
            methods,
            net,
            seeds,
            rounds,
            iters,
            jobs,
            out,
        } => experiment(&maps, &methods, net, seeds, rounds, iters, jobs, &out),
        Command::Bench {
            maps,
            nets,
            steps,
            json,
        } => bench(&maps, &nets, steps, json),
    }
}

/// `hiirl teach` (and `hiirl replay --watch`): the interactive teaching session.
fn teach(
    map: PathBuf,
    method: Method,
    net: NetKind,
    seed: u64,
    auto: bool,
    load: Option<PathBuf>,
    save: Option<String>,
) -> Result<()> {
    let ended = hiirl::tui::run(hiirl::tui::TeachOptions {
        map,
        method,
        net,
        seed,
        auto,
        load,
        save,
    })
    .map_err(|e| match e {
        // Keep exit code 2 for a bad map.
        hiirl::tui::TuiError::Map(m) => anyhow::Error::new(m),
        other => anyhow::Error::new(other),
    })?;
    // A signal ended the session (after its autosave): exit 128 + the signal, as the shell would.
    if let Some(code) = ended.exit_code() {
        std::process::exit(code);
    }
    Ok(())
}

/// The command line's overrides of a map's settings (each already range-checked by clap).
#[derive(Debug, Default, Clone, Copy)]
struct Overrides {
    rounds: Option<usize>,
    step_thr: Option<u32>,
    iters: Option<usize>,
    lambda: Option<f64>,
    lambda_min: Option<f64>,
    lr: Option<f64>,
}

/// The protocol and training settings for `world`, with the command line's overrides, refused
/// (before any run starts) if the map's own settings are out of range.
fn configs(world: &World, net: NetKind, over: Overrides) -> Result<(ProtocolConfig, TrainConfig)> {
    let mut pcfg = ProtocolConfig::for_world(world);
    pcfg.rounds = over.rounds.unwrap_or(pcfg.rounds);
    pcfg.step_thr = over.step_thr.unwrap_or(pcfg.step_thr);
    let mut tcfg = TrainConfig::for_world(world);
    tcfg.net = net;
    tcfg.iters = over.iters.unwrap_or(tcfg.iters);
    tcfg.lambda = over.lambda.unwrap_or(tcfg.lambda);
    tcfg.lambda_min = over.lambda_min.unwrap_or(tcfg.lambda_min);
    tcfg.lr = over.lr.unwrap_or(tcfg.lr);
    pcfg.validate()
        .and_then(|()| tcfg.validate())
        .map_err(|m| {
            anyhow::anyhow!(
                "the settings for map `{}` (its own and the flags): {m}",
                world.name
            )
        })?;
    Ok((pcfg, tcfg))
}

/// Where `replay` saves: the map as read at the start, the target, the session lock held.
struct Saving<'a> {
    map: &'a hiirl::store::MapSource,
    to: Option<PathBuf>,
    lock: Option<hiirl::store::SessionLock>,
}

/// `hiirl replay`: drive `run` with `teacher` to the end (or `rounds` more rounds), a progress
/// bar on stderr, a summary on stdout; then save if asked. A failed save still prints the
/// summary first, then fails.
fn replay(
    world: World,
    mut saving: Saving,
    mut run: Run,
    teacher: &mut dyn hiirl::teach::Teacher,
    rounds: Option<usize>,
    json: bool,
) -> Result<()> {
    let method = run.protocol.method();
    let pcfg = *run.protocol.config();
    let iters = run.trainer.config().iters;
    let left = pcfg.rounds + 1 - run.protocol.curve().len().min(pcfg.rounds + 1);
    let total = (rounds.unwrap_or(left).min(left) * iters) as u64;
    let bar = ProgressBar::new(total).with_style(
        ProgressStyle::with_template(
            "{spinner} {msg:30} [{bar:30}] {pos}/{len} it  {elapsed_precise}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar.set_message(format!("{} on {}", method.label(), world.name));
    let outcome = run.run(&world, teacher, rounds, &mut |e| match e {
        Event::Iter { .. } => bar.inc(1),
        Event::Round {
            round,
            demo_steps,
            test_steps,
        } => {
            bar.set_message(format!(
                "round {round}: {demo_steps} demo steps, test {test_steps:.1}"
            ));
        }
    });
    bar.finish_and_clear();
    match outcome {
        Ok(()) => {}
        // A recorded session ends when its answers do.
        Err(hiirl::teach::driver::RunError::Teacher(_))
            if !matches!(run.protocol.need(), hiirl::teach::Need::Train) =>
        {
            eprintln!(
                "the recorded answers end here; the protocol now needs: {}",
                describe(&world, &run.protocol.need())
            );
        }
        Err(e) => return Err(e.into()),
    }
    let saved = match &saving.to {
        Some(path) => {
            let r = hiirl::store::save(path, saving.map, &run, &mut saving.lock);
            if r.is_ok() {
                eprintln!("saved to {}", path.display());
            }
            r
        }
        None => Ok(()),
    };
    let summary = run.summary(&world);
    if json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!(
            "{} on {} ({} net, seed {}): {} rounds in {:.1} s",
            method.label(),
            world.name,
            summary.net,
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
fn describe(world: &World, need: &hiirl::teach::Need) -> String {
    use hiirl::teach::Need;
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

/// `hiirl sessions`: the saves, newest first.
fn sessions(dir: &std::path::Path, json: bool) -> Result<()> {
    let list = hiirl::store::list(dir)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&list)?);
        return Ok(());
    }
    if list.is_empty() {
        println!("no sessions in {}", dir.display());
    }
    for l in &list {
        let when = format_time(l.saved_at);
        match &l.state {
            hiirl::store::ListingState::Ok {
                map,
                method,
                round,
                demo_steps,
                last_test_steps,
            } => println!(
                "{when}  {:<40} {:<22} {:<7} round {round:>3}  {demo_steps:>5} demo steps  test {}",
                l.path,
                map,
                method.name(),
                last_test_steps.map_or("-".to_string(), |t| format!("{t:.1}"))
            ),
            hiirl::store::ListingState::Damaged(why) => {
                println!("{when}  {:<40} DAMAGED: {why}", l.path)
            }
        }
    }
    Ok(())
}

/// `YYYY-MM-DD HH:MM` (UTC) of a Unix time.
fn format_time(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let (h, m) = ((secs % 86_400) / 3600, (secs % 3600) / 60);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let mo = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(mo <= 2);
    format!("{y:04}-{mo:02}-{d:02} {h:02}:{m:02}")
}

/// File stems for the figures of `names` (map names): a slug of `[A-Za-z0-9_-]` (anything else
/// becomes `_`), so a name cannot reach outside `--out`, made unique (ignoring case, for
/// case-insensitive file systems) by a `-2`, `-3`... suffix when two maps collide.
fn figure_stems(names: &[&str]) -> Vec<String> {
    let mut taken = std::collections::HashSet::new();
    names
        .iter()
        .map(|name| {
            let mut slug: String = name
                .chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                        c
                    } else {
                        '_'
                    }
                })
                .take(64)
                .collect();
            if slug.is_empty() {
                slug = "map".into();
            }
            let mut stem = slug.clone();
            let mut n = 2;
            while !taken.insert(stem.to_ascii_lowercase()) {
                stem = format!("{slug}-{n}");
                n += 1;
            }
            stem
        })
        .collect()
}

/// `hiirl experiment`: every combination, in parallel, then results.json, figures and summary.md.
/// Everything that can be checked (maps, settings, figure names, the output folder) is checked
/// before the first run starts.
#[allow(clippy::too_many_arguments)]
fn experiment(
    maps: &[PathBuf],
    methods: &[Method],
    net: NetKind,
    seeds: u64,
    rounds: Option<usize>,
    iters: Option<usize>,
    jobs: usize,
    out: &std::path::Path,
) -> Result<()> {
    use anyhow::Context;
    use std::sync::Mutex;
    let worlds = maps
        .iter()
        .map(|p| load_world(p))
        .collect::<Result<Vec<_>, _>>()?;
    let stems = figure_stems(&worlds.iter().map(|w| w.name.as_str()).collect::<Vec<_>>());
    let mut todo = Vec::new();
    for (w, world) in worlds.iter().enumerate() {
        let over = Overrides {
            rounds,
            iters,
            ..Overrides::default()
        };
        let (pcfg, tcfg) = configs(world, net, over)?;
        for &m in methods {
            for seed in 1..=seeds {
                todo.push((w, m, seed, pcfg, tcfg));
            }
        }
    }
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create the output folder {}", out.display()))?;
    // Fail now, not after hours of runs, if nothing can be written there.
    let probe = out.join(format!(".hiirl-write-test-{}", std::process::id()));
    std::fs::write(&probe, b"")
        .with_context(|| format!("cannot write to the output folder {}", out.display()))?;
    let _ = std::fs::remove_file(&probe);
    let bar = ProgressBar::new(todo.len() as u64).with_style(
        ProgressStyle::with_template(
            "{spinner} runs [{bar:30}] {pos}/{len}  {elapsed_precise}  {msg}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    let started = std::time::Instant::now();
    let queue = Mutex::new(todo.into_iter());
    // Each summary with the index of its map (two maps may share a name).
    let results: Mutex<Vec<(usize, hiirl::teach::driver::RunSummary)>> = Mutex::new(Vec::new());
    let failed: Mutex<Vec<String>> = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1) {
            scope.spawn(|| loop {
                let Some((w, m, seed, pcfg, tcfg)) = queue.lock().expect("queue lock").next()
                else {
                    break;
                };
                let world = &worlds[w];
                let outcome = Run::new(world, m, pcfg, tcfg, seed).and_then(|mut run| {
                    run.run(world, &mut AutoExpert, None, &mut |_| {})?;
                    Ok(run.summary(world))
                });
                match outcome {
                    Ok(s) => {
                        bar.set_message(format!(
                            "{} {} seed {}: {:.0} s",
                            s.map,
                            m.name(),
                            seed,
                            s.seconds
                        ));
                        results.lock().expect("results lock").push((w, s));
                    }
                    Err(e) => failed.lock().expect("failed lock").push(format!(
                        "{} {} seed {seed}: {e}",
                        world.name,
                        m.name()
                    )),
                }
                bar.inc(1);
            });
        }
    });
    bar.finish_and_clear();
    let mut tagged = results.into_inner().expect("results lock");
    tagged.sort_by_key(|(w, r)| {
        (
            *w,
            Method::ALL.iter().position(|m| m.name() == r.method),
            r.seed,
        )
    });
    let runs: Vec<hiirl::teach::driver::RunSummary> =
        tagged.iter().map(|(_, r)| r.clone()).collect();
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let total = started.elapsed().as_secs_f64();
    let doc = serde_json::json!({ "command": command, "wall_seconds": total, "runs": runs });
    let results_path = out.join("results.json");
    std::fs::write(&results_path, serde_json::to_string_pretty(&doc)?)
        .with_context(|| format!("cannot write {}", results_path.display()))?;
    for (w, world) in worlds.iter().enumerate() {
        let mine: Vec<&hiirl::teach::driver::RunSummary> = tagged
            .iter()
            .filter(|(i, _)| *i == w)
            .map(|(_, r)| r)
            .collect();
        if mine.is_empty() {
            continue;
        }
        let bands = hiirl::report::bands(&mine);
        let title = format!("{} ({} net, {} seeds)", world.name, net.name(), seeds);
        hiirl::report::write_figures(&out.join(&stems[w]), &title, &bands, mine[0].oracle_steps)?;
    }
    let mut md = hiirl::report::summary_markdown(&runs, &command);
    md.push_str(&format!(
        "Wall time of the whole experiment: {total:.0} s with {jobs} parallel runs.\n"
    ));
    let summary_path = out.join("summary.md");
    std::fs::write(&summary_path, md)
        .with_context(|| format!("cannot write {}", summary_path.display()))?;
    let failed = failed.into_inner().expect("failed lock");
    println!(
        "{} runs in {total:.0} s; wrote {}",
        runs.len(),
        out.display()
    );
    if !failed.is_empty() {
        for f in &failed {
            eprintln!("failed: {f}");
        }
        anyhow::bail!("{} runs failed", failed.len());
    }
    Ok(())
}

/// `hiirl bench`: time the tabular passes and IRLFF training steps on each map.
fn bench(maps: &[PathBuf], kinds: &[NetKind], steps: usize, json: bool) -> Result<()> {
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
        for &kind in kinds {
            found.push(hiirl::bench::bench_train_step(&world, kind, &cfg, steps)?);
        }
        for (w, h) in [(120u16, 45u16), (200, 60)] {
            let t = hiirl::tui::bench_render(&world, w, h);
            found.push(hiirl::bench::BenchLine {
                map: world.name.clone(),
                what: format!("TUI frame, heatmap on, {w}x{h}"),
                median_us: t.as_secs_f64() * 1e6,
                reps: 31,
                note: "a full frame into a TestBackend".into(),
            });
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
