//! `hiirl effort`: the person's effort recorded in saved sessions, one row per demonstration
//! (and per star action with `--stars`) with each session's totals, as text, JSON or CSV.

use anyhow::Result;
use clap::Args;
use hiirl::teach::effort::{DemoEffort, Ledger, Purpose, StarEffort, Totals};
use serde::Serialize;
use std::path::PathBuf;

/// The person's effort in saved sessions: every demonstration, star and wait `teach` recorded.
#[derive(Debug, Args)]
pub struct EffortArgs {
    /// The session files.
    #[arg(required = true, value_name = "SAVE")]
    saves: Vec<PathBuf>,
    /// Print as JSON (the shape is in docs/sessions.md).
    #[arg(long, conflicts_with = "csv")]
    json: bool,
    /// Print one CSV table of every save's rows.
    #[arg(long)]
    csv: bool,
    /// A row per star action too.
    #[arg(long)]
    stars: bool,
}

/// One save's effort: its ledger (`null`: no effort recorded) and totals.
#[derive(Serialize)]
struct SaveEffort {
    save: String,
    effort: Option<Ledger>,
    totals: Option<Totals>,
}

/// Read every save (the first that cannot be read is the error) and print their effort.
pub fn run(args: EffortArgs) -> Result<()> {
    let mut all = Vec::new();
    for path in &args.saves {
        let file = hiirl::store::read_session_file(path)?;
        let totals = file.effort.as_ref().map(Ledger::totals);
        let mut effort = file.effort;
        // JSON keeps the whole ledger; text and CSV give star rows only with --stars.
        if let (Some(l), false) = (effort.as_mut(), args.stars || args.json) {
            l.stars.clear();
        }
        all.push(SaveEffort {
            save: path.display().to_string(),
            effort,
            totals,
        });
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&all)?);
    } else if args.csv {
        print_csv(&all);
    } else {
        for s in &all {
            print_text(s);
        }
    }
    Ok(())
}

/// What a demonstration was for, in a word or three: `full`, `piece 12->40`, `piece 12->goal`.
fn purpose_text(p: Purpose) -> String {
    match p {
        Purpose::Full => "full".into(),
        Purpose::Volunteered => "volunteered".into(),
        Purpose::Piece { from, to } => format!(
            "piece {from}->{}",
            to.map_or("goal".to_string(), |t| t.to_string())
        ),
    }
}

/// One save as text: a row per demonstration (and star action), then the totals.
fn print_text(s: &SaveEffort) {
    let (Some(l), Some(_)) = (&s.effort, &s.totals) else {
        println!("{}: no effort recorded", s.save);
        return;
    };
    println!("{}:", s.save);
    println!(
        "{:>5}  {:<16} {:<7} {:>5} {:>5} {:>5} {:>5} {:>12} {:>9}",
        "demo", "for", "by", "steps", "undos", "keys", "mouse", "to first key", "drawing"
    );
    for d in &l.demos {
        println!(
            "{:>5}  {:<16} {:<7} {:>5} {:>5} {:>5} {:>5} {:>10.1} s {:>7.1} s",
            d.demo,
            purpose_text(d.purpose),
            d.author.name(),
            d.steps,
            d.undos,
            d.keys,
            d.mouse,
            d.to_first_key,
            d.drawing
        );
    }
    for st in &l.stars {
        println!(
            "{:>5}  star {:<11} {:>7} at {:.1} s{}",
            "",
            star_kind(st),
            st.state.map_or(String::new(), |s| s.to_string()),
            st.at,
            st.reason
                .as_ref()
                .map_or(String::new(), |r| format!(": {r}"))
        );
    }
    for (k, v) in l.summary_rows() {
        println!("  {k}: {v}");
    }
}

/// A star action's name as the ledger writes it.
fn star_kind(s: &StarEffort) -> String {
    serde_json::to_value(s.kind)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// The CSV columns.
const CSV_HEAD: &str = "save,row,demo,purpose,from,to,author,steps,undos,clears,keys,mouse,to_first_key_s,drawing_s,star,state,reason,at_s,marking_s,rounds,waiting_s";

/// A CSV text field, quoted when it must be.
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Every save's rows in one CSV table: `demo` rows, `star` rows (with `--stars`) and a `total`
/// row per save (`none` for a save without effort).
fn print_csv(all: &[SaveEffort]) {
    println!("{CSV_HEAD}");
    for s in all {
        let save = field(&s.save);
        let (Some(l), Some(t)) = (&s.effort, &s.totals) else {
            println!("{save},none{}", ",".repeat(19));
            continue;
        };
        for d in &l.demos {
            println!("{save},demo,{}", demo_csv(d));
        }
        for st in &l.stars {
            println!(
                "{save},star,,,,,,,,,,,,,{},{},{},{},,,",
                star_kind(st),
                st.state.map_or(String::new(), |s| s.to_string()),
                field(st.reason.as_deref().unwrap_or("")),
                st.at
            );
        }
        println!(
            "{save},total,{},,,,,{},{},,{},{},,{},,,,,{},{},{}",
            t.person_demos + t.expert_demos,
            t.person_steps + t.expert_steps,
            t.undos,
            t.keys,
            t.mouse,
            t.drawing_seconds,
            t.marking_seconds,
            t.rounds,
            t.waiting_seconds
        );
    }
}

/// A demonstration's CSV fields after `save,demo`.
fn demo_csv(d: &DemoEffort) -> String {
    let (purpose, from, to) = match d.purpose {
        Purpose::Full => ("full", String::new(), String::new()),
        Purpose::Volunteered => ("volunteered", String::new(), String::new()),
        Purpose::Piece { from, to } => (
            "piece",
            from.to_string(),
            to.map_or("goal".to_string(), |t| t.to_string()),
        ),
    };
    format!(
        "{},{purpose},{from},{to},{},{},{},{},{},{},{},{},,,,,,,",
        d.demo,
        d.author.name(),
        d.steps,
        d.undos,
        d.clears,
        d.keys,
        d.mouse,
        d.to_first_key,
        d.drawing
    )
}
