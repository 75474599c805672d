//! Why shards cannot be merged ([`MergeError`]): every refusal of `hiirl experiment merge`, each
//! naming the files it concerns.

use super::Slice;
use crate::teach::experiment::SettingsError;
use crate::world::MapError;

/// Why shards cannot be merged (nothing is written then).
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// No shard folder was given.
    #[error("no shard folders given")]
    NoInput,
    /// A shard folder or file cannot be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// A folder holds no shard file.
    #[error("{0} holds no shard file (shard-K-of-N.json)")]
    NoShard(String),
    /// A file is not a shard file of this version.
    #[error("{path} is not a hiirl experiment shard file: {why}")]
    NotShard {
        /// The file.
        path: String,
        /// Why.
        why: String,
    },
    /// Shards split the experiment into different numbers of slices.
    #[error("the shards split the experiment differently (N mismatch): {a} is shard {sa}, {b} is shard {sb}")]
    NMismatch {
        /// One file.
        a: String,
        /// Its slice.
        sa: Slice,
        /// Another file.
        b: String,
        /// Its slice.
        sb: Slice,
    },
    /// Shards of different experiments.
    #[error("shards of different commands: {a} ran {what_a}, but {b} ran {what_b}")]
    DifferentCommands {
        /// One file.
        a: String,
        /// What it ran.
        what_a: String,
        /// Another file.
        b: String,
        /// What that one ran.
        what_b: String,
    },
    /// A map's bytes differ between two shards.
    #[error("map `{name}` ({path}) differs between shards: {a}, but {b}")]
    MapDiffers {
        /// The map's name.
        name: String,
        /// Its path.
        path: String,
        /// One file and the map's hash there.
        a: String,
        /// Another file and the map's hash there.
        b: String,
    },
    /// The same slice twice.
    #[error("shard {slice} is given twice: {a} and {b}")]
    Twice {
        /// The slice.
        slice: Slice,
        /// One file.
        a: String,
        /// The other.
        b: String,
    },
    /// Slices missing.
    #[error("shards missing: {missing} (a merge needs all {n} slices; given: {given})")]
    Missing {
        /// The missing slices, e.g. `2, 5`.
        missing: String,
        /// N.
        n: usize,
        /// The given ones.
        given: String,
    },
    /// A shard lacks runs of its slice (they failed, or the file was edited).
    #[error("shard {slice} ({path}) is incomplete: runs {missing} of its slice are missing{why}")]
    Incomplete {
        /// The slice.
        slice: Slice,
        /// The file.
        path: String,
        /// The missing run indices.
        missing: String,
        /// The failures the shard recorded, if any.
        why: String,
    },
    /// A shard's runs are not its slice's, or not the command's.
    #[error("shard {slice} ({path}) does not hold its slice's runs: {why}")]
    WrongRuns {
        /// The slice.
        slice: Slice,
        /// The file.
        path: String,
        /// What is wrong.
        why: String,
    },
    /// A map cannot be read now.
    #[error("cannot check map `{name}` the shards ran on (run merge where the shards ran, or give the same paths): {source}")]
    MapUnreadable {
        /// The map's name.
        name: String,
        /// Why.
        source: MapError,
    },
    /// A map changed since the shards ran.
    #[error("map `{name}` ({path}) has changed since the shards ran (sha256 now {now}, the shards ran on {then}); restore it or run the shards again")]
    MapChanged {
        /// The map's name.
        name: String,
        /// Its path.
        path: String,
        /// Its hash now.
        now: String,
        /// Its hash when the shards ran.
        then: String,
    },
    /// The recorded settings are out of range (an edited file).
    #[error(transparent)]
    Settings(#[from] SettingsError),
}
