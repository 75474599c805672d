//! The `hiirl` command line: one file per command, each with its clap arguments and a `run`.
//!
//! A module of the binary, not of the library: it is only argument parsing, printing and
//! asking a person (with `anyhow` for the messages), while everything a test should call
//! without spawning the binary lives in the library (`teach::experiment`, `world::summary`,
//! `report`). Typed options (`Method`, `NetKind`) are parsed here once and never as strings.

mod args;
mod bench;
mod experiment;
mod info;
mod replay;
mod sessions;
mod teach;

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// HI-IRL: human-interactive inverse reinforcement learning with subgoal supervision
/// (Pan et al., AAMAS 2018), in the terminal.
#[derive(Debug, Parser)]
#[command(name = "hiirl", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
enum Command {
    Info(info::InfoArgs),
    Teach(teach::TeachArgs),
    Replay(replay::ReplayArgs),
    Sessions(sessions::SessionsArgs),
    Experiment(experiment::ExperimentArgs),
    Bench(bench::BenchArgs),
}

/// Run the command; the exit code is not a plain success only when a signal ended a session.
pub fn run(cli: Cli) -> Result<ExitCode> {
    let done = |r: Result<()>| r.map(|()| ExitCode::SUCCESS);
    match cli.command {
        Command::Info(a) => done(info::run(a)),
        Command::Teach(a) => teach::run(a),
        Command::Replay(a) => replay::run(a),
        Command::Sessions(a) => done(sessions::run(a)),
        Command::Experiment(a) => done(experiment::run(a)),
        Command::Bench(a) => done(bench::run(a)),
    }
}
