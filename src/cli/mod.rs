//! The `hiirl` commands: one file per command, each with its clap arguments and a `run`
//! (`src/main.rs` parses and dispatches to them).
//!
//! A module of the binary, not of the library: it is only argument parsing, printing and
//! asking a person (with `anyhow` for the messages), while everything a test should call
//! without spawning the binary lives in the library (`teach::experiment`, `world::summary`,
//! `report`). Typed options (`Method`, `NetKind`) are parsed here once and never as strings.

mod args;
pub mod bench;
pub mod edit;
pub mod effort;
pub mod experiment;
pub mod generate;
pub mod info;
pub mod merge;
pub mod replay;
mod results;
pub mod sessions;
pub mod teach;
