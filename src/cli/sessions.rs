//! `hiirl sessions`: the saved sessions in a folder, newest first (damaged ones with the reason).

use anyhow::Result;
use clap::Args;
use hiirl::report::utc_minute;
use hiirl::store::ListingState;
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
    }
    for l in &list {
        let when = utc_minute(l.saved_at);
        match &l.state {
            ListingState::Ok {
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
            ListingState::Damaged(why) => println!("{when}  {:<40} DAMAGED: {why}", l.path),
        }
    }
    Ok(())
}
