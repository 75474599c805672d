//! Saved sessions: a RON file with everything needed to resume, weights in safetensors beside it.
//!
//! Writes are atomic (a temporary file in the same folder, fsync, rename) and the weights file
//! is named by its content hash and written before the RON that names it, so a crash at any
//! moment leaves the previous good save loadable. Loading checks the format version, the map's
//! content hash and the weights' hash, and refuses anything that does not fit, touching nothing.

use crate::irl::irlff::{TrainConfig, Trainer, TrainerState};
use crate::irl::net::save_weights;
use crate::teach::driver::Run;
use crate::teach::effort::Ledger;
use crate::teach::imperfect::{teacher_seed, SimulatedTeacher, TeacherKind};
use crate::teach::{Method, Protocol, ProtocolConfig};
use crate::world::error::FileAt;
use crate::world::World;
use serde::{Deserialize, Serialize};
use std::fs;
use std::path::{Path, PathBuf};

mod atomic;
mod listing;
mod load;
pub mod lock;
mod map_ref;
mod read;

/// The map a session runs on: [`crate::world::map_file::MapSource`], the one way into a map.
pub use crate::world::map_file::{sha256_hex, MapSource};
pub use atomic::{sweep_orphans, temp_file_in, write_atomic, write_atomic_with, write_new};
pub use listing::{list, Listing, ListingState};
pub use load::{load, load_read_only, Loaded};
pub use lock::SessionLock;
pub use map_ref::{MapRef, MapUse};
pub use read::{parse_session, read_map_ref, read_session_file};

/// The session format version this build writes and reads.
pub const SESSION_VERSION: u32 = 1;

/// Errors of saving or loading a session.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// Reading or writing failed (a full disk, a read-only folder...); nothing was replaced.
    #[error("{path}: {source}")]
    Io {
        /// The file concerned.
        path: String,
        /// What went wrong.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a session this build can load, at a known place.
    #[error("{at}: {msg}")]
    At {
        /// Where in the session file.
        at: FileAt,
        /// What is wrong.
        msg: String,
    },
    /// Another process has the session loaded or is saving it; nothing was touched.
    #[error("{path} is in use by another hiirl process (it holds {lock}); finish that one first")]
    Busy {
        /// The session file.
        path: String,
        /// Its lock file.
        lock: String,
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
    /// The automated teacher of the run (`expert` when absent, and then not written, so expert
    /// sessions read and write as before).
    #[serde(default, skip_serializing_if = "TeacherKind::is_expert")]
    pub teacher: TeacherKind,
    /// The imperfect teacher's random stream as it stood, so a resumed run goes on with it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teacher_rng: Option<rand_chacha::ChaCha8Rng>,
    /// Stars the person had marked but not confirmed when the session was saved (a save on
    /// SIGTERM while marking): `--load` shows them marked again. Absent (and then not written)
    /// when there are none, so older saves read as before.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub unconfirmed_stars: Vec<crate::world::StateId>,
    /// The person's effort, as `teach` records it (absent, and then not written, in saves made
    /// before it existed or by `replay`: "no effort recorded").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub effort: Option<Ledger>,
}

/// What a save keeps beside the run: the stars marked but not confirmed and the effort ledger.
#[derive(Debug, Clone, Copy, Default)]
pub struct Aside<'a> {
    /// Stars marked but not yet confirmed (usually none).
    pub marks: &'a [crate::world::StateId],
    /// The person's effort ledger, if the session keeps one.
    pub effort: Option<&'a Ledger>,
}

impl SessionFile {
    /// The session's teacher, its stream where it was saved (else fresh from the seed).
    pub fn teacher(&self) -> SimulatedTeacher {
        let mut t = self.teacher.build(teacher_seed(self.seed));
        if let Some(rng) = &self.teacher_rng {
            t.set_rng(rng.clone());
        }
        t
    }
}

/// An I/O error about `path`, keeping the error as its source.
fn io_err(path: &Path, source: std::io::Error) -> StoreError {
    StoreError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Save `run` (made on `map`) to `path`; its weights go beside it. `lock` is the session lock
/// the caller holds: it is moved to `path`'s lock if it is not that one already (and then held
/// until the caller drops it). A save never reads the map file.
pub fn save(
    path: &Path,
    map: &MapSource,
    run: &Run,
    lock: &mut Option<SessionLock>,
) -> Result<(), StoreError> {
    save_with(path, map, run, None, lock)
}

/// [`save`] with the session's effort ledger (`None`: the save records none).
pub fn save_with(
    path: &Path,
    map: &MapSource,
    run: &Run,
    effort: Option<&Ledger>,
    lock: &mut Option<SessionLock>,
) -> Result<(), StoreError> {
    let aside = Aside { marks: &[], effort };
    let teacher = run.teacher();
    save_parts(
        path,
        map,
        &run.protocol,
        &run.trainer,
        run.seed(),
        teacher,
        aside,
        lock,
    )
}

/// Save a protocol, the trainer that goes with it (the TUI keeps them on two threads) and the
/// run's automated teacher (its kind, and its random stream unless it is the expert), and what
/// it keeps aside (the stars marked but not yet confirmed, the effort ledger).
///
/// On any error the files this save created are removed and the previous save is untouched;
/// stale temporary files of the same session (a killed or failed earlier save) are swept first.
// Each argument is one part of the session the TUI keeps apart (two threads hold them).
#[allow(clippy::too_many_arguments)]
pub fn save_parts(
    path: &Path,
    map: &MapSource,
    protocol: &Protocol,
    trainer: &Trainer,
    seed: u64,
    teacher: &SimulatedTeacher,
    aside: Aside<'_>,
    lock: &mut Option<SessionLock>,
) -> Result<(), StoreError> {
    check_save_path(path)?;
    let dir = atomic::parent_dir(path);
    fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
    lock::ensure(lock, path)?;
    let locked = lock.as_ref().is_some_and(|l| l.covers(path));
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "session".into());
    lock::sweep_temps(dir, &stem, locked);
    // Serialise the weights through a private temporary file, then place them by content hash.
    // Created exclusively under an unguessable name (no planted link is written through).
    let tmp = temp_file_in(dir, &format!("{stem}.weights"), None).map_err(|e| io_err(dir, e))?;
    let bytes = save_weights(trainer.net(), tmp.path())
        .map_err(|e| io_err(tmp.path(), std::io::Error::other(e)))
        .and_then(|()| fs::read(tmp.path()).map_err(|e| io_err(tmp.path(), e)));
    drop(tmp);
    let bytes = bytes?;
    let hash = sha256_hex(&bytes);
    let file = format!("{stem}.{}.safetensors", &hash[..16]);
    let wpath = dir.join(&file);
    let existed = wpath.exists();
    let previous = read_session_file(path).ok().map(|s| s.weights.file);
    let session = SessionFile {
        version: SESSION_VERSION,
        map: MapRef::of(map),
        seed,
        train: *trainer.config(),
        protocol: protocol.clone(),
        trainer: trainer.state(),
        weights: WeightsRef {
            file: file.clone(),
            sha256: hash,
        },
        teacher: teacher.kind(),
        teacher_rng: (!teacher.kind().is_expert()).then(|| teacher.rng().clone()),
        unconfirmed_stars: aside.marks.to_vec(),
        effort: aside.effort.cloned(),
    };
    let written = to_ron(&session)
        .and_then(|text| write_atomic(&wpath, &bytes).map(|()| text))
        .and_then(|text| write_atomic(path, text.as_bytes()));
    if let Err(e) = written {
        // New weights that no save names would only fill the disk and confuse the next save.
        if !existed && previous.as_deref() != Some(file.as_str()) {
            let _ = fs::remove_file(&wpath);
        }
        return Err(e);
    }
    // The old weights are no longer named by this save; remove them unless another file here
    // (a copy of the RON kept as a backup) names them.
    if let Some(old) = previous.filter(|old| *old != file && is_plain_file_name(old)) {
        let mine = path.file_name().map(|n| n.to_string_lossy().to_string());
        let others = lock::named_elsewhere(dir, mine.as_deref().unwrap_or_default());
        if !others.iter().any(|t| t.contains(&old)) {
            let _ = fs::remove_file(dir.join(old));
        }
    }
    if locked && path.extension().is_some_and(|e| e == "ron") {
        lock::sweep_weights(dir, &stem, &file);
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

/// Where `--save NAME` writes: `saves/NAME.ron`, or NAME itself if it is a path to a `.ron` file.
pub fn save_path(name: &str) -> PathBuf {
    let p = PathBuf::from(name);
    if p.extension().is_some_and(|e| e == "ron") || p.components().count() > 1 {
        p
    } else {
        Path::new("saves").join(format!("{name}.ron"))
    }
}

/// The default save name for a run: `<map slug>-<method>-<unix time>` (a slug as the figures'
/// names are, so a map named `../../x` or `a/b` cannot put a save outside `saves/`).
pub fn default_name(world: &World, method: Method) -> String {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    format!(
        "{}-{}-{t}",
        crate::world::limits::slug(&world.name),
        method.name()
    )
}

/// Longest session file stem, in bytes: its weights (`STEM.<16 hex>.safetensors`) and their
/// temporary file (`.STEM.<16 hex>.safetensors.tmp-PID`) add up to 45 bytes to it, and a file
/// name has at most 255.
pub const MAX_STEM_BYTES: usize = 200;

/// Refuse a session path whose file name would give weights or temporary names too long for
/// the file system (checked before a run, not after it).
pub fn check_save_path(path: &Path) -> Result<(), StoreError> {
    let stem = path.file_stem().map_or(0, |s| s.len());
    if stem > MAX_STEM_BYTES {
        return Err(StoreError::Invalid {
            path: path.display().to_string(),
            msg: format!(
                "the session name is {stem} bytes long; at most {MAX_STEM_BYTES} are allowed (its weights and temporary files add to it)"
            ),
        });
    }
    Ok(())
}

/// Settings of a saved session, for re-running it from the start.
pub fn configs_of(session: &SessionFile) -> (ProtocolConfig, TrainConfig) {
    (*session.protocol.config(), session.train)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    #[test]
    fn io_errors_keep_their_source() {
        let path = Path::new("no-such-folder-hiirl/none.ron");
        let err = read_session_file(path).expect_err("a missing file fails");
        let source = err.source().expect("the I/O error is kept as the source");
        let io = source
            .downcast_ref::<std::io::Error>()
            .expect("the source is an io::Error");
        assert_eq!(io.kind(), std::io::ErrorKind::NotFound);
        assert_eq!(err.to_string(), format!("{}: {io}", path.display()));
    }
}
