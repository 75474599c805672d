//! `hiirl sessions`: the saved sessions in a folder, newest first (damaged ones with the reason).

use anyhow::Result;
use clap::Args;
use hiirl::report::utc_minute;
use hiirl::store::ListingState;
use hiirl::teach::verdict::{FINAL_RATIO, STEPS_TO_STABLE};
use std::path::PathBuf;

/// List the saved sessions in saves/, newest first (damaged ones with the reason).
#[derive(Debug, Args)]
pub struct SessionsArgs {
    /// The folder to list.
    #[arg(long, default_value = "saves")]
    dir: PathBuf,
    /// Print as JSON.
    #[arg(long)]
    json: bool,
}

/// Print the listing.
pub fn run(args: SessionsArgs) -> Result<()> {
    let list = hiirl::store::list(&args.dir)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&list)?);
        return Ok(());
    }
    if list.is_empty() {
        println!("no sessions in {}", args.dir.display());
        return Ok(());
    }
    // One header row; a round is "r/N" as the TUI counts it (round 0 is the first training),
    // the last test figure is the cost on a terrain map, the steps elsewhere, and the verdict
    // on the curve so far is named as `replay` and summary.md name it. A session whose map file
    // changed since has a second line saying which map it goes on with.
    println!(
        "{:<16}  {:<40} {:<22} {:<7} {:>6}  {:>10}  {:<11}  {}  {}  {:>7}  {:>7}",
        "saved (UTC)",
        "file",
        "map",
        "method",
        "round",
        "demo steps",
        "last test",
        FINAL_RATIO,
        STEPS_TO_STABLE,
        "minutes",
        "waiting"
    );
    for l in &list {
        let when = utc_minute(l.saved_at);
        match &l.state {
            ListingState::Ok {
                map,
                method,
                round,
                rounds,
                demo_steps,
                last_test_steps,
                terrain,
                last_test_cost,
                verdict,
                map_use,
                person_minutes,
                waiting_seconds,
            } => {
                let test = if *terrain {
                    last_test_cost.map_or("-".to_string(), |c| format!("cost {c:.1}"))
                } else {
                    last_test_steps.map_or("-".to_string(), |t| format!("{t:.1} steps"))
                };
                // The person's minutes drawing and marking, and the seconds waited for training.
                let minutes = person_minutes.map_or("-".into(), |m| format!("{m:.1}"));
                let waiting = waiting_seconds.map_or("-".into(), |w| format!("{w:.0} s"));
                println!(
                    "{when:<16}  {:<40} {:<22} {:<7} {:>6}  {demo_steps:>10}  {test:<11}  {:>w$}  {:<s$}  {minutes:>7}  {waiting:>7}",
                    l.path,
                    map,
                    method.name(),
                    format!("{round}/{rounds}"),
                    verdict.ratio_cell(),
                    verdict.stable_cell(),
                    w = FINAL_RATIO.len(),
                    s = STEPS_TO_STABLE.len(),
                );
                // When the map file changed since: which map `--load` goes on with.
                if let Some(note) = map_use.note(map) {
                    println!("{:<16}  {:<40} {note}", "", "");
                }
            }
            ListingState::Damaged(why) => println!("{when:<16}  {:<40} DAMAGED: {why}", l.path),
        }
    }
    Ok(())
}
