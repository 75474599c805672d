//! The terminal's input as events: a thread reads crossterm's keys, mouse and resizes and sends
//! them as [`Event`]s on the UI's one channel (beside the worker's and the signals'), so the
//! event loop blocks on a single `recv_timeout` instead of polling two sources by hand.

use super::event::Event;
use super::signals::SIGHUP;
use super::terminal::{hung_up, wait_input, Wait};
use ratatui::crossterm::event as ct;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Sender;
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long the thread waits for input before it looks whether it should stop.
const POLL: Duration = Duration::from_millis(25);

/// Reads the terminal while it lives; dropping it stops the thread (and waits for it, see the
/// `Drop`), so nothing reads stdin after it is gone (a cooked prompt then has stdin to itself).
pub(crate) struct InputForwarder {
    stop: Arc<AtomicBool>,
    error: Arc<Mutex<Option<std::io::Error>>>,
    thread: Option<JoinHandle<()>>,
}

impl InputForwarder {
    /// Start the thread that sends the terminal's events to `tx`.
    pub fn start(tx: Sender<Event>) -> std::io::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let error = Arc::new(Mutex::new(None));
        let (flag, slot) = (Arc::clone(&stop), Arc::clone(&error));
        let thread = std::thread::Builder::new()
            .name("hiirl-input".into())
            .spawn(move || {
                if let Err(e) = forward(&tx, &flag) {
                    *slot.lock().unwrap_or_else(PoisonError::into_inner) = Some(e);
                }
            })?;
        Ok(InputForwarder {
            stop,
            error,
            thread: Some(thread),
        })
    }

    /// The error that stopped the thread, if reading the terminal failed.
    pub(crate) fn take_error(&self) -> Option<std::io::Error> {
        self.error
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .take()
    }
}

/// How long dropping the forwarder waits for its thread on a terminal that hung up (it looks at
/// the stop flag every [`POLL`]).
const STOP_WAIT: Duration = Duration::from_secs(1);

impl Drop for InputForwarder {
    /// Stop the thread and wait for it, so nothing reads the terminal afterwards (a cooked
    /// prompt may follow). One exception: a terminal that hangs up between the thread's
    /// `poll(2)` and crossterm's read leaves crossterm spinning on end of file for ever, and the
    /// session must still save and end; once the terminal has hung up, the thread is waited for
    /// `STOP_WAIT` and then left behind (it reads nothing more; the process exit ends it).
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let started = Instant::now();
            while !t.is_finished() {
                if started.elapsed() >= STOP_WAIT && hung_up() {
                    return;
                }
                std::thread::sleep(Duration::from_millis(5));
            }
            let _ = t.join();
        }
    }
}

/// Send every terminal event until told to stop, the channel closes or the terminal hangs up.
fn forward(tx: &Sender<Event>, stop: &AtomicBool) -> std::io::Result<()> {
    while !stop.load(Ordering::SeqCst) {
        // A terminal that hangs up is a SIGHUP (the kernel may not send one once it is gone).
        if wait_input(POLL)? == Wait::HungUp {
            let _ = tx.send(Event::Signal(SIGHUP));
            return Ok(());
        }
        // Everything crossterm has (it buffers), and resizes, which it learns from SIGWINCH.
        while !stop.load(Ordering::SeqCst) && ct::poll(Duration::ZERO)? {
            let ev = match ct::read()? {
                ct::Event::Key(k) => Event::Key(k),
                ct::Event::Mouse(m) => Event::Mouse(m),
                ct::Event::Resize(w, h) => Event::Resize(w, h),
                _ => continue,
            };
            if tx.send(ev).is_err() {
                return Ok(());
            }
        }
    }
    Ok(())
}
