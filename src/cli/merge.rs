//! `hiirl experiment merge`: the shard files of a `--shard K/N` experiment into the
//! results.json, figures and summary.md of the unsharded run (checks in `hiirl::teach::shard`).

use super::results::{as_run, fresh, reserve, writable, write_results, Report};
use anyhow::Result;
use clap::Args;
use hiirl::cpu::MadeOn;
use hiirl::teach::driver::RunSummary;
use hiirl::teach::shard::{merge, read_shards};
use std::path::{Path, PathBuf};

/// Combine the shards of `hiirl experiment --shard K/N` into one experiment's results.
///
/// Refused, writing nothing, unless they are every slice, once, of one command on maps
/// unchanged since (run it where the shards ran: the maps are read again by their paths).
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Shard folders (each the --out of one or more shards) or shard files.
    #[arg(required = true, value_name = "SHARD_DIR")]
    shards: Vec<PathBuf>,
    /// Output folder (results.json, summary.md, one SVG and PNG per map).
    #[arg(long)]
    out: PathBuf,
}

/// Read and check every shard, then write the results as an unsharded run would.
pub fn run(args: MergeArgs) -> Result<()> {
    let merged = merge(read_shards(&args.shards)?)?;
    writable(&args.out)?;
    // Held to the end: an experiment or merge into the same --out is refused until then.
    let _held = reserve(&args.out, "results")?;
    fresh(&args.out)?;
    let id = &merged.identity;
    // The records name the output folder and the shards as from where the merge ran.
    let here = std::env::current_dir().ok();
    let command = id.command(Path::new(&as_run(&args.out, here.as_deref())));
    let runs: Vec<&RunSummary> = merged.runs.iter().map(|(_, r)| r).collect();
    let longest = merged
        .shards
        .iter()
        .map(|(_, s)| s.wall_seconds)
        .fold(0.0, f64::max);
    let from: Vec<serde_json::Value> = merged
        .shards
        .iter()
        .map(|(path, s)| {
            serde_json::json!({
                "shard": s.shard.to_string(),
                "file": as_run(path, here.as_deref()),
                "command": s.command,
                "jobs": s.jobs,
                "wall_seconds": s.wall_seconds,
            })
        })
        .collect();
    let doc = serde_json::json!({
        "command": command,
        "wall_seconds": longest,
        "merged_from": from,
        "runs": runs,
    });
    let each: Vec<String> = merged
        .shards
        .iter()
        .map(|(_, s)| format!("{:.0} s ({} parallel runs)", s.wall_seconds, s.jobs))
        .collect();
    let report = Report {
        worlds: &merged.worlds,
        net: id.net,
        teacher: id.teacher,
        seeds: id.seeds,
        command: &command,
        doc,
        wall_line: format!(
            "Merged from {} shards; wall time of each: {} (the longest {longest:.0} s).\n",
            merged.shards.len(),
            each.join(", ")
        ),
        made_on: made_on(&merged.shards),
    };
    write_results(&args.out, &report, &merged.runs)?;
    println!(
        "{} runs from {} shards; wrote {}",
        runs.len(),
        merged.shards.len(),
        args.out.display()
    );
    Ok(())
}

/// The machines and builds of the shards, each once (a shard from before they were kept says so).
fn made_on(shards: &[(std::path::PathBuf, hiirl::teach::shard::ShardFile)]) -> Vec<MadeOn> {
    let unknown = || MadeOn {
        cpu: "unknown (the shard does not say)".into(),
        hiirl: "unknown".into(),
    };
    let all: std::collections::BTreeSet<MadeOn> = shards
        .iter()
        .map(|(_, s)| s.made_on.clone().unwrap_or_else(unknown))
        .collect();
    all.into_iter().collect()
}
