//! `hiirl bench`: time the tabular passes, IRLFF training steps, a teaching round (the person's
//! wait), the subgoal suggestion and TUI frames on each map.

use super::args::{ranged, ALL_MAPS};
use anyhow::Result;
use clap::Args;
use hiirl::bench::{
    bench_map_fcn_forms, bench_round, bench_state_cnn_forms, bench_suggest, bench_tabular,
    bench_train_step, BenchLine,
};
use hiirl::cpu::{build_id, CpuInfo};
use hiirl::irl::irlff::TrainConfig;
use hiirl::irl::net::NetKind;
use hiirl::irl::soft_vi::Solver;
use hiirl::threads::{choose, cores, Use};
use hiirl::world::map_file::MapSource;
use std::path::PathBuf;

/// Most training steps `bench` times per map and net.
const BENCH_STEPS_MAX: usize = 100_000;
/// Most teaching rounds `bench --waits` times per map and net.
const WAITS_MAX: usize = 100;
/// Most threads `bench --threads` takes.
const THREADS_MAX: usize = hiirl::threads::THREADS_MAX;

/// Measure the speed of the tabular passes and of full training steps (run it with --release).
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Map files, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = ALL_MAPS)]
    maps: Vec<PathBuf>,
    /// Reward nets to time, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "map-fcn")]
    nets: Vec<NetKind>,
    /// Training steps to time per map and net.
    #[arg(long, default_value_t = 20, value_parser = ranged::<usize>(1, BENCH_STEPS_MAX))]
    steps: usize,
    /// Teaching rounds timed per map and wait net: the person's wait after Enter, as `teach`
    /// spends it (0: none).
    #[arg(long, default_value_t = 2, value_parser = ranged::<usize>(0, WAITS_MAX))]
    waits: usize,
    /// Reward nets whose teaching round is timed, comma-separated (default: teach's default net).
    #[arg(long, value_delimiter = ',')]
    wait_nets: Vec<NetKind>,
    /// Threads for candle's kernels (default: one, or HIIRL_THREADS).
    #[arg(long, value_parser = ranged::<usize>(1, THREADS_MAX))]
    threads: Option<usize>,
    /// The soft value iteration the training steps use (default `fast`; `reference` for the
    /// solver of sessions saved before it; the soft-VI lines time both either way).
    #[arg(long, value_enum)]
    solver: Option<Solver>,
    /// Print the figures as JSON.
    #[arg(long)]
    json: bool,
}

impl BenchArgs {
    /// The threads it measures with.
    pub fn threads(&self) -> usize {
        self.threads.unwrap_or_else(|| choose(Use::Single))
    }
}

/// Time everything and print the figures.
pub fn run(args: BenchArgs) -> Result<()> {
    if cfg!(debug_assertions) {
        eprintln!(
            "warning: this is a debug build; run `cargo run --release -- bench` for real figures"
        );
    }
    // main sized candle's pools from `threads()`; this pool holds the measurements to it too.
    let threads = args.threads();
    let cpu = CpuInfo::detect();
    if !args.json {
        println!("cpu: {cpu}");
        println!("hiirl: {}", build_id());
        println!("threads: {threads} (of {} cores)", cores());
    }
    let pool = hiirl::threads::pool(threads, "hiirl-bench")?;
    let lines = pool.install(|| measure(&args))?;
    if args.json {
        let doc = serde_json::json!({
            "cpu": cpu,
            "cpu_line": cpu.to_string(),
            "hiirl": build_id(),
            "threads": threads,
            "lines": lines,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
    }
    Ok(())
}

/// Every figure, printed map by map unless the output is JSON.
fn measure(args: &BenchArgs) -> Result<Vec<BenchLine>> {
    // The soft-VI lines compare both solvers on the same configuration; `--solver` is for the
    // training steps.
    let cfg = TrainConfig::default();
    let mut step_cfg = cfg;
    if let Some(solver) = args.solver {
        step_cfg.planner.solver = solver;
    }
    let mut lines = Vec::new();
    for path in &args.maps {
        let world = MapSource::read(path)?.world()?;
        let mut found = bench_tabular(&world, &cfg, std::time::Duration::from_millis(500))?;
        for &kind in &args.nets {
            found.push(bench_train_step(&world, kind, &step_cfg, args.steps)?);
            if kind == NetKind::StateCnn {
                found.extend(bench_state_cnn_forms(&world, args.steps)?);
            }
            if kind == NetKind::MapFcn {
                found.extend(bench_map_fcn_forms(&world, args.steps)?);
            }
        }
        let wait_nets: Vec<Option<NetKind>> = match args.wait_nets.as_slice() {
            [] => vec![None],
            nets => nets.iter().copied().map(Some).collect(),
        };
        for net in wait_nets.into_iter().filter(|_| args.waits > 0) {
            found.push(bench_round(&world, net, args.waits)?);
        }
        found.push(bench_suggest(
            &world,
            std::time::Duration::from_millis(300),
        )?);
        for (w, h) in [(120u16, 45u16), (200, 60)] {
            let t = hiirl::bench::render_frame(&world, w, h);
            found.push(BenchLine::new(
                &world,
                format!("TUI frame, heatmap on, {w}x{h}"),
                t,
                31,
                "a full frame into a TestBackend".into(),
            ));
        }
        if !args.json {
            for l in &found {
                println!(
                    "{:<8} {:<44} {:>10.1} us  ({} reps; {})",
                    l.map, l.what, l.median_us, l.reps, l.note
                );
            }
        }
        lines.extend(found);
    }
    Ok(lines)
}
