//! `hiirl edit MAP`: the map editor, and `teach` on the map when the person asks for it there.

use super::teach;
use anyhow::Result;
use clap::Args;
use hiirl::tui::editor::{self, EditOptions, EditOutcome};
use hiirl::tui::{say, signals, TuiError};
use std::path::PathBuf;
use std::process::ExitCode;

/// Edit a map in the terminal (a new grid when the file does not exist): paint walls, free cells
/// and terrain, add terrain classes (+) and resize the grid (R), place the start, goal, stars,
/// test and training starts; Ctrl-S writes it (only if it loads), t teaches on it, ? lists the keys.
#[derive(Debug, Args)]
pub struct EditArgs {
    /// The map file (RON, format version 1), e.g. maps/new.ron.
    map: PathBuf,
    /// The size of a new map, COLSxROWS (2 to 256 each); ignored when the file exists.
    #[arg(long, default_value = "16x16", value_parser = editor::model::parse_size)]
    size: (usize, usize),
}

/// Run the editor; `t` there goes on into `teach` on the saved map.
pub fn run(args: EditArgs) -> Result<ExitCode> {
    let opts = EditOptions {
        path: args.map,
        size: args.size,
    };
    let outcome = editor::run(&opts).map_err(|e| match e {
        // A map that cannot be opened keeps its exit code (2).
        TuiError::Map(m) => anyhow::Error::new(m),
        other => anyhow::Error::new(other),
    })?;
    Ok(match outcome {
        EditOutcome::Quit => ExitCode::SUCCESS,
        EditOutcome::Signal(sig) => {
            ExitCode::from(u8::try_from(signals::exit_code(sig)).unwrap_or(1))
        }
        EditOutcome::Teach(path) => {
            say(format_args!("teaching on {}\n", path.display()));
            return teach::run_on_map(&path);
        }
    })
}
