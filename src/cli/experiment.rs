//! `hiirl experiment`: every map x method x seed with the automated expert, in parallel (the
//! scheduler is `hiirl::teach::experiment`), then results.json, one figure per map and summary.md;
//! or one slice of the runs (`--shard K/N`, `hiirl::teach::shard`) into a shard file.

use super::args::{progress, ranged, teacher_flag, ALL_MAPS};
use super::results::{fresh, recorded_command, reserve, writable, write_results, Report};
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use hiirl::cpu::MadeOn;
use hiirl::irl::net::NetKind;
use hiirl::teach::driver::RunSummary;
use hiirl::teach::experiment::{plan, run_all, Finished, Job, Overrides};
use hiirl::teach::imperfect::TeacherKind;
use hiirl::teach::shard::{load_map, Identity, ShardFile, ShardRun, Slice};
use hiirl::teach::shard::{LIST_MAX, RUNS_MAX, SEEDS_MAX, SHARD_FORMAT, SHARD_VERSION};
use hiirl::teach::Method;
use hiirl::world::World;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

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
    /// The reward net (default: class-fcn; map-fcn under `--protocol paper`).
    #[arg(long)]
    net: Option<NetKind>,
    /// The automated teacher of every run: expert, noisy:EPS or boltzmann:BETA.
    #[arg(long, default_value = "expert", value_parser = teacher_flag)]
    teacher: TeacherKind,
    /// Seeds 1..=N.
    #[arg(long, default_value_t = 5, value_parser = ranged::<u64>(1, SEEDS_MAX as usize))]
    seeds: u64,
    /// The flags over the maps' settings.
    #[command(flatten)]
    over: Overrides,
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
    let (worlds, identity, jobs) = prepare(&args)?;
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
    // Held to the end: a second experiment with this --out is refused until then.
    let _held = match args.shard {
        Some(slice) => reserve(out, slice.file_name().trim_end_matches(".json"))?,
        None => {
            let held = reserve(out, "results")?;
            fresh(out)?;
            held
        }
    };
    let started = std::time::Instant::now();
    let finished = run_with_progress(&worlds, jobs, args.jobs());
    let command = naming_defaults(recorded_command(), &args, &worlds);
    let total = started.elapsed().as_secs_f64();
    if let (Some(slice), Some(indices)) = (args.shard, indices) {
        let ran = Ran {
            command,
            total,
            finished: &finished,
        };
        write_shard(&args, slice, identity, indices, &index, ran)?;
    } else {
        let runs: Vec<RunSummary> = finished.runs.iter().map(|(_, r)| r.clone()).collect();
        let doc = serde_json::json!({ "command": command, "wall_seconds": total, "runs": runs });
        let report = Report {
            worlds: &worlds,
            net: args.over.net_or_default(args.net, &worlds),
            teacher: args.teacher,
            seeds: args.seeds,
            command: &command,
            doc,
            wall_line: format!(
                "Wall time of the whole experiment: {total:.0} s with {} parallel runs.\n",
                args.jobs()
            ),
            made_on: vec![MadeOn::here()],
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

/// The checks before any run: the lists' lengths, the maps (and, for a shard, their paths),
/// the whole run list (every job with the command's teacher) and the experiment it is.
fn prepare(args: &ExperimentArgs) -> Result<(Vec<World>, Identity, Vec<Job>)> {
    if args.maps.len() > LIST_MAX || args.methods.len() > LIST_MAX {
        anyhow::bail!("an experiment names at most {LIST_MAX} maps and {LIST_MAX} methods");
    }
    for p in &args.maps {
        if args.shard.is_some() {
            shard_map_path(p)?;
        } else if p.to_str().is_none() {
            // results.json records the command as text, to be run again: a lossy path in it
            // would name another file.
            anyhow::bail!(
                "{}: results.json records the command with its maps' paths as text, and this one is not UTF-8; rename the file",
                p.display()
            );
        }
    }
    let (worlds, maps): (Vec<_>, Vec<_>) = args
        .maps
        .iter()
        .map(|p| load_map(p))
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .unzip();
    let over = args.over;
    let jobs: Vec<Job> = plan(
        &worlds,
        &args.methods,
        args.over.net_or_default(args.net, &worlds),
        args.seeds,
        over,
    )?
    .into_iter()
    .map(|j| Job {
        teacher: args.teacher,
        ..j
    })
    .collect();
    if jobs.len() > RUNS_MAX {
        anyhow::bail!(
            "{} runs is more than one experiment may hold ({RUNS_MAX}); split it into several",
            jobs.len()
        );
    }
    let identity = Identity {
        hiirl: env!("CARGO_PKG_VERSION").to_string(),
        maps,
        methods: args.methods.clone(),
        net: args.over.net_or_default(args.net, &worlds),
        seeds: args.seeds,
        teacher: args.teacher,
        overrides: over,
        runs: jobs.len(),
    };
    Ok((worlds, identity, jobs))
}

/// `command` with the learner choices its words left to the defaults named after them, as the
/// runs use them (`--net`, then [`Overrides::defaulted_flags`]: `--act`, `--ask`), so that the
/// record says what it ran and reruns so after the defaults change.
fn naming_defaults(command: String, args: &ExperimentArgs, worlds: &[World]) -> String {
    let net = args
        .net
        .is_none()
        .then(|| format!("--net {}", args.over.net_or_default(None, worlds).name()));
    net.into_iter()
        .chain(args.over.defaulted_flags())
        .fold(command, |c, flag| format!("{c} {flag}"))
}

/// Run `jobs` on `threads` at once with a progress bar naming each run as it ends.
fn run_with_progress(worlds: &[World], jobs: Vec<Job>, threads: usize) -> Finished {
    let bar = progress(jobs.len() as u64, "runs");
    let finished = run_all(worlds, jobs, threads, &|s| {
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
    finished
}

/// What the runs gave: the command line that ran them, the wall time and the runs.
struct Ran<'a> {
    command: String,
    total: f64,
    finished: &'a Finished,
}

/// Write slice `slice`'s shard file (its runs by their `index` in the whole list) into the
/// output folder and say so.
fn write_shard(
    args: &ExperimentArgs,
    slice: Slice,
    identity: Identity,
    indices: Vec<usize>,
    index: &HashMap<(usize, Method, u64), usize>,
    ran: Ran,
) -> Result<()> {
    let Ran {
        command,
        total,
        finished,
    } = ran;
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
        made_on: Some(MadeOn::here()),
        checksum: String::new(),
    }
    .seal();
    let path = args.out.join(slice.file_name());
    hiirl::store::write_atomic(&path, serde_json::to_string_pretty(&shard)?.as_bytes())?;
    println!(
        "shard {slice}: {} of {} runs in {total:.0} s; wrote {}",
        shard.runs.len(),
        shard.identity.runs,
        path.display()
    );
    Ok(())
}

/// Refuse, before any run, a map path a merge could not read again: a shard records its maps
/// by path (as text) for the merge to check them, so a pipe or a path that is not UTF-8 would
/// give a shard that can never be merged.
fn shard_map_path(p: &Path) -> Result<()> {
    if p.to_str().is_none() {
        anyhow::bail!(
            "{}: a shard records its maps' paths as text, and this one is not UTF-8; rename the file",
            p.display()
        );
    }
    let meta = std::fs::metadata(p).with_context(|| format!("cannot read {}", p.display()))?;
    if !meta.is_file() {
        anyhow::bail!(
            "{}: not a regular file (a pipe?); a shard's merge reads its maps again by path, so give the map file itself",
            p.display()
        );
    }
    Ok(())
}
