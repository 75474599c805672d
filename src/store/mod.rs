//! Saved sessions: a RON file with everything needed to resume, weights in safetensors beside it.
//!
//! Writes are atomic (a temporary file in the same folder, fsync, rename) and the weights file
//! is named by its content hash and written before the RON that names it, so a crash at any
//! moment leaves the previous good save loadable. Loading checks the format version, the map's
//! content hash and the weights' hash, and refuses anything that does not fit, touching nothing.

use crate::irl::irlff::{TrainConfig, Trainer, TrainerState};
use crate::irl::net::{load_weights, save_weights};
use crate::teach::driver::Run;
use crate::teach::{Method, Protocol, ProtocolConfig};
use crate::world::map_file::load_world;
use crate::world::World;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The session format version this build writes and reads.
pub const SESSION_VERSION: u32 = 1;

/// Errors of saving or loading a session.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// Reading or writing failed (a full disk, a read-only folder...); nothing was replaced.
    #[error("{path}: {msg}")]
    Io {
        /// The file concerned.
        path: String,
        /// What went wrong.
        msg: String,
    },
    /// The file is not a session this build can load, at a known place.
    #[error("{path}:{line}:{col}: {msg}")]
    At {
        /// The session file.
        path: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        col: usize,
        /// What is wrong.
        msg: String,
    },
    /// The session does not fit what it refers to (its map, its weights, this build).
    #[error("{path}: {msg}")]
    Invalid {
        /// The session file.
        path: String,
        /// What is wrong.
        msg: String,
    },
}

/// The map a session was made on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapRef {
    /// The map file's path, as given when the session started.
    pub path: String,
    /// SHA-256 of the map file's bytes, to detect a changed map.
    pub sha256: String,
}

/// The weights file beside a session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightsRef {
    /// File name in the session's folder.
    pub file: String,
    /// SHA-256 of its bytes.
    pub sha256: String,
}

/// A saved session (RON, pretty-printed, stable field order).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SessionFile {
    /// Format version, [`SESSION_VERSION`].
    pub version: u32,
    /// The map.
    pub map: MapRef,
    /// The seed every random choice came from.
    pub seed: u64,
    /// Reward-learning settings.
    pub train: TrainConfig,
    /// The protocol: method, settings, RNG state, demonstrations (with who gave them and for
    /// which request), subgoals, failures, pending requests, the curve, the round.
    pub protocol: Protocol,
    /// theta_f and the planner's warm start.
    pub trainer: TrainerState,
    /// The reward net's weights.
    pub weights: WeightsRef,
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> StoreError {
    StoreError::Io {
        path: path.display().to_string(),
        msg: e.to_string(),
    }
}

/// SHA-256 of `bytes`, hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Write `bytes` to `path` atomically: a temporary file in the same folder, fsync, rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        fs::rename(&tmp, path)?;
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
        Ok::<(), std::io::Error>(())
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(io_err(path, e));
    }
    Ok(())
}

/// Save `run` (made on the map at `map_path`) to `path`; its weights go beside it.
pub fn save(path: &Path, map_path: &Path, run: &Run) -> Result<(), StoreError> {
    save_parts(path, map_path, &run.protocol, &run.trainer, run.seed())
}

/// Save a protocol and the trainer that goes with it (the TUI keeps them on two threads).
pub fn save_parts(
    path: &Path,
    map_path: &Path,
    protocol: &Protocol,
    trainer: &Trainer,
    seed: u64,
) -> Result<(), StoreError> {
    let map_bytes = fs::read(map_path).map_err(|e| io_err(map_path, e))?;
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "session".into());
    // Serialise the weights through a private temporary file, then place them by content hash.
    let tmp = dir.join(format!(".{stem}.weights-{}.tmp", std::process::id()));
    save_weights(trainer.net(), &tmp).map_err(|e| io_err(&tmp, e))?;
    let bytes = fs::read(&tmp).map_err(|e| io_err(&tmp, e));
    let _ = fs::remove_file(&tmp);
    let bytes = bytes?;
    let hash = sha256_hex(&bytes);
    let file = format!("{stem}.{}.safetensors", &hash[..16]);
    write_atomic(&dir.join(&file), &bytes)?;
    let previous = read_session_file(path).ok().map(|s| s.weights.file);
    let session = SessionFile {
        version: SESSION_VERSION,
        map: MapRef {
            path: map_path.display().to_string(),
            sha256: sha256_hex(&map_bytes),
        },
        seed,
        train: *trainer.config(),
        protocol: protocol.clone(),
        trainer: trainer.state(),
        weights: WeightsRef {
            file: file.clone(),
            sha256: hash,
        },
    };
    let text = to_ron(&session)?;
    write_atomic(path, text.as_bytes())?;
    // The old weights are no longer named by any save of this name.
    if let Some(old) = previous.filter(|old| *old != file && is_plain_file_name(old)) {
        let _ = fs::remove_file(dir.join(old));
    }
    Ok(())
}

/// The RON text of a session (pretty, `\n` line ends, stable order).
pub fn to_ron(session: &SessionFile) -> Result<String, StoreError> {
    let cfg = ron::ser::PrettyConfig::new().new_line("\n".to_string());
    let body = ron::ser::to_string_pretty(session, cfg).map_err(|e| StoreError::Invalid {
        path: "session".into(),
        msg: e.to_string(),
    })?;
    Ok(format!(
        "// hiirl session (format version {SESSION_VERSION}); weights in {}\n{body}\n",
        session.weights.file
    ))
}

fn is_plain_file_name(name: &str) -> bool {
    !name.is_empty() && !name.contains('/') && !name.contains('\\') && name != "." && name != ".."
}

/// Parse a session file's text (no checks against the map or weights yet).
pub fn parse_session(text: &str, path_label: &str) -> Result<SessionFile, StoreError> {
    // The version first, so a newer file says so instead of failing on a field.
    if let Some(v) = find_version(text) {
        if v != SESSION_VERSION as i64 {
            return Err(StoreError::Invalid {
                path: path_label.into(),
                msg: format!("session format version {v} is not supported; this build reads version {SESSION_VERSION}"),
            });
        }
    }
    if text.starts_with('\u{feff}') {
        return Err(StoreError::At {
            path: path_label.into(),
            line: 1,
            col: 1,
            msg: "not a valid session: the file starts with a UTF-8 byte-order mark (BOM); save it without one".into(),
        });
    }
    let session = ron::from_str::<SessionFile>(text).map_err(|e| StoreError::At {
        path: path_label.into(),
        line: e.span.start.line,
        col: e.span.start.col,
        msg: format!("not a valid session: {}", e.code),
    })?;
    validate_session(&session, path_label)?;
    Ok(session)
}

/// Refuse a parsed session whose settings or counts are out of range, before anything is built
/// from it (a net of `channels: 100000` would take gigabytes; a round of `u64::MAX` is no round).
fn validate_session(session: &SessionFile, path_label: &str) -> Result<(), StoreError> {
    let invalid = |msg: String| StoreError::Invalid {
        path: path_label.into(),
        msg: format!("its settings are out of range: {msg}"),
    };
    session.train.validate().map_err(invalid)?;
    let cfg = session.protocol.config();
    cfg.validate().map_err(invalid)?;
    let round = session.protocol.round();
    if round > cfg.rounds {
        return Err(invalid(format!(
            "round {round} is past the session's {} rounds",
            cfg.rounds
        )));
    }
    let points = session.protocol.curve().len();
    if points > cfg.rounds + 1 {
        return Err(invalid(format!(
            "{points} learning-curve points for {} rounds (at most {})",
            cfg.rounds,
            cfg.rounds + 1
        )));
    }
    Ok(())
}

/// The text of a session file's bytes; invalid UTF-8 is refused at its line and column.
fn session_text(bytes: Vec<u8>, path_label: &str) -> Result<String, StoreError> {
    String::from_utf8(bytes).map_err(|e| {
        let bytes = e.as_bytes();
        let good = &bytes[..e.utf8_error().valid_up_to()];
        let line = good.iter().filter(|&&b| b == b'\n').count() + 1;
        let line_start = good.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        // valid_up_to ends on a character boundary, so this slice is valid UTF-8.
        let col = std::str::from_utf8(&good[line_start..]).map_or(1, |s| s.chars().count() + 1);
        StoreError::At {
            path: path_label.into(),
            line,
            col,
            msg: "not a valid session: the file is not valid UTF-8 text".into(),
        }
    })
}

/// The `version: N` field of a RON text, if it can be read.
fn find_version(text: &str) -> Option<i64> {
    let i = text.find("version:")?;
    let rest = text[i + "version:".len()..].trim_start();
    let end = rest
        .find(|c: char| !(c.is_ascii_digit() || c == '-'))
        .unwrap_or(rest.len());
    rest[..end].parse().ok()
}

/// Read and parse a session file.
pub fn read_session_file(path: &Path) -> Result<SessionFile, StoreError> {
    let bytes = fs::read(path).map_err(|e| io_err(path, e))?;
    let label = path.display().to_string();
    let text = session_text(bytes, &label)?;
    parse_session(&text, &label)
}

/// A loaded session, ready to go on.
pub struct Loaded {
    /// The world, loaded from the session's map.
    pub world: World,
    /// The map's path.
    pub map_path: PathBuf,
    /// The protocol and trainer as they were saved.
    pub run: Run,
}

/// Load the session at `path`: its map (refused if changed), its weights (refused if their hash
/// differs), the protocol and the trainer state (refused if they do not fit the map).
pub fn load(path: &Path) -> Result<Loaded, StoreError> {
    let session = read_session_file(path)?;
    let label = path.display().to_string();
    let invalid = |msg: String| StoreError::Invalid {
        path: label.clone(),
        msg,
    };
    let map_path = PathBuf::from(&session.map.path);
    let map_bytes = fs::read(&map_path)
        .map_err(|e| invalid(format!("cannot read its map {}: {e}", map_path.display())))?;
    if sha256_hex(&map_bytes) != session.map.sha256 {
        return Err(invalid(format!(
            "its map {} has changed since the session was saved (content hash differs); restore the map or start a new session",
            map_path.display()
        )));
    }
    let world =
        load_world(&map_path).map_err(|e| invalid(format!("its map does not load: {e}")))?;
    session
        .protocol
        .check(&world)
        .map_err(|m| invalid(format!("the saved protocol does not fit the map: {m}")))?;
    if !is_plain_file_name(&session.weights.file) {
        return Err(invalid(format!(
            "the weights file name `{}` is not a plain file name",
            session.weights.file
        )));
    }
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let wpath = dir.join(&session.weights.file);
    let wbytes = fs::read(&wpath)
        .map_err(|e| invalid(format!("cannot read its weights {}: {e}", wpath.display())))?;
    if sha256_hex(&wbytes) != session.weights.sha256 {
        return Err(invalid(format!(
            "its weights file {} does not match the hash the session records",
            wpath.display()
        )));
    }
    let mut trainer =
        Trainer::new(&world, session.train, session.seed).map_err(|e| invalid(e.to_string()))?;
    load_weights(trainer.net_mut(), &wpath).map_err(|e| invalid(e.to_string()))?;
    trainer
        .restore_state(session.trainer)
        .map_err(|m| invalid(format!("the saved trainer state does not fit: {m}")))?;
    let run = Run::from_parts(session.protocol, trainer, session.seed);
    Ok(Loaded {
        world,
        map_path,
        run,
    })
}

/// One line of `hiirl sessions`.
#[derive(Debug, Clone, Serialize)]
pub struct Listing {
    /// The session file.
    pub path: String,
    /// Seconds since the epoch of the file's last write.
    pub saved_at: u64,
    /// What it holds, or why it is damaged.
    pub state: ListingState,
}

/// A listed session's contents, or the reason it cannot be read.
#[derive(Debug, Clone, Serialize)]
pub enum ListingState {
    /// A readable session.
    Ok {
        /// The map's path.
        map: String,
        /// The method.
        method: Method,
        /// The round reached.
        round: usize,
        /// Demonstration steps given.
        demo_steps: usize,
        /// Mean test steps after the last round, if any.
        last_test_steps: Option<f64>,
    },
    /// A file that cannot be loaded, and why.
    Damaged(String),
}

/// The sessions in `dir` (`*.ron`), newest first; damaged files are listed with the reason.
pub fn list(dir: &Path) -> Result<Vec<Listing>, StoreError> {
    let mut out = Vec::new();
    let entries = match fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(out),
        Err(e) => return Err(io_err(dir, e)),
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.extension().is_none_or(|e| e != "ron") {
            continue;
        }
        let mtime = entry
            .metadata()
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
            .map_or(0, |d| d.as_secs());
        let listing = match read_session_file(&path) {
            Ok(s) => Listing {
                path: path.display().to_string(),
                saved_at: mtime,
                state: ListingState::Ok {
                    map: s.map.path.clone(),
                    method: s.protocol.method(),
                    round: s.protocol.round(),
                    demo_steps: s.protocol.demo_steps(),
                    last_test_steps: s.protocol.curve().last().map(|c| c.eval.mean_steps),
                },
            },
            Err(e) => Listing {
                path: path.display().to_string(),
                saved_at: mtime,
                state: ListingState::Damaged(e.to_string()),
            },
        };
        out.push(listing);
    }
    out.sort_by(|a, b| b.saved_at.cmp(&a.saved_at).then(a.path.cmp(&b.path)));
    Ok(out)
}

/// Where `--save NAME` writes: `saves/NAME.ron`, or NAME itself if it is a path to a `.ron` file.
pub fn save_path(name: &str) -> PathBuf {
    let p = PathBuf::from(name);
    if p.extension().is_some_and(|e| e == "ron") || p.components().count() > 1 {
        p
    } else {
        Path::new("saves").join(format!("{name}.ron"))
    }
}

/// The default save name for a run: `<map>-<method>-<unix time>`.
pub fn default_name(world: &World, method: Method) -> String {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    format!("{}-{}-{t}", world.name, method.name())
}

/// Settings of a saved session, for re-running it from the start.
pub fn configs_of(session: &SessionFile) -> (ProtocolConfig, TrainConfig) {
    (*session.protocol.config(), session.train)
}

/// A teacher that gives a saved session's recorded answers again, in order.
pub struct Recorded {
    demos: std::collections::VecDeque<(crate::world::Trajectory, crate::teach::Giver)>,
    subgoals: Vec<crate::world::StateId>,
}

impl Recorded {
    /// The answers recorded in `session`.
    pub fn new(session: &SessionFile) -> Self {
        Recorded {
            demos: session
                .protocol
                .demos()
                .iter()
                .map(|d| (d.traj.clone(), d.giver))
                .collect(),
            subgoals: session.protocol.subgoals().to_vec(),
        }
    }

    /// Recorded demonstrations not given yet.
    pub fn remaining(&self) -> usize {
        self.demos.len()
    }
}

impl crate::teach::Teacher for Recorded {
    fn answer(
        &mut self,
        _world: &World,
        need: &crate::teach::Need,
    ) -> Option<crate::teach::Answer> {
        use crate::teach::{Answer, Need};
        match need {
            Need::FullDemo { .. } | Need::PartialDemo(_) => {
                self.demos.pop_front().map(|(t, g)| Answer::Demo(t, g))
            }
            Need::Subgoals => Some(Answer::Subgoals(self.subgoals.clone())),
            Need::Train | Need::Done => None,
        }
    }
}
