//! `hiirl experiment`: every map x method x seed with the automated expert, in parallel (the
//! scheduler is `hiirl::teach::experiment`), then results.json, one figure per map and summary.md.

use super::args::{progress, ranged, teacher_flag, ALL_MAPS};
use anyhow::{Context, Result};
use clap::Args;
use hiirl::irl::net::NetKind;
use hiirl::irl::Solver;
use hiirl::report::{bands, figure_stems, summary_markdown, write_figures};
use hiirl::teach::driver::RunSummary;
use hiirl::teach::experiment::{plan, run_all, Job, Overrides};
use hiirl::teach::imperfect::TeacherKind;
use hiirl::teach::protocol::{AttemptStarts, ROUNDS};
use hiirl::teach::Method;
use hiirl::world::limits;
use hiirl::world::map_file::load_world;
use std::path::{Path, PathBuf};

/// Most seeds an experiment runs per map and method.
const SEEDS_MAX: usize = 1000;
/// Most parallel runs of an experiment.
const JOBS_MAX: usize = 64;

/// Run every map x method x seed with the automated expert and write the paper's Figure 3.
#[derive(Debug, Args)]
pub struct ExperimentArgs {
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
    /// Where each round's attempts start: `draw` (random training starts, the paper's) or
    /// `all` (every training start each round).
    #[arg(long, value_enum)]
    attempt_starts: Option<AttemptStarts>,
    /// The soft value iteration's arithmetic (`fast` is not bit-identical to the reference).
    #[arg(long, value_enum)]
    solver: Option<Solver>,
    /// Runs in parallel (default: one per core); each run's candle kernels get cores/jobs
    /// threads.
    #[arg(long, value_parser = ranged::<usize>(1, JOBS_MAX))]
    jobs: Option<usize>,
    /// Output folder (results.json, summary.md, one SVG and PNG per map).
    #[arg(long, default_value = "results")]
    out: PathBuf,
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
    let worlds = args
        .maps
        .iter()
        .map(|p| load_world(p))
        .collect::<Result<Vec<_>, _>>()?;
    let stems = figure_stems(&worlds.iter().map(|w| w.name.as_str()).collect::<Vec<_>>());
    let over = Overrides {
        rounds: args.rounds,
        iters: args.iters,
        attempt_starts: args.attempt_starts,
        solver: args.solver,
        ..Overrides::default()
    };
    let jobs: Vec<Job> = plan(&worlds, &args.methods, args.net, args.seeds, over)?
        .into_iter()
        .map(|j| Job {
            teacher: args.teacher,
            ..j
        })
        .collect();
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
    let runs: Vec<RunSummary> = finished.runs.iter().map(|(_, r)| r.clone()).collect();
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let total = started.elapsed().as_secs_f64();
    let doc = serde_json::json!({ "command": command, "wall_seconds": total, "runs": runs });
    write(
        &out.join("results.json"),
        serde_json::to_string_pretty(&doc)?,
    )?;
    for (w, world) in worlds.iter().enumerate() {
        let mine: Vec<&RunSummary> = finished
            .runs
            .iter()
            .filter(|(i, _)| *i == w)
            .map(|(_, r)| r)
            .collect();
        let Some(first) = mine.first() else { continue };
        let teacher = if args.teacher.is_expert() {
            String::new()
        } else {
            format!(", teacher {}", args.teacher)
        };
        let title = format!(
            "{} ({} net{teacher}, {} seeds)",
            world.name,
            args.net.name(),
            args.seeds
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
    let mut md = summary_markdown(&runs, &command);
    md.push_str(&format!(
        "Wall time of the whole experiment: {total:.0} s with {} parallel runs.\n",
        args.jobs()
    ));
    write(&out.join("summary.md"), md)?;
    println!(
        "{} runs in {total:.0} s; wrote {}",
        runs.len(),
        out.display()
    );
    if !finished.failed.is_empty() {
        for f in &finished.failed {
            eprintln!("failed: {f}");
        }
        anyhow::bail!("{} runs failed", finished.failed.len());
    }
    Ok(())
}

/// Create `out` and fail now, not after hours of runs, if nothing can be written there.
fn writable(out: &Path) -> Result<()> {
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
