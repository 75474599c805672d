//! Helper of `tests/tui_smoke.sh`: enters the teaching TUI's terminal mode (raw mode, alternate
//! screen, mouse capture) and panics on the UI thread, to check that the panic hook restores
//! the terminal before the message is printed.

use hiirl::tui::terminal::TerminalGuard;
use std::time::Duration;

fn main() -> std::io::Result<()> {
    let mut guard = TerminalGuard::enter()?;
    guard
        .terminal
        .draw(|f| f.render_widget(ratatui::widgets::Paragraph::new("about to panic"), f.area()))?;
    std::thread::sleep(Duration::from_millis(800));
    if guard.terminal.size()?.width > 0 {
        panic!("deliberate panic on the UI thread");
    }
    Ok(())
}
