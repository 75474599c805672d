//! Entering and leaving the terminal's interactive mode: a guard that restores it on drop and a
//! panic hook that restores it before the panic message (raw mode, alternate screen, mouse);
//! and waiting for input in a way that notices when the terminal hangs up.

use super::worker::WORKER_THREAD;
use ratatui::backend::CrosstermBackend;
use ratatui::crossterm::cursor::MoveTo;
use ratatui::crossterm::event::{DisableMouseCapture, EnableMouseCapture};
use ratatui::crossterm::execute;
use ratatui::crossterm::terminal::{
    disable_raw_mode, enable_raw_mode, Clear, ClearType, EnterAlternateScreen, LeaveAlternateScreen,
};
use ratatui::Terminal;
use std::io::{stdout, Stdout};
use std::mem::ManuallyDrop;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Once, OnceLock};
use std::time::Duration;

/// Whether the terminal is currently in interactive mode (so restoring twice is harmless).
static ACTIVE: AtomicBool = AtomicBool::new(false);
static HOOK: Once = Once::new();

/// The terminal type the TUI draws on.
pub(crate) type Term = Terminal<CrosstermBackend<Stdout>>;

/// Puts the terminal in interactive mode; dropping it restores the terminal.
pub struct TerminalGuard {
    /// The ratatui terminal (dropped by the guard, unless the terminal is gone: see `drop`).
    pub terminal: ManuallyDrop<Term>,
}

impl TerminalGuard {
    /// Enter raw mode, the alternate screen and mouse capture, and install the panic hook.
    pub fn enter() -> std::io::Result<Self> {
        install_panic_hook();
        // Asked now, while the terminal is alive: see `stdin_is_terminal` and `input_fd`.
        stdin_is_terminal();
        #[cfg(unix)]
        input_fd();
        enable_raw_mode()?;
        ACTIVE.store(true, Ordering::SeqCst);
        if let Err(e) = execute!(stdout(), EnterAlternateScreen, EnableMouseCapture) {
            restore();
            return Err(e);
        }
        match Terminal::new(CrosstermBackend::new(stdout())) {
            Ok(terminal) => Ok(TerminalGuard {
                terminal: ManuallyDrop::new(terminal),
            }),
            Err(e) => {
                restore();
                Err(e)
            }
        }
    }
}

impl Drop for TerminalGuard {
    fn drop(&mut self) {
        if self.terminal.show_cursor().is_ok() {
            // SAFETY: dropped once, here, and never used again.
            unsafe { ManuallyDrop::drop(&mut self.terminal) };
        }
        // Else the terminal hung up: ratatui's drop would retry and `eprintln!` the failure,
        // which panics when stderr is that terminal; the process is leaving, so leak it.
        restore();
    }
}

/// Leave interactive mode: mouse capture off, main screen back, raw mode off. Idempotent.
///
/// The alternate screen is cleared and the cursor sent home before it is left: tmux 3.3a,
/// leaving an alternate screen whose pane grew since it was entered, puts rows of it (those
/// wider than the old width) on the main screen, the shell's; a blank one leaves nothing.
pub(crate) fn restore() {
    if ACTIVE.swap(false, Ordering::SeqCst) {
        let _ = execute!(
            stdout(),
            DisableMouseCapture,
            Clear(ClearType::All),
            MoveTo(0, 0),
            LeaveAlternateScreen,
            ratatui::crossterm::cursor::Show
        );
        let _ = disable_raw_mode();
    }
}

/// A panic on the UI thread restores the terminal before the message is printed. A panic on the
/// training thread leaves the terminal alone: the worker catches it and the UI shows it.
fn install_panic_hook() {
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if std::thread::current().name() == Some(WORKER_THREAD) && ACTIVE.load(Ordering::SeqCst)
            {
                return;
            }
            restore();
            previous(info);
        }));
    });
}

/// What waiting for the terminal's input found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Wait {
    /// Input may be ready (read it with crossterm).
    Input,
    /// Nothing came in time.
    Timeout,
    /// The terminal hung up (its window closed, the connection dropped): it will never answer.
    HungUp,
}

/// Whether stdin is a terminal, as it was the first time anyone asked (the guard asks on entry).
///
/// Asked once because the answer changes: after a hang-up `isatty(0)` fails (the tty's ioctls
/// return EIO), and a fresh check would send [`wait_input`] to crossterm's `poll`, which spins
/// for ever on that tty.
pub(crate) fn stdin_is_terminal() -> bool {
    use std::io::IsTerminal;
    static STDIN_TTY: OnceLock<bool> = OnceLock::new();
    *STDIN_TTY.get_or_init(|| std::io::stdin().is_terminal())
}

/// The descriptor of the terminal the TUI reads, to `poll(2)`: stdin when it is a terminal,
/// else the controlling terminal, which crossterm reads then (`hiirl teach < file`). That one is
/// opened once, when the guard enters, and kept; `None` without a controlling terminal.
#[cfg(unix)]
fn input_fd() -> Option<std::os::fd::RawFd> {
    use std::os::fd::AsRawFd;
    use std::os::unix::fs::OpenOptionsExt;
    static TTY: OnceLock<Option<std::fs::File>> = OnceLock::new();
    if stdin_is_terminal() {
        return Some(std::io::stdin().as_raw_fd());
    }
    TTY.get_or_init(|| {
        std::fs::OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_NOCTTY)
            .open("/dev/tty")
            .ok()
    })
    .as_ref()
    .map(AsRawFd::as_raw_fd)
}

/// Wait up to `timeout` for input on the terminal, and say so if it hung up.
///
/// Crossterm's own `poll` spins for ever on a hung-up tty (its reads return end of file), so the
/// wait is a `poll(2)` on the terminal's descriptor (`input_fd`), which reports the hang-up;
/// crossterm then reads without waiting.
pub(crate) fn wait_input(timeout: Duration) -> std::io::Result<Wait> {
    #[cfg(unix)]
    if let Some(fd) = input_fd() {
        return wait_fd(fd, timeout);
    }
    let ready = ratatui::crossterm::event::poll(timeout)?;
    Ok(if ready { Wait::Input } else { Wait::Timeout })
}

/// `poll(2)` one terminal descriptor for input, reporting a hang-up (or a closed descriptor) as
/// [`Wait::HungUp`] and an interrupted wait as [`Wait::Timeout`].
#[cfg(unix)]
pub(crate) fn wait_fd(fd: std::os::fd::RawFd, timeout: Duration) -> std::io::Result<Wait> {
    let mut pfd = libc::pollfd {
        fd,
        events: libc::POLLIN,
        revents: 0,
    };
    let ms = i32::try_from(timeout.as_millis()).unwrap_or(i32::MAX);
    // SAFETY: one valid pollfd, and the count says one.
    let n = unsafe { libc::poll(&mut pfd, 1, ms) };
    if n < 0 {
        let e = std::io::Error::last_os_error();
        return if e.kind() == std::io::ErrorKind::Interrupted {
            Ok(Wait::Timeout)
        } else {
            Err(e)
        };
    }
    if pfd.revents & (libc::POLLHUP | libc::POLLERR | libc::POLLNVAL) != 0 {
        return Ok(Wait::HungUp);
    }
    Ok(if n > 0 { Wait::Input } else { Wait::Timeout })
}

/// Whether the terminal the TUI reads has hung up (a check that does not wait). Asked by
/// `poll(2)` only, never through crossterm, whose lock a thread spinning on the dead terminal
/// may hold; without a terminal descriptor it never reports one (crossterm's poll cannot either).
pub(crate) fn hung_up() -> bool {
    #[cfg(unix)]
    if let Some(fd) = input_fd() {
        return matches!(wait_fd(fd, Duration::ZERO), Ok(Wait::HungUp));
    }
    false
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;

    /// A pty whose master closes hangs its slave up: `wait_fd` says so at once, and `isatty`
    /// on the slave then fails, which is why `stdin_is_terminal` answers once.
    #[test]
    fn a_hung_up_pty_is_reported_and_is_no_longer_a_tty() {
        let (mut master, mut slave) = (-1, -1);
        // SAFETY: two out-pointers to c_int; the name, termios and winsize may be null.
        let rc = unsafe {
            libc::openpty(
                &mut master,
                &mut slave,
                std::ptr::null_mut(),
                std::ptr::null(),
                std::ptr::null(),
            )
        };
        assert_eq!(rc, 0, "openpty: {}", std::io::Error::last_os_error());
        assert_eq!(wait_fd(slave, Duration::ZERO).unwrap(), Wait::Timeout);
        // SAFETY: a valid descriptor and a two-byte buffer.
        assert_eq!(unsafe { libc::write(master, b"x\r".as_ptr().cast(), 2) }, 2);
        assert_eq!(wait_fd(slave, Duration::from_secs(5)).unwrap(), Wait::Input);
        // SAFETY: both descriptors are ours and closed once.
        unsafe {
            assert_eq!(libc::isatty(slave), 1);
            libc::close(master);
        }
        assert_eq!(wait_fd(slave, Duration::ZERO).unwrap(), Wait::HungUp);
        // SAFETY: as above.
        unsafe {
            assert_eq!(libc::isatty(slave), 0, "a hung-up tty still answers isatty");
            libc::close(slave);
        }
    }
}
