//! `hiirl`: parse the command line, run the command (`src/cli/`), map errors to exit codes.

mod cli;

use clap::Parser;
use hiirl::world::MapError;
#[cfg(not(feature = "system-alloc"))]
use mimalloc::MiMalloc;
use std::process::ExitCode;

/// mimalloc: candle's CPU path allocates big temporaries all the time (see README for the
/// measured difference; `--features system-alloc` builds with the system allocator instead).
#[cfg(not(feature = "system-alloc"))]
#[global_allocator]
static GLOBAL: MiMalloc = MiMalloc;

/// Exit code for a map file that cannot be loaded.
const EXIT_BAD_MAP: u8 = 2;

fn main() -> ExitCode {
    // Die quietly when stdout is a closed pipe (`hiirl sessions | head`), like other Unix tools,
    // instead of panicking in println!.
    #[cfg(unix)]
    // SAFETY: resetting SIGPIPE to its default action at start-up, before any thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    match cli::run(cli::Cli::parse()) {
        Ok(code) => code,
        Err(err) => {
            if let Some(map_err) = err.downcast_ref::<MapError>() {
                eprintln!("error: {map_err}");
                ExitCode::from(EXIT_BAD_MAP)
            } else {
                eprintln!("error: {err:#}");
                ExitCode::FAILURE
            }
        }
    }
}
