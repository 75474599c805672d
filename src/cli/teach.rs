//! `hiirl teach` (and `replay --watch`): the interactive session, and the questions it needs a
//! person's answer to (a save that cannot be read, a save that fails on quit), asked here on
//! stdin rather than inside the library.

use super::args::RunArgs;
use anyhow::Result;
use clap::Args;
use hiirl::tui::{self, say, Ended, Outcome, TeachOptions, TuiError, Unsaved};

use std::io::BufRead;
use std::path::PathBuf;
use std::process::ExitCode;

/// Teach the agent interactively in the terminal (or watch the expert teach with --auto).
#[derive(Debug, Args)]
#[command(mut_arg("teacher", |a| a.requires("auto")))]
pub struct TeachArgs {
    #[command(flatten)]
    run: RunArgs,
    /// Watch mode: the automated expert answers every request.
    #[arg(long)]
    auto: bool,
    /// Go on from a saved session (its method, net, seed and teacher; --map is what a fresh
    /// session is offered on when the save's own map cannot be opened).
    #[arg(long, value_name = "PATH", conflicts_with_all = ["method", "net", "seed", "teacher"])]
    load: Option<PathBuf>,
    /// Save to saves/NAME.ron (default: the loaded file, or saves/<map>-<method>-<time>.ron).
    #[arg(long, value_name = "NAME")]
    save: Option<String>,
}

/// Run the session; a signal that ended it (after its autosave) gives exit code 128 + the
/// signal, as the shell would.
pub fn run(args: TeachArgs) -> Result<ExitCode> {
    let opts = TeachOptions {
        method: args.run.method(),
        seed: args.run.seed(),
        teacher: args.run.teacher(),
        map: args.run.map,
        net: args.run.net,
        auto: args.auto,
        load: args.load,
        save: args.save,
    };
    Ok(exit_code(session(opts)?))
}

/// Teach on `map` with every other option at its default (`t` in `hiirl edit`): the defaults
/// come from the same clap arguments as `hiirl teach --map MAP`.
pub fn run_on_map(map: &std::path::Path) -> Result<ExitCode> {
    use clap::{Args as _, FromArgMatches};
    let cmd = TeachArgs::augment_args(clap::Command::new("teach"));
    let matches = cmd.try_get_matches_from([
        std::ffi::OsStr::new("teach"),
        std::ffi::OsStr::new("--map"),
        map.as_os_str(),
    ])?;
    run(TeachArgs::from_arg_matches(&matches)?)
}

/// Watch the automated expert teach (`replay --watch`).
pub fn watch(run: RunArgs) -> Result<ExitCode> {
    self::run(TeachArgs {
        run,
        auto: true,
        load: None,
        save: None,
    })
}

/// The process exit code of how a session ended.
fn exit_code(ended: Ended) -> ExitCode {
    match ended.exit_code() {
        Some(code) => ExitCode::from(u8::try_from(code).unwrap_or(1)),
        None => ExitCode::SUCCESS,
    }
}

/// Run the session, offer a fresh one if the save cannot be read, and offer other places while
/// the save on quit fails. A fresh session is offered on the save's own map when it can be
/// read (else on `--map`); when the answer is not yes (also at the end of input, without a
/// terminal) nothing was started, and that is an error (exit code 1), not a quit.
fn session(mut opts: TeachOptions) -> Result<Ended> {
    let outcome = match teach(&opts)? {
        Outcome::BadSave(e) => {
            // The bad file is left exactly as it is.
            say(format_args!("{e}\n"));
            let save = opts.load.clone().unwrap_or_default();
            let own = save_map(&save);
            let map = own.clone().unwrap_or_else(|| opts.map.clone());
            let whose = if own.is_some() {
                "its map"
            } else {
                "the map given"
            };
            say(format_args!(
                "The save was not loaded and was not touched. Start a fresh session on {whose} {} instead? [y/N] ",
                map.display()
            ));
            if !read_answer().eq_ignore_ascii_case("y") {
                anyhow::bail!(
                    "no session started: {} was not loaded, and no fresh session was asked for",
                    save.display()
                );
            }
            opts.map = map;
            opts.load = None;
            teach(&opts)?
        }
        other => other,
    };
    Ok(match outcome {
        Outcome::Ended(ended) => ended,
        // Only a loaded save can be bad, and the fresh session loads none.
        Outcome::BadSave(e) => return Err(e.into()),
        Outcome::Unsaved(unsaved) => save_elsewhere(unsaved),
    })
}

/// The map a save that could not be loaded was made on, if the save names one (even when the
/// rest of it is refused) and it can be opened again: the bundled map, or a map file still at its
/// path. What a fresh session should be on.
fn save_map(save: &std::path::Path) -> Option<PathBuf> {
    let map = hiirl::store::read_map_ref(save)?;
    let path = PathBuf::from(&map.path);
    // A map kept inside the save (its path was a pipe) cannot be opened again by its path.
    (map.builtin || (map.text.is_none() && path.is_file())).then_some(path)
}

/// [`tui::run`], with a bad map kept a [`hiirl::world::MapError`] (exit code 2).
fn teach(opts: &TeachOptions) -> Result<Outcome> {
    tui::run(opts).map_err(|e| match e {
        TuiError::Map(m) => anyhow::Error::new(m),
        other => anyhow::Error::new(other),
    })
}

/// While saving fails (a full disk, a read-only folder), ask for another place: the session is
/// still in memory until the person gives up. No asking after a hang-up or without a terminal.
fn save_elsewhere(mut unsaved: Box<Unsaved>) -> Ended {
    loop {
        say(format_args!("{}\n", unsaved.why()));
        if !unsaved.can_ask() {
            say(format_args!(
                "not saved: no terminal to ask for another place\n"
            ));
            break;
        }
        say(format_args!(
            "Save elsewhere? Type a path (empty to quit without saving): "
        ));
        let answer = unsaved.prompt(read_answer);
        if answer.is_empty() {
            break;
        }
        if let Ok(path) = unsaved.save_to(hiirl::store::save_path(&answer)) {
            say(format_args!("saved to {path}\n"));
            break;
        }
    }
    unsaved.finish()
}

/// One line from stdin, trimmed (empty at the end of input or on a read error).
fn read_answer() -> String {
    let mut answer = String::new();
    let _ = std::io::stdin().lock().read_line(&mut answer);
    answer.trim().to_string()
}
