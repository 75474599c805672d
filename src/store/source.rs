//! The map a session runs on, read and hashed once when it is opened.
//!
//! Saving records this text's hash (and, for a pipe or a built-in map, how to get the text back)
//! instead of re-reading the map file, so a session can always be saved, and a map edited or
//! moved during a run never passes for the map the run used.

use crate::world::map_file::{map_text, parse_world, read_map_bytes};
use crate::world::{MapError, World};
use std::path::{Path, PathBuf};

/// Where a map's text came from and what it was, captured when the map was loaded.
#[derive(Debug, Clone, PartialEq)]
pub struct MapSource {
    /// The path the map was opened from (a label only for a built-in map).
    pub path: PathBuf,
    /// SHA-256 of the text, hex.
    pub sha256: String,
    /// The map text itself.
    pub text: String,
    /// The map is the copy built into the binary ([`crate::tui::BUNDLED_GRID12`]).
    pub builtin: bool,
    /// The path is not a regular file (a pipe such as `<(cat map.ron)`, a device) or not UTF-8
    /// (a session records paths as text): it cannot be read again, so a save keeps the text
    /// inside the session.
    pub embed: bool,
}

impl MapSource {
    /// Read the map file at `path` once and hash it, as [`crate::world::map_file::load_world`]
    /// reads a map: capped, a pipe without a writer refused, bad UTF-8 named at its `line:col`.
    pub fn read(path: &Path) -> Result<Self, MapError> {
        let regular = std::fs::metadata(path)
            .map_err(|source| MapError::Io {
                path: path.display().to_string(),
                source,
            })?
            .is_file();
        let bytes = read_map_bytes(path)?;
        let text = map_text(&bytes, &path.display().to_string())?.to_string();
        Ok(MapSource {
            path: path.to_path_buf(),
            sha256: super::sha256_hex(text.as_bytes()),
            text,
            builtin: false,
            embed: !regular || path.to_str().is_none(),
        })
    }

    /// The map built into the binary, shown as `label`.
    pub fn builtin(label: &Path, text: &str) -> Self {
        MapSource {
            path: label.to_path_buf(),
            sha256: super::sha256_hex(text.as_bytes()),
            text: text.to_string(),
            builtin: true,
            embed: false,
        }
    }

    /// Parse and validate the text (errors name the path, and say when the map is built in).
    pub fn world(&self) -> Result<World, MapError> {
        let label = if self.builtin {
            format!("{} (bundled)", self.path.display())
        } else {
            self.path.display().to_string()
        };
        parse_world(&self.text, &label)
    }
}
