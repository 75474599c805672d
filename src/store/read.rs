//! Reading a session file: its bytes (a regular file, capped), its text (UTF-8, refused at the
//! line and column of a bad byte), the RON parsed, and its settings and counts in range.

use super::{io_err, MapRef, SessionFile, StoreError, SESSION_VERSION};
use crate::world::error::FileAt;
use crate::world::limits;
use crate::world::map_file::read::{read_regular, Refused};
use std::path::Path;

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
            at: FileAt {
                path: path_label.into(),
                line: 1,
                col: 1,
            },
            msg: "not a valid session: the file starts with a UTF-8 byte-order mark (BOM); save it without one".into(),
        });
    }
    let session = ron::from_str::<SessionFile>(text).map_err(|e| StoreError::At {
        at: FileAt {
            path: path_label.into(),
            line: e.span.start.line,
            col: e.span.start.col,
        },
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
    check_curve(&session.protocol).map_err(|msg| StoreError::Invalid {
        path: path_label.into(),
        msg: format!("its learning curve is damaged: {msg}"),
    })?;
    check_extras(&session.protocol).map_err(|msg| StoreError::Invalid {
        path: path_label.into(),
        msg: format!("its extra demonstrations do not fit its learning curve: {msg}"),
    })?;
    let demos = session.protocol.demos().len();
    match &session.effort {
        Some(ledger) => ledger.check(demos).map_err(|msg| StoreError::Invalid {
            path: path_label.into(),
            msg: format!("its effort ledger is damaged: {msg}"),
        }),
        None => Ok(()),
    }
}

/// The curve's points, each a test's numbers ([`check_point`]), and how many there are: one per
/// round (0 to `rounds`) and at most one more per demonstration given unasked (one given after
/// the last round is trained into a point of its own).
fn check_curve(protocol: &crate::teach::Protocol) -> Result<(), String> {
    for (i, p) in protocol.curve().iter().enumerate() {
        check_point(&p.eval).map_err(|why| format!("learning-curve point {i}: {why}"))?;
    }
    let rounds = protocol.config().rounds;
    let extras = protocol.demos().iter().filter(|d| d.extra_after.is_some());
    let extras = extras.count();
    let points = protocol.curve().len();
    let most = rounds.saturating_add(1).saturating_add(extras);
    if points > most {
        return Err(format!(
            "{points} learning-curve points for {rounds} rounds and {extras} extra demonstrations (at most {most})"
        ));
    }
    Ok(())
}

/// Each demonstration given unasked (`extra_after: Some(k)`) where a replay gives it again: after
/// a trained round (k from 1 to the curve's length), in the order given, answering no request,
/// and after the demonstrations point k-1 counts and before point k (when there is one), so that
/// `replay --session` gives every recorded answer where it was given.
fn check_extras(protocol: &crate::teach::Protocol) -> Result<(), String> {
    let curve = protocol.curve();
    let extras = || {
        let demos = protocol.demos().iter().enumerate();
        demos.filter_map(|(i, d)| d.extra_after.map(|k| (i + 1, k, d)))
    };
    let mut last = 0usize;
    for (n, k, d) in extras() {
        if d.request.is_some() {
            return Err(format!(
                "demonstration {n} is marked as given unasked (extra_after: {k}) but answers a request"
            ));
        }
        if k == 0 || k > curve.len() {
            return Err(format!(
                "demonstration {n} was given after {k} learning-curve points, but an extra demonstration comes after a trained round and the curve has {} points",
                curve.len()
            ));
        }
        if k < last {
            return Err(format!(
                "demonstration {n} was given after {k} learning-curve points, before the extra demonstration ahead of it (after {last}): out of order"
            ));
        }
        last = k;
    }
    // Demonstration steps before each demonstration, and after the last.
    let steps: Vec<usize> = std::iter::once(0)
        .chain(protocol.demos().iter().scan(0usize, |sum, d| {
            *sum = sum.saturating_add(d.traj.len());
            Some(*sum)
        }))
        .collect();
    for (n, k, _) in extras() {
        let (before, through) = (steps[n - 1], steps[n]);
        let counted_before = curve[k - 1].demo_steps;
        let counted_after = curve.get(k).map(|p| p.demo_steps);
        if before < counted_before || counted_after.is_some_and(|c| through > c) {
            return Err(format!(
                "demonstration {n} was given after {k} learning-curve points, but the demonstration steps the curve counts there ({counted_before}{}) do not fit it",
                counted_after.map_or(String::new(), |c| format!(" then {c}"))
            ));
        }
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
            at: FileAt {
                path: path_label.into(),
                line,
                col,
            },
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

/// The map a session file names, read even when the rest of the file is refused (the map a
/// fresh session is offered on after a bad save); `None` when not even that part reads.
pub fn read_map_ref(path: &Path) -> Option<MapRef> {
    /// A session's `map` field, the other fields skipped unread.
    #[derive(serde::Deserialize)]
    struct MapOnly {
        map: MapRef,
    }
    let label = path.display().to_string();
    let text = String::from_utf8(read_capped(path, &label).ok()?).ok()?;
    ron::from_str::<MapOnly>(&text).ok().map(|m| m.map)
}

/// The bytes of a session file: a regular file (a named pipe would block, a device never ends)
/// of at most [`limits::MAX_SESSION_BYTES`], read by the one careful reader of every file.
fn read_capped(path: &Path, label: &str) -> Result<Vec<u8>, StoreError> {
    let cap = limits::MAX_SESSION_BYTES;
    let invalid = |msg: String| StoreError::Invalid {
        path: label.to_string(),
        msg,
    };
    read_regular(path, cap).map_err(|e| match e {
        Refused::Io(source) => io_err(path, source),
        Refused::NotAFile(_) | Refused::EmptyPipe => {
            invalid("not a session file: not a regular file".into())
        }
        Refused::TooBig => invalid(format!(
            "the file is larger than the limit of {cap} bytes (64 MiB)"
        )),
    })
}
