//! The map a session was made on ([`MapRef`]: its path, hash and the text as taught) and which
//! map a loaded session goes on with when the file has changed since ([`MapUse`]).

use crate::world::map_file::{sha256_hex, MapSource};
use crate::world::World;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The map a session was made on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapRef {
    /// The map file's path, as given when the session started.
    pub path: String,
    /// SHA-256 of the map's bytes as they were when the session started, to detect a changed map.
    pub sha256: String,
    /// The map is the copy built into the binary (loads without the file).
    #[serde(default, skip_serializing_if = "is_false")]
    pub builtin: bool,
    /// The map's text, kept inside the session when its path cannot be read again (a pipe).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub text: Option<String>,
    /// A copy of the map file's text as it was taught on, so the session goes on when the file is
    /// edited or gone. Absent from saves made before it existed: those need the file unchanged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub taught: Option<String>,
}

fn is_false(b: &bool) -> bool {
    !*b
}

/// Which map a loaded session goes on with (what `hiirl sessions` and `--load` say).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub enum MapUse {
    /// The map file, unchanged since the session was saved.
    File,
    /// The copy built into the binary.
    Builtin,
    /// The text kept inside the session, as its path (a pipe) cannot be read again.
    Inside,
    /// The map file as it is now: it changed since the session was saved, but in nothing the
    /// run uses (comments, the layout of the text, its name or description).
    Edited,
    /// The map as it was taught, kept in the save, because the file changed in what the run
    /// uses or cannot be read (the reason).
    AsTaught(String),
}

impl MapUse {
    /// The sentence a person is told on loading a session on the map at `path` (`None`: the
    /// map is what it was, nothing to tell).
    pub fn note(&self, path: &str) -> Option<String> {
        match self {
            MapUse::File | MapUse::Builtin | MapUse::Inside => None,
            MapUse::Edited => Some(format!(
                "its map {path} changed since the session was saved, but only in comments, layout, name or description: going on with the file as it is now"
            )),
            MapUse::AsTaught(why) => Some(format!(
                "{why}: going on with the map as it was taught (kept in the save); to teach on the new map, start a new session"
            )),
        }
    }
}

impl MapRef {
    /// How a session records `map`: a built-in map by name, a pipe's text inside it, a file by
    /// path and hash with a copy of its text as taught.
    pub fn of(map: &MapSource) -> Self {
        MapRef {
            path: map.path.display().to_string(),
            sha256: map.sha256.clone(),
            builtin: map.builtin,
            text: map.embed.then(|| map.text.clone()),
            taught: (!map.embed && !map.builtin).then(|| map.text.clone()),
        }
    }

    /// The map a loaded session goes on with, and which one that is; `Err` says why none.
    pub fn resolve(&self) -> Result<(MapSource, MapUse), String> {
        let path = PathBuf::from(&self.path);
        if self.builtin {
            let src = MapSource::bundled(&path);
            return self.hash_ok(&src, MapUse::Builtin).ok_or_else(|| format!(
                "it was made on the built-in map {}, which differs in this build (content hash differs); use the build that saved it",
                path.display()
            ));
        }
        if let Some(text) = &self.text {
            return self
                .hash_ok(&MapSource::embedded(&path, text), MapUse::Inside)
                .ok_or_else(|| kept_differs().to_string());
        }
        let Some(text) = &self.taught else {
            // A save made before the text was kept: the file, unchanged, or nothing.
            let src = MapSource::read(&path).map_err(|e| format!("cannot read its map: {e}"))?;
            return self.hash_ok(&src, MapUse::File).ok_or_else(|| format!(
                "its map {} has changed since the session was saved (content hash differs); restore the map or start a new session",
                path.display()
            ));
        };
        // Read as a file map is (not `embedded`), so later saves keep checking the file.
        let taught = MapSource {
            path: path.clone(),
            sha256: sha256_hex(text.as_bytes()),
            text: text.clone(),
            builtin: false,
            embed: false,
        };
        if taught.sha256 != self.sha256 {
            return Err(kept_differs().into());
        }
        let file = match MapSource::read(&path) {
            Ok(file) => file,
            Err(e) => {
                let why = format!("its map file cannot be read ({e})");
                return Ok((taught, MapUse::AsTaught(why)));
            }
        };
        if file.sha256 == self.sha256 {
            return Ok((file, MapUse::File));
        }
        if same_run(&file, &taught) {
            return Ok((file, MapUse::Edited));
        }
        let why = format!(
            "its map {} has changed since the session was saved",
            path.display()
        );
        Ok((taught, MapUse::AsTaught(why)))
    }

    /// `src` with `how` if its hash is the recorded one.
    fn hash_ok(&self, src: &MapSource, how: MapUse) -> Option<(MapSource, MapUse)> {
        (src.sha256 == self.sha256).then(|| (src.clone(), how))
    }
}

/// Why a session's own copy of its map is refused.
fn kept_differs() -> &'static str {
    "the map text kept inside it does not match its recorded hash"
}

/// Whether `file` builds the world `taught` does in everything a run uses (all but the name and
/// the description): the session then goes on with it bit for bit as it would on `taught`.
fn same_run(file: &MapSource, taught: &MapSource) -> bool {
    let (Ok(a), Ok(b)) = (file.world(), taught.world()) else {
        return false;
    };
    // The world's types have no `PartialEq`; their `Debug` shows every field, and floats as
    // the shortest text that reads back to the same bits, so equal text is equal worlds.
    let run_part = |w: World| {
        format!(
            "{:?}",
            World {
                name: String::new(),
                description: String::new(),
                ..w
            }
        )
    };
    run_part(a) == run_part(b)
}
