//! The one way into a map: a [`MapSource`] is a map file's text as read once (from a path, a
//! pipe, or the copy bundled into the binary), its SHA-256 and how to build its [`World`].
//!
//! Every command and the store open maps here, so a map is read, capped, decoded and hashed the
//! same way everywhere. The hash is of the file's bytes exactly as read: the text is those bytes
//! decoded as UTF-8 with nothing dropped (a byte-order mark is kept), so hashing the text and
//! hashing the bytes give the same value, the one that saves, shards and results.json record.

use super::{map_text, parse_world, read_map_bytes};
use crate::world::{MapError, World};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// The map `hiirl teach` (and `replay`) open without `--map`.
pub const DEFAULT_MAP: &str = "maps/grid12.ron";

/// A copy of the default map inside the binary, so `hiirl teach` works from any directory.
pub const BUNDLED_GRID12: &str = include_str!("../../../maps/grid12.ron");

/// SHA-256 of `bytes`, hex (lower case): the hash of maps, weights and shard contents.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Where a map's text came from and what it was, captured when the map was loaded.
#[derive(Debug, Clone, PartialEq)]
pub struct MapSource {
    /// The path the map was opened from (a label only for a built-in map).
    pub path: PathBuf,
    /// SHA-256 of the text (the file's bytes as read), hex.
    pub sha256: String,
    /// The map text itself.
    pub text: String,
    /// The map is the copy built into the binary ([`BUNDLED_GRID12`]).
    pub builtin: bool,
    /// The path is not a regular file (a pipe such as `<(cat map.ron)`, a device) or not UTF-8
    /// (a session records paths as text): it cannot be read again, so a save keeps the text
    /// inside the session.
    pub embed: bool,
}

impl MapSource {
    /// Read the map file at `path` once and hash it: capped at
    /// [`crate::world::limits::MAX_MAP_BYTES`], a pipe without a writer refused instead of waited on,
    /// directories and devices refused before anything is read, bad UTF-8 named at its
    /// `line:col`.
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
            sha256: sha256_hex(text.as_bytes()),
            text,
            builtin: false,
            embed: !regular || path.to_str().is_none(),
        })
    }

    /// [`MapSource::read`], except that the default map ([`DEFAULT_MAP`]) falls back to the
    /// bundled copy when the file is not there (what `hiirl teach` opens).
    pub fn read_or_bundled(path: &Path) -> Result<Self, MapError> {
        if path == Path::new(DEFAULT_MAP) && !path.exists() {
            Ok(Self::bundled(path))
        } else {
            Self::read(path)
        }
    }

    /// The bundled default map ([`BUNDLED_GRID12`]), shown as `label`.
    pub fn bundled(label: &Path) -> Self {
        Self::builtin(label, BUNDLED_GRID12)
    }

    /// A map built into the binary, with text `text`, shown as `label`.
    pub fn builtin(label: &Path, text: &str) -> Self {
        MapSource {
            path: label.to_path_buf(),
            sha256: sha256_hex(text.as_bytes()),
            text: text.to_string(),
            builtin: true,
            embed: false,
        }
    }

    /// A map whose text was kept elsewhere (inside a session), first read from `path`.
    pub fn embedded(path: &Path, text: &str) -> Self {
        MapSource {
            path: path.to_path_buf(),
            sha256: sha256_hex(text.as_bytes()),
            text: text.to_string(),
            builtin: false,
            embed: true,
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

    /// Read the map at `path` ([`MapSource::read`]) and build its world.
    pub fn load(path: &Path) -> Result<(World, Self), MapError> {
        let source = Self::read(path)?;
        Ok((source.world()?, source))
    }
}
