//! SIGTERM, SIGHUP and SIGINT during `hiirl teach`: forwarded as [`Event::Signal`] into the UI's
//! own channel, so [`App::update`](super::app::App::update) handles them as it handles Ctrl-C
//! (autosave, restore the terminal, exit) instead of the process dying with the terminal raw.

use super::event::Event;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Sender;
use std::sync::Arc;

/// Hang-up: the terminal is gone (nothing may wait for it any more).
#[cfg(unix)]
pub const SIGHUP: i32 = signal_hook::consts::SIGHUP;
/// Interrupt (`kill -INT`; Ctrl-C in the TUI arrives as a key, the terminal is raw).
#[cfg(unix)]
pub const SIGINT: i32 = signal_hook::consts::SIGINT;
/// Polite termination (`kill`, a service manager stopping the session).
#[cfg(unix)]
pub const SIGTERM: i32 = signal_hook::consts::SIGTERM;
/// Hang-up (the POSIX number; never delivered on this platform).
#[cfg(not(unix))]
pub const SIGHUP: i32 = 1;
/// Interrupt (the POSIX number).
#[cfg(not(unix))]
pub const SIGINT: i32 = 2;
/// Termination (the POSIX number).
#[cfg(not(unix))]
pub const SIGTERM: i32 = 15;

/// The exit code of a session a signal ended: the shell convention 128 + the signal's number.
pub fn exit_code(signal: i32) -> i32 {
    128 + signal
}

/// The signal's name, for messages ("SIGTERM").
pub fn name(signal: i32) -> String {
    match signal {
        SIGHUP => "SIGHUP".into(),
        SIGINT => "SIGINT".into(),
        SIGTERM => "SIGTERM".into(),
        n => format!("signal {n}"),
    }
}

/// Catches the three signals while it lives and sends each one as [`Event::Signal`].
///
/// While [`SignalForwarder::exit_on_signal`] is on, a signal instead ends the process at once with
/// [`exit_code`]: that is for the moments the program waits on a person at a cooked terminal (the
/// "Save elsewhere?" prompt), where Ctrl-C must keep meaning "stop now".
pub(crate) struct SignalForwarder {
    exit_armed: Arc<AtomicBool>,
    #[cfg(unix)]
    handle: signal_hook::iterator::Handle,
    #[cfg(unix)]
    thread: Option<std::thread::JoinHandle<()>>,
}

impl SignalForwarder {
    /// Install the handlers and start the thread that forwards signals to `tx`.
    #[cfg(unix)]
    pub fn start(tx: Sender<Event>) -> std::io::Result<Self> {
        use signal_hook::iterator::Signals;
        let exit_armed = Arc::new(AtomicBool::new(false));
        let sigs = [SIGTERM, SIGHUP, SIGINT];
        // The conditional exit goes first, so an armed signal never reaches the channel.
        for &sig in &sigs {
            signal_hook::flag::register_conditional_shutdown(
                sig,
                exit_code(sig),
                Arc::clone(&exit_armed),
            )?;
        }
        let mut signals = Signals::new(sigs)?;
        let handle = signals.handle();
        let thread = std::thread::Builder::new()
            .name("hiirl-signals".into())
            .spawn(move || {
                for sig in signals.forever() {
                    if tx.send(Event::Signal(sig)).is_err() {
                        break;
                    }
                }
            })?;
        Ok(SignalForwarder {
            exit_armed,
            handle,
            thread: Some(thread),
        })
    }

    /// No signals to catch on this platform: a forwarder that never sends.
    #[cfg(not(unix))]
    pub fn start(_tx: Sender<Event>) -> std::io::Result<Self> {
        Ok(SignalForwarder {
            exit_armed: Arc::new(AtomicBool::new(false)),
        })
    }

    /// Whether a signal ends the process at once (on) or is sent as an event (off).
    pub(crate) fn exit_on_signal(&self, on: bool) {
        self.exit_armed.store(on, Ordering::SeqCst);
    }
}

impl Drop for SignalForwarder {
    fn drop(&mut self) {
        #[cfg(unix)]
        {
            self.handle.close();
            if let Some(t) = self.thread.take() {
                let _ = t.join();
            }
        }
    }
}
