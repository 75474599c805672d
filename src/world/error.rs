//! Errors of loading and validating a map file.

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
    #[error("{path}:{line}:{col}: {msg}")]
    At {
        /// The map file's path as given.
        path: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        col: usize,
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
