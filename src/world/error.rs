//! Errors of loading and validating a map file, and the place in a file an error points at
//! (a map's or a session's).

use std::fmt;

/// A place in a file: the path as given and a 1-based line and column, shown `path:line:col`
/// (the one form every error at a place in a map or a session file takes).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileAt {
    /// The file's path as given.
    pub path: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column.
    pub col: usize,
}

impl fmt::Display for FileAt {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.path, self.line, self.col)
    }
}

/// A map file that cannot be used, with where in the file and a sentence saying why.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// The file could not be read at all.
    #[error("{path}: cannot read the map file: {source}")]
    Io {
        /// The map file's path as given.
        path: String,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A problem at a known place in the file (RON syntax, a bad cell, a bad place...).
    #[error("{at}: {msg}")]
    At {
        /// Where in the map file.
        at: FileAt,
        /// What is wrong, as a sentence.
        msg: String,
    },
    /// A problem of the map as a whole (no single place to point at).
    #[error("{path}: {msg}")]
    Invalid {
        /// The map file's path as given.
        path: String,
        /// What is wrong, as a sentence.
        msg: String,
    },
}
