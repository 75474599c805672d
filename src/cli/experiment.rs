//! `hiirl experiment`: every map x method x seed with the automated expert, in parallel (the
//! scheduler is `hiirl::teach::experiment`), then results.json, one figure per map and summary.md;
//! or one slice of the runs (`--shard K/N`, `hiirl::teach::shard`) into a shard file.

use super::args::{progress, ranged, teacher_flag, Variants, ALL_MAPS};
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use hiirl::irl::net::NetKind;
use hiirl::report::{bands, figure_stems, summary_markdown, write_figures};
use hiirl::teach::driver::RunSummary;
use hiirl::teach::experiment::{plan, run_all, Job, Overrides};
use hiirl::teach::imperfect::TeacherKind;
use hiirl::teach::protocol::ROUNDS;
use hiirl::teach::shard::{load_map, Identity, ShardFile, ShardRun, Slice};
use hiirl::teach::shard::{SHARD_FORMAT, SHARD_VERSION};
use hiirl::teach::Method;
use hiirl::world::{limits, World};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Most seeds an experiment runs per map and method.
const SEEDS_MAX: usize = 1000;
/// Most parallel runs of an experiment.
const JOBS_MAX: usize = 64;

/// Run every map x method x seed with the automated expert and write the paper's Figure 3.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct ExperimentArgs {
    /// `merge`: combine the shards of a `--shard K/N` experiment.
    #[command(subcommand)]
    command: Option<ExperimentCommand>,
    /// Map files, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = ALL_MAPS)]
    maps: Vec<PathBuf>,
    /// Methods, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "maxent,hiirl,wos,wr")]
    methods: Vec<Method>,
    /// The reward net.
    #[arg(long, default_value = "map-fcn")]
    net: NetKind,
    /// The automated teacher of every run: expert, noisy:EPS or boltzmann:BETA.
    #[arg(long, default_value = "expert", value_parser = teacher_flag)]
    teacher: TeacherKind,
    /// Seeds 1..=N.
    #[arg(long, default_value_t = 5, value_parser = ranged::<u64>(1, SEEDS_MAX))]
    seeds: u64,
    /// Interaction rounds per run (default: the protocol's).
    #[arg(long, value_parser = ranged::<usize>(*ROUNDS.start(), *ROUNDS.end()))]
    rounds: Option<usize>,
    /// Training iterations per round.
    #[arg(long, value_parser = ranged::<usize>(limits::MIN_ITERS, limits::MAX_ITERS))]
    iters: Option<usize>,
    #[command(flatten)]
    variants: Variants,
    /// Runs in parallel (default: one per core); each run's candle kernels get cores/jobs
    /// threads.
    #[arg(long, value_parser = ranged::<usize>(1, JOBS_MAX))]
    jobs: Option<usize>,
    /// Output folder (results.json, summary.md, one SVG and PNG per map; with --shard, only
    /// shard-K-of-N.json).
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// Run only slice K (0..N) of N of the run list (runs i with i % N == K) and write
    /// OUT/shard-K-of-N.json, for `hiirl experiment merge`.
    #[arg(long, value_name = "K/N", value_parser = Slice::parse)]
    shard: Option<Slice>,
}

/// What `hiirl experiment` does besides running an experiment.
#[derive(Debug, Subcommand)]
enum ExperimentCommand {
    Merge(super::merge::MergeArgs),
}

impl ExperimentArgs {
    /// Runs in parallel.
    pub fn jobs(&self) -> usize {
        self.jobs.unwrap_or_else(hiirl::threads::cores)
    }
}

/// Check everything that can be checked (maps, settings, figure names, the output folder)
/// before the first run starts, run them all, and write the results.
pub fn run(args: ExperimentArgs) -> Result<()> {
    if let Some(ExperimentCommand::Merge(m)) = args.command {
        return super::merge::run(m);
    }
    let (worlds, maps): (Vec<_>, Vec<_>) = args
        .maps
        .iter()
        .map(|p| load_map(p))
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .unzip();
    let over = Overrides {
        rounds: args.rounds,
        iters: args.iters,
        attempt_starts: args.variants.attempt_starts,
        subgoals: args.variants.subgoals,
        solver: args.variants.solver,
        protocol: args.variants.protocol,
        ..Overrides::default()
    };
    let jobs: Vec<Job> = plan(&worlds, &args.methods, args.net, args.seeds, over)?
        .into_iter()
        .map(|j| Job {
            teacher: args.teacher,
            ..j
        })
        .collect();
    let identity = Identity {
        hiirl: env!("CARGO_PKG_VERSION").to_string(),
        maps,
        methods: args.methods.clone(),
        net: args.net,
        seeds: args.seeds,
        teacher: args.teacher,
        overrides: over,
        runs: jobs.len(),
    };
    let index: HashMap<(usize, Method, u64), usize> = jobs
        .iter()
        .enumerate()
        .map(|(i, j)| ((j.world, j.method, j.seed), i))
        .collect();
    let indices = args.shard.map(|s| s.indices(jobs.len()));
    let jobs: Vec<Job> = match &indices {
        Some(mine) => mine.iter().map(|&i| jobs[i]).collect(),
        None => jobs,
    };
    let out = &args.out;
    writable(out)?;
    let bar = progress(jobs.len() as u64, "runs");
    let started = std::time::Instant::now();
    let finished = run_all(&worlds, jobs, args.jobs(), &|s| {
        if let Some(s) = s {
            bar.set_message(format!(
                "{} {} seed {}: {:.0} s",
                s.map,
                s.method.name(),
                s.seed,
                s.seconds
            ));
        }
        bar.inc(1);
    });
    bar.finish_and_clear();
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let total = started.elapsed().as_secs_f64();
    if let (Some(slice), Some(indices)) = (args.shard, indices) {
        let shard = ShardFile {
            format: SHARD_FORMAT.to_string(),
            version: SHARD_VERSION,
            shard: slice,
            identity,
            command,
            jobs: args.jobs(),
            wall_seconds: total,
            indices,
            runs: finished
                .runs
                .iter()
                .map(|(w, r)| ShardRun {
                    index: index[&(*w, r.method, r.seed)],
                    run: r.clone(),
                })
                .collect(),
            failed: finished.failed.clone(),
        };
        let path = out.join(slice.file_name());
        hiirl::store::write_atomic(&path, serde_json::to_string_pretty(&shard)?.as_bytes())?;
        println!(
            "shard {slice}: {} of {} runs in {total:.0} s; wrote {}",
            shard.runs.len(),
            shard.identity.runs,
            path.display()
        );
    } else {
        let runs: Vec<RunSummary> = finished.runs.iter().map(|(_, r)| r.clone()).collect();
        let doc = serde_json::json!({ "command": command, "wall_seconds": total, "runs": runs });
        let report = Report {
            worlds: &worlds,
            net: args.net,
            teacher: args.teacher,
            seeds: args.seeds,
            command: &command,
            doc,
            wall_line: format!(
                "Wall time of the whole experiment: {total:.0} s with {} parallel runs.\n",
                args.jobs()
            ),
        };
        write_results(out, &report, &finished.runs)?;
        println!(
            "{} runs in {total:.0} s; wrote {}",
            runs.len(),
            out.display()
        );
    }
    if !finished.failed.is_empty() {
        for f in &finished.failed {
            eprintln!("failed: {f}");
        }
        anyhow::bail!("{} runs failed", finished.failed.len());
    }
    Ok(())
}

/// What results.json, the figures' titles and summary.md say besides the runs.
pub(super) struct Report<'a> {
    /// The maps, in the order given.
    pub worlds: &'a [World],
    /// The reward net.
    pub net: NetKind,
    /// The automated teacher.
    pub teacher: TeacherKind,
    /// Seeds per map and method.
    pub seeds: u64,
    /// The command, as summary.md shows it.
    pub command: &'a str,
    /// results.json.
    pub doc: serde_json::Value,
    /// summary.md's last line: the wall time.
    pub wall_line: String,
}

/// Write results.json, one figure per map and summary.md for `runs` (each with its world's
/// index, in results order) into `out`: the one writer of an experiment's and a merge's results.
pub(super) fn write_results(
    out: &Path,
    report: &Report,
    runs_by_world: &[(usize, RunSummary)],
) -> Result<()> {
    let worlds = report.worlds;
    let stems = figure_stems(&worlds.iter().map(|w| w.name.as_str()).collect::<Vec<_>>());
    write(
        &out.join("results.json"),
        serde_json::to_string_pretty(&report.doc)?,
    )?;
    for (w, world) in worlds.iter().enumerate() {
        let mine: Vec<&RunSummary> = runs_by_world
            .iter()
            .filter(|(i, _)| *i == w)
            .map(|(_, r)| r)
            .collect();
        let Some(first) = mine.first() else { continue };
        let teacher = if report.teacher.is_expert() {
            String::new()
        } else {
            format!(", teacher {}", report.teacher)
        };
        let title = format!(
            "{} ({} net{teacher}, {} seeds)",
            world.name,
            report.net.name(),
            report.seeds
        );
        write_figures(
            &out.join(&stems[w]),
            &title,
            &bands(&mine),
            first.judged_oracle(),
            if first.judged_on_cost() {
                "cost to complete the test tasks"
            } else {
                "steps to complete the test tasks"
            },
        )?;
    }
    let runs: Vec<RunSummary> = runs_by_world.iter().map(|(_, r)| r.clone()).collect();
    let mut md = summary_markdown(&runs, report.command);
    md.push_str(&report.wall_line);
    write(&out.join("summary.md"), md)
}

/// Create `out` and fail now, not after hours of runs, if nothing can be written there.
pub(super) fn writable(out: &Path) -> Result<()> {
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create the output folder {}", out.display()))?;
    let probe = out.join(format!(".hiirl-write-test-{}", std::process::id()));
    std::fs::write(&probe, b"")
        .with_context(|| format!("cannot write to the output folder {}", out.display()))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Write `text` to `path`, naming the file on failure.
fn write(path: &Path, text: String) -> Result<()> {
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}
