//! The map editor (`hiirl edit MAP`): paint a grid's walls, free cells and terrain, add, re-cost
//! and remove terrain classes, resize the grid, place the start, the goal, stars, test and
//! training starts, with the real loader checking the map live.
//!
//! [`model::Editor`] takes one [`Event`] at a time in `update` (no I/O) and returns
//! [`model::EditEffect`]s, which [`perform`] carries out (the atomic write of the map file); it draws
//! through `impl Widget for &Editor` (`render`); its keys are a table ([`keys::KEYS`]) that the
//! help overlay reads. [`run`] drives it in the terminal with the teaching session's terminal
//! guard, signal forwarder and input thread.

pub(crate) mod disk;
pub mod doc;
pub mod keys;
pub mod layout;
pub mod model;
pub(crate) mod render;

pub use model::{Ask, Check, EditEffect, EditOutcome, Editor, Mode, Prompt};

use super::event::Event;
use super::{input, signals, terminal, TuiError};
use std::path::PathBuf;
use std::sync::mpsc::{channel, Receiver};
use std::time::Duration;

/// The options of `hiirl edit`.
#[derive(Debug, Clone)]
pub struct EditOptions {
    /// The map file to edit (created on the first save when it does not exist).
    pub path: PathBuf,
    /// The (columns, rows) of a new map.
    pub size: (usize, usize),
}

/// Carry out the editor's effects: write the map atomically (and report back), or keep unsaved
/// work in the recovery file when a signal ends the editor.
pub fn perform(ed: &mut Editor, effects: Vec<EditEffect>) {
    for effect in effects {
        match effect {
            EditEffect::Save(text) => {
                if disk::changed_since(ed.path(), ed.on_disk()) && !ed.take_overwrite() {
                    ed.changed_on_disk();
                    continue;
                }
                let result = disk::write_map(ed.path(), text.as_bytes());
                if result.is_ok() {
                    ed.set_on_disk(Some(crate::store::sha256_hex(text.as_bytes())));
                }
                ed.saved(result);
            }
            EditEffect::Recover(text) => {
                let note = match disk::keep_unsaved(&ed.recovery_path(), &text) {
                    Ok(path) => format!("unsaved changes kept in {}", path.display()),
                    Err(e) => format!("unsaved changes lost: {e}"),
                };
                ed.set_recovered(note);
            }
        }
    }
}

/// Run the editor in the terminal until the person quits, asks to teach, or a signal comes.
pub fn run(opts: &EditOptions) -> Result<EditOutcome, TuiError> {
    let mut ed = Editor::open(&opts.path, opts.size)?;
    let (tx, rx) = channel();
    let signals = signals::SignalForwarder::start(tx.clone())?;
    let looped = {
        let mut guard = terminal::TerminalGuard::enter()?;
        let input = input::InputForwarder::start(tx)?;
        event_loop(&mut guard.terminal, &mut ed, &rx, &input)
    };
    if let Err(e) = looped {
        // A hang-up can fail the terminal before its SIGHUP is read: leave as the signal asks.
        if !terminal::hung_up() {
            return Err(e);
        }
        let fx = ed.update(Event::Signal(signals::SIGHUP));
        perform(&mut ed, fx);
    }
    drop(signals);
    if let Some(note) = ed.recovered() {
        super::say(format_args!("{note}\n"));
    }
    Ok(ed.outcome().cloned().unwrap_or(EditOutcome::Quit))
}

/// Draw, wait for the next event on the one channel (keys, mouse, resizes, signals), update.
fn event_loop(
    term: &mut terminal::Term,
    ed: &mut Editor,
    rx: &Receiver<Event>,
    input: &input::InputForwarder,
) -> Result<(), TuiError> {
    let size = term.size()?;
    let fx = ed.update(Event::Resize(size.width, size.height));
    perform(ed, fx);
    loop {
        // Seen before drawing: after a hang-up there is no terminal to draw on.
        if ed.outcome().is_some() {
            return Ok(());
        }
        term.draw(|f| f.render_widget(&*ed, f.area()))?;
        super::pump(rx, Duration::from_millis(250), input, |ev| {
            let fx = ed.update(ev);
            perform(ed, fx);
            ed.outcome().is_some()
        })?;
    }
}
