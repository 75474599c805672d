//! `hiirl`: parse the command line, run the command (`src/cli/`), map errors to exit codes.

mod cli;

use anyhow::Result;
use clap::{Parser, Subcommand};
use hiirl::world::MapError;
#[cfg(not(feature = "system-alloc"))]
use mimalloc::MiMalloc;
use std::process::ExitCode;

/// mimalloc: candle's CPU path allocates big temporaries all the time (see docs/performance.md for the
/// measured difference; `--features system-alloc` builds with the system allocator instead).
#[cfg(not(feature = "system-alloc"))]
#[global_allocator]
static GLOBAL: MiMalloc = MiMalloc;

/// mimalloc's `mi_option_purge_delay` in the v3 sources libmimalloc-sys builds (the crate's own
/// constants follow an older numbering; `tests::the_purge_delay_option_has_its_index` checks it).
#[cfg(not(feature = "system-alloc"))]
const MI_OPTION_PURGE_DELAY: libmimalloc_sys::mi_option_t = 15;

/// How long freed memory is kept for reuse, in milliseconds.
#[cfg(not(feature = "system-alloc"))]
const PURGE_DELAY_MS: std::os::raw::c_long = 10_000;

/// Keep freed memory for reuse for 10 s instead of returning it to the system after 1 s
/// (mimalloc's default): a state-cnn step on the parking lot once freed and reallocated gigabytes
/// of tensors every 3 s, and with the default each reallocation faulted and zeroed its pages
/// again. An idle session still gives its memory back. `MIMALLOC_PURGE_DELAY` in the environment
/// wins.
#[cfg(not(feature = "system-alloc"))]
fn keep_freed_memory() {
    if std::env::var_os("MIMALLOC_PURGE_DELAY").is_none() {
        // SAFETY: sets one option's value; mimalloc reads its options atomically.
        unsafe { libmimalloc_sys::mi_option_set(MI_OPTION_PURGE_DELAY, PURGE_DELAY_MS) };
    }
}

/// Exit code for a map file that cannot be loaded.
const EXIT_BAD_MAP: u8 = 2;

/// HI-IRL: human-interactive inverse reinforcement learning with subgoal supervision
/// (Pan et al., AAMAS 2018), in the terminal.
#[derive(Debug, Parser)]
#[command(name = "hiirl", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The subcommands (each one's help is its arguments' doc comment, in `src/cli/`).
#[derive(Debug, Subcommand)]
enum Command {
    Info(cli::info::InfoArgs),
    Teach(cli::teach::TeachArgs),
    Edit(cli::edit::EditArgs),
    Replay(cli::replay::ReplayArgs),
    Sessions(cli::sessions::SessionsArgs),
    Effort(cli::effort::EffortArgs),
    Experiment(cli::experiment::ExperimentArgs),
    Bench(cli::bench::BenchArgs),
    Generate(cli::generate::GenerateArgs),
}

/// Run the command; the exit code is other than success only when a signal ended a session.
fn run(cli: Cli) -> Result<ExitCode> {
    let done = |r: Result<()>| r.map(|()| ExitCode::SUCCESS);
    match cli.command {
        Command::Info(a) => done(cli::info::run(a)),
        Command::Teach(a) => cli::teach::run(a),
        Command::Edit(a) => cli::edit::run(a),
        Command::Replay(a) => cli::replay::run(a),
        Command::Sessions(a) => done(cli::sessions::run(a)),
        Command::Effort(a) => done(cli::effort::run(a)),
        Command::Experiment(a) => done(cli::experiment::run(a)),
        Command::Bench(a) => done(cli::bench::run(a)),
        Command::Generate(a) => cli::generate::run(a),
    }
}

/// The threads candle gets for `command` (see [`hiirl::threads`]): a share per parallel run for
/// an experiment, all cores but the UI's for the TUI, one otherwise.
fn threads_for(command: &Command) -> usize {
    use hiirl::threads::{choose, Use};
    match command {
        Command::Experiment(a) => choose(Use::Experiment { jobs: a.jobs() }),
        Command::Teach(_) => choose(Use::Teach),
        Command::Replay(a) if a.watches() => choose(Use::Teach),
        Command::Bench(a) => a.threads(),
        _ => choose(Use::Single),
    }
}

fn main() -> ExitCode {
    // Die quietly when stdout is a closed pipe (`hiirl sessions | head`), like other Unix tools,
    // instead of panicking in println!.
    #[cfg(unix)]
    // SAFETY: resetting SIGPIPE to its default action at start-up, before any thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    #[cfg(not(feature = "system-alloc"))]
    keep_freed_memory();
    let cli = Cli::parse();
    if let Err(e) = hiirl::threads::check_env() {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    // Before any other thread exists: candle's pools read these once.
    let threads = threads_for(&cli.command);
    hiirl::threads::set_process_threads(threads);
    // Training runs here (replay) and on rayon's global pool too: both flush subnormals.
    hiirl::threads::flush_subnormals();
    hiirl::threads::global_pool(threads);
    match run(cli) {
        Ok(code) => code,
        Err(err) => {
            if let Some(map_err) = err.downcast_ref::<MapError>() {
                eprintln!("error: {map_err}");
                ExitCode::from(EXIT_BAD_MAP)
            } else {
                eprintln!("error: {}", error_text(&err));
                ExitCode::FAILURE
            }
        }
    }
}

/// The error and its causes, each said once: a message that already holds its cause's text
/// (an error type that writes `{source}` into its own line) does not repeat it.
fn error_text(err: &anyhow::Error) -> String {
    let mut text = err.to_string();
    for cause in err.chain().skip(1) {
        let cause = cause.to_string();
        if !text.contains(&cause) {
            text.push_str(": ");
            text.push_str(&cause);
        }
    }
    text
}

#[cfg(all(test, not(feature = "system-alloc")))]
mod tests {
    use super::*;

    /// The index names the purge delay: its default (src/options.c of mimalloc v3) is 1000 ms,
    /// and it takes -1.
    #[test]
    fn the_purge_delay_option_has_its_index() {
        use libmimalloc_sys::{mi_option_get, mi_option_set};
        if std::env::var_os("MIMALLOC_PURGE_DELAY").is_some() {
            return;
        }
        // SAFETY: reads and sets one option; nothing else in this test binary sets it.
        unsafe {
            assert_eq!(mi_option_get(MI_OPTION_PURGE_DELAY), 1000);
            mi_option_set(MI_OPTION_PURGE_DELAY, -1);
            assert_eq!(mi_option_get(MI_OPTION_PURGE_DELAY), -1);
            mi_option_set(MI_OPTION_PURGE_DELAY, 1000);
        }
    }
}
