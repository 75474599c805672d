//! The `hiirl sessions` listing: every saved session in a folder, damaged ones with the reason.

use super::load::check;
use super::{io_err, read_session_file, MapUse, StoreError};
use crate::teach::{Method, Verdict};
use serde::Serialize;
use std::fs;
use std::path::Path;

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
        /// The round reached, counted as the TUI counts it ([`Protocol::round_shown`]).
        ///
        /// [`Protocol::round_shown`]: crate::teach::Protocol::round_shown
        round: usize,
        /// The protocol's round limit (rounds 1..=`rounds` follow round 0).
        rounds: usize,
        /// Demonstration steps given.
        demo_steps: usize,
        /// Mean test steps after the last round, if any.
        last_test_steps: Option<f64>,
        /// Whether the map has terrain costs (then the test figure that counts is the cost).
        terrain: bool,
        /// Mean true cost of the test tasks after the last round, if any.
        last_test_cost: Option<f64>,
        /// The verdict on the curve so far (final ratio, steps to a stable oracle).
        verdict: Verdict,
        /// Which map loading it goes on with: the file, or the map as taught when the file
        /// has changed since.
        map_use: MapUse,
        /// The person's minutes drawing and marking, if the session records its effort.
        person_minutes: Option<f64>,
        /// The seconds the person waited for training, if the session records its effort.
        waiting_seconds: Option<f64>,
    },
    /// A file that cannot be loaded, and why.
    Damaged(String),
}

/// The sessions in `dir` (`*.ron`), newest first; damaged files (unreadable, or failing a check
/// of loading: map, protocol, weights) are listed with the reason. No net is built.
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
        let read = read_session_file(&path).and_then(|s| {
            check(&path, &s)
                .map(|c| (s, c))
                .map_err(|msg| StoreError::Invalid {
                    path: path.display().to_string(),
                    msg,
                })
        });
        let listing = match read {
            Ok((s, checked)) => {
                let effort = s.effort.as_ref().map(crate::teach::effort::Ledger::totals);
                Listing {
                    path: path.display().to_string(),
                    saved_at: mtime,
                    state: ListingState::Ok {
                        map: s.map.path.clone(),
                        method: s.protocol.method(),
                        round: s.protocol.round_shown(),
                        rounds: s.protocol.config().rounds,
                        demo_steps: s.protocol.demo_steps(),
                        last_test_steps: s.protocol.curve().last().map(|c| c.eval.mean_steps),
                        terrain: !checked.world.mdp.unit_costs(),
                        last_test_cost: s.protocol.curve().last().map(|c| c.eval.mean_cost),
                        verdict: Verdict::of_curve(&checked.world, s.protocol.curve()),
                        map_use: checked.map_use,
                        person_minutes: effort.map(|t| t.person_minutes),
                        waiting_seconds: effort.map(|t| t.waiting_seconds),
                    },
                }
            }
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
