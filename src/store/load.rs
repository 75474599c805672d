//! Loading a session to go on: the checks against its map and weights file, then the trainer
//! built and restored, under the session's lock (or read-only, without one).

use super::{atomic, is_plain_file_name, read_session_file, sha256_hex, MapSource, SessionFile};
use super::{MapUse, SessionLock, StoreError};
use crate::irl::irlff::Trainer;
use crate::irl::net::{load_weights, NetKind};
use crate::teach::driver::Run;
use crate::world::World;
use std::fs;
use std::path::{Path, PathBuf};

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
    /// Which map it goes on with (the file, or the map as taught when the file changed).
    pub map_use: MapUse,
    /// The person's effort as recorded so far (`None`: no effort recorded).
    pub effort: Option<crate::teach::effort::Ledger>,
}

impl Loaded {
    /// What to tell a person about the map it goes on with (`None`: the map is as it was).
    pub fn map_note(&self) -> Option<String> {
        self.map_use.note(&self.map_path.display().to_string())
    }
}

/// What checking a session against its map and weights found, short of building the net.
pub(super) struct Checked {
    pub(super) world: World,
    map: MapSource,
    pub(super) map_use: MapUse,
    weights: PathBuf,
}

/// The checks of loading that need no net: the map ([`super::MapRef::resolve`]: built in, kept
/// inside, the file, or the map as taught when the file changed), the protocol against the map,
/// the weights file's name and hash.
pub(super) fn check(path: &Path, session: &SessionFile) -> Result<Checked, String> {
    let (map, map_use) = session.map.resolve()?;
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
        map_use,
        weights: wpath,
    })
}

/// Load the session at `path`: its map (the map as taught if the file changed; refused if it
/// changed and the save keeps no copy), its weights (refused if their hash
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
        map_use,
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
    let effort = session.effort.clone();
    let run = Run::from_parts(session.protocol, trainer, session.seed, teacher);
    Ok(Loaded {
        unconfirmed_stars,
        world,
        map_path: map.path.clone(),
        map,
        run,
        lock,
        map_use,
        effort,
    })
}
