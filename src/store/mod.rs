//! Saved sessions: a RON file with everything needed to resume, weights in safetensors beside it.
//!
//! Writes are atomic (a temporary file in the same folder, fsync, rename) and the weights file
//! is named by its content hash and written before the RON that names it, so a crash at any
//! moment leaves the previous good save loadable. Loading checks the format version, the map's
//! content hash and the weights' hash, and refuses anything that does not fit, touching nothing.

use crate::irl::irlff::{TrainConfig, Trainer, TrainerState};
use crate::irl::net::{load_weights, save_weights, NetKind};
use crate::teach::driver::Run;
use crate::teach::imperfect::{teacher_seed, SimulatedTeacher, TeacherKind};
use crate::teach::{Method, Protocol, ProtocolConfig};
use crate::world::{limits, World};
use serde::{Deserialize, Serialize};
use std::fs::{self, File};
use std::path::{Path, PathBuf};

mod atomic;
mod listing;
pub mod lock;

/// The map a session runs on: [`crate::world::map_file::MapSource`], the one way into a map.
pub use crate::world::map_file::{sha256_hex, MapSource};
pub use atomic::{sweep_orphans, write_atomic, write_atomic_with};
pub use listing::{list, Listing, ListingState};
pub use lock::SessionLock;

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
}

fn is_false(b: &bool) -> bool {
    !*b
}

impl MapRef {
    /// How a session records `map`.
    pub fn of(map: &MapSource) -> Self {
        MapRef {
            path: map.path.display().to_string(),
            sha256: map.sha256.clone(),
            builtin: map.builtin,
            text: map.embed.then(|| map.text.clone()),
        }
    }

    /// The map text this reference names, checked against its hash; `Err` says why not.
    pub fn source(&self) -> Result<MapSource, String> {
        let path = PathBuf::from(&self.path);
        let src = if self.builtin {
            MapSource::bundled(&path)
        } else if let Some(text) = &self.text {
            MapSource::embedded(&path, text)
        } else {
            MapSource::read(&path).map_err(|e| format!("cannot read its map: {e}"))?
        };
        if src.sha256 != self.sha256 {
            return Err(if self.builtin {
                format!(
                    "it was made on the built-in map {}, which differs in this build (content hash differs); use the build that saved it",
                    path.display()
                )
            } else if self.text.is_some() {
                "the map text kept inside it does not match its recorded hash".to_string()
            } else {
                format!(
                    "its map {} has changed since the session was saved (content hash differs); restore the map or start a new session",
                    path.display()
                )
            });
        }
        Ok(src)
    }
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
    save_parts(
        path,
        map,
        &run.protocol,
        &run.trainer,
        run.seed(),
        run.teacher(),
        &[],
        lock,
    )
}

/// Save a protocol, the trainer that goes with it (the TUI keeps them on two threads) and the
/// run's automated teacher (its kind, and its random stream unless it is the expert), and the
/// stars marked but not yet confirmed (`marks`, usually none).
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
    marks: &[crate::world::StateId],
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
    let tmp = dir.join(format!(".{stem}.weights-{}.tmp", std::process::id()));
    let bytes = save_weights(trainer.net(), &tmp)
        .map_err(|e| io_err(&tmp, std::io::Error::other(e)))
        .and_then(|()| fs::read(&tmp).map_err(|e| io_err(&tmp, e)));
    let _ = fs::remove_file(&tmp);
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
        unconfirmed_stars: marks.to_vec(),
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
    for (i, p) in session.protocol.curve().iter().enumerate() {
        check_point(&p.eval).map_err(|why| invalid(format!("learning-curve point {i}: {why}")))?;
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

/// Largest mean steps or cost a learning-curve point may hold (a test cap is far below).
const MAX_CURVE_VALUE: f64 = 1e12;

/// A learning-curve point's numbers: finite, from 0 to [`MAX_CURVE_VALUE`], one step count and
/// cost per test start, no more reached than tested (NaN and infinities are refused everywhere).
fn check_point(e: &crate::teach::Evaluation) -> Result<(), String> {
    let ok = |v: f64| v.is_finite() && (0.0..=MAX_CURVE_VALUE).contains(&v);
    if !ok(e.mean_steps) || !ok(e.mean_cost) || !e.costs.iter().all(|&c| ok(c)) {
        return Err(format!(
            "mean_steps {}, mean_cost {} and each cost must be finite numbers from 0 to {}",
            limits::short_float(e.mean_steps),
            limits::short_float(e.mean_cost),
            limits::short_float(MAX_CURVE_VALUE)
        ));
    }
    if e.steps.is_empty() || e.costs.len() != e.steps.len() || e.reached > e.steps.len() {
        return Err(format!(
            "{} steps, {} costs and {} reached do not fit one test (one step count and cost per test start, no more reached than tested)",
            e.steps.len(),
            e.costs.len(),
            e.reached
        ));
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
    let label = path.display().to_string();
    let bytes = read_capped(path, &label)?;
    let text = session_text(bytes, &label)?;
    parse_session(&text, &label)
}

/// The bytes of a session file: a regular file (a named pipe would block, a device never ends)
/// of at most [`limits::MAX_SESSION_BYTES`].
fn read_capped(path: &Path, label: &str) -> Result<Vec<u8>, StoreError> {
    use std::io::Read;
    let cap = limits::MAX_SESSION_BYTES;
    let invalid = |msg: String| StoreError::Invalid {
        path: label.to_string(),
        msg,
    };
    // stat, not open: opening a named pipe waits for a writer.
    let meta = fs::metadata(path).map_err(|e| io_err(path, e))?;
    if !meta.is_file() {
        return Err(invalid("not a session file: not a regular file".into()));
    }
    let too_big = || {
        invalid(format!(
            "the file is larger than the limit of {cap} bytes (64 MiB)"
        ))
    };
    if meta.len() > cap {
        return Err(too_big());
    }
    let mut bytes = Vec::new();
    File::open(path)
        .and_then(|f| f.take(cap + 1).read_to_end(&mut bytes))
        .map_err(|e| io_err(path, e))?;
    if bytes.len() as u64 > cap {
        return Err(too_big());
    }
    Ok(bytes)
}

/// A loaded session, ready to go on.
pub struct Loaded {
    /// The world, loaded from the session's map.
    pub world: World,
    /// The map's path.
    pub map_path: PathBuf,
    /// The map's text and hash, as the session recorded them (what later saves record).
    pub map: MapSource,
    /// The protocol and trainer as they were saved.
    pub run: Run,
    /// The session's lock, held while this process has it (`None` where no lock file can be
    /// made, e.g. a read-only folder).
    pub lock: Option<SessionLock>,
    /// The stars marked but not confirmed when it was saved (each a state of the map).
    pub unconfirmed_stars: Vec<crate::world::StateId>,
}

/// What checking a session against its map and weights found, short of building the net.
struct Checked {
    world: World,
    map: MapSource,
    weights: PathBuf,
}

/// The checks of loading that need no net: the map (built in, kept inside, or a file whose hash
/// must match), the protocol against the map, the weights file's name and hash.
fn check(path: &Path, session: &SessionFile) -> Result<Checked, String> {
    let map = session.map.source()?;
    let world = map
        .world()
        .map_err(|e| format!("its map does not load: {e}"))?;
    session
        .protocol
        .check(&world)
        .map_err(|m| format!("the saved protocol does not fit the map: {m}"))?;
    if session.protocol.demos().is_empty() && !session.protocol.curve().is_empty() {
        return Err("it has trained rounds but no demonstrations to learn from".into());
    }
    // The tabular net's FC1 is one feature per state; the others' width needs the net built.
    let width = (session.train.net == NetKind::Tabular).then_some(world.mdp.n_states);
    session.trainer.check_theta_f(width)?;
    if let Some(s) = (session.unconfirmed_stars.iter()).find(|&&s| s as usize >= world.mdp.n_states)
    {
        return Err(format!(
            "its unconfirmed star {s} is not a state of the map ({} states)",
            world.mdp.n_states
        ));
    }
    if !is_plain_file_name(&session.weights.file) {
        return Err(format!(
            "the weights file name `{}` is not a plain file name",
            session.weights.file
        ));
    }
    let dir = atomic::parent_dir(path);
    let wpath = dir.join(&session.weights.file);
    let wbytes = fs::read(&wpath)
        .map_err(|e| format!("cannot read its weights {}: {e}", wpath.display()))?;
    if sha256_hex(&wbytes) != session.weights.sha256 {
        return Err(format!(
            "its weights file {} does not match the hash the session records",
            wpath.display()
        ));
    }
    Ok(Checked {
        world,
        map,
        weights: wpath,
    })
}

/// Load the session at `path`: its map (refused if changed), its weights (refused if their hash
/// differs), the protocol and the trainer state (refused if they do not fit the map). The
/// session's lock is taken once the file parses: a session another process has is refused, and
/// a file that is no session is refused without even a lock file made beside it.
pub fn load(path: &Path) -> Result<Loaded, StoreError> {
    read_session_file(path)?;
    let lock = SessionLock::acquire(path)?;
    // Read again under the lock: another process may have saved in between.
    let session = read_session_file(path)?;
    load_from(path, session, lock)
}

/// [`load`] for a reader that never writes the session (`replay --session` reruns its answers
/// elsewhere): no lock is taken, so a session another process has open can be read, and the
/// [`Loaded::lock`] is `None` (a save with it would have to take the lock first).
pub fn load_read_only(path: &Path) -> Result<Loaded, StoreError> {
    let session = read_session_file(path)?;
    load_from(path, session, None)
}

/// The checks and the net of [`load`], on a session file already read.
fn load_from(
    path: &Path,
    session: SessionFile,
    lock: Option<SessionLock>,
) -> Result<Loaded, StoreError> {
    let label = path.display().to_string();
    let invalid = |msg: String| StoreError::Invalid {
        path: label.clone(),
        msg,
    };
    let Checked {
        world,
        map,
        weights: wpath,
    } = check(path, &session).map_err(invalid)?;
    let teacher = session.teacher();
    let mut trainer =
        Trainer::new(&world, session.train, session.seed).map_err(|e| invalid(e.to_string()))?;
    load_weights(trainer.net_mut(), &wpath).map_err(|e| invalid(e.to_string()))?;
    trainer
        .restore_state(session.trainer)
        .map_err(|m| invalid(format!("the saved trainer state does not fit: {m}")))?;
    let unconfirmed_stars = session.unconfirmed_stars.clone();
    let run = Run::from_parts(session.protocol, trainer, session.seed, teacher);
    Ok(Loaded {
        unconfirmed_stars,
        world,
        map_path: map.path.clone(),
        map,
        run,
        lock,
    })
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
    format!("{}-{}-{t}", crate::report::slug(&world.name), method.name())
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
