//! The colours of both screens by role, so each mark has one colour everywhere and each role
//! reads on a dark and on a light terminal: [`Theme::dark`] (the default), [`Theme::light`]
//! (`HIIRL_THEME=light`), and [`Theme::mono`] whenever `NO_COLOR` is set to anything non-empty
//! (no-color.org): no colour at all, the marks told apart by their glyphs and by bold and
//! reversed cells.

use ratatui::style::{Color, Modifier, Style};
use std::cell::Cell;

/// The colour roles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Theme {
    /// The theme's name (`dark`, `light`, `mono`).
    pub name: &'static str,
    /// Whether the theme has no colours (marks differ by glyph and modifier only).
    pub mono: bool,
    /// A confirmed star (subgoal).
    pub star: Style,
    /// A star the agent suggests, not yet marked (its own colour, not dimmed: it must be seen).
    pub suggested: Style,
    /// The marking cursor's cell (its background).
    pub cursor: Style,
    /// A mark on the cursor's cell (so a star stays readable under the cursor).
    pub on_cursor: Style,
    /// The demonstrations already given.
    pub demo: Style,
    /// The path being drawn, and the agent's head.
    pub draft: Style,
    /// A failed try of the agent.
    pub failed: Style,
    /// A try that reached the goal.
    pub reached: Style,
    /// A test start.
    pub test_start: Style,
    /// The test rollout on show.
    pub test_run: Style,
    /// The key names in the help and the summary.
    pub key: Style,
    /// The status message.
    pub message: Style,
    /// A refusal or an error.
    pub error: Style,
    /// The training gauge: its fill (the label is drawn over it in the contrasting colour).
    pub gauge: Style,
    /// The learning curve's line and round markers.
    pub curve: Style,
    /// The parking car's trail (the path being driven): not the centre line's yellow.
    pub trail: Style,
    /// A training start (the editor).
    pub train_start: Style,
    /// A check that passed (the editor's "the map loads", a passed try).
    pub ok: Style,
    /// A label drawn on the terminal's own background (S, the agent, policy arrows).
    pub label: Style,
    /// A wall cell's block (the same grey on both backgrounds: it is a cell, not a mark).
    pub wall: Color,
    /// A goal cell's background.
    pub goal: Color,
    /// The ink of a label on a goal cell (its `G`).
    pub on_goal: Color,
    /// A star's whole cell on the grid (its background), so it stands out over a path's dots.
    pub star_cell: Color,
    /// The ink of a star's `★` and number on its cell.
    pub on_star: Color,
    /// The parking lot's inks ([`Lot`]).
    pub lot: Lot,
}

/// The parking lot's inks: the lot keeps its dark asphalt on any terminal, so its marks take
/// the same inks in both colour themes (the dark theme's, where a role has one); without colour
/// every ink is the terminal's own and the lot is drawn in glyphs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Lot {
    /// Bare asphalt.
    pub asphalt: Color,
    /// Yellow paint (the centre line).
    pub paint: Color,
    /// A parked car.
    pub parked: Color,
    /// A white line.
    pub line: Color,
    /// The target bay's outline.
    pub goal: Color,
    /// The start's outline (the editor).
    pub start: Color,
    /// A star's car outline and heading arrow (bright over the asphalt and the paths' dots).
    pub star: Color,
    /// The car (the cursor, the agent).
    pub car: Color,
    /// The car's heading arrow.
    pub heading: Color,
    /// The demonstrations already given.
    pub demo: Color,
    /// The trail being driven (not the centre line's yellow).
    pub trail: Color,
    /// A failed try.
    pub failed: Color,
    /// A try that reached the target bay.
    pub reached: Color,
    /// The test rollout on show, and its start's arrow.
    pub test_run: Color,
    /// The latest greedy rollout (the policy view).
    pub rollout: Color,
    /// A test start's arrow (quiet: context, not a task).
    pub test_start: Color,
    /// A suggested star's arrow.
    pub suggested: Color,
}

/// The lot's inks on a colour terminal (either theme).
const LOT: Lot = Lot {
    asphalt: Color::Indexed(236),
    paint: Color::Yellow,
    parked: Color::Blue,
    line: Color::White,
    goal: Color::Green,
    start: Color::White,
    star: Color::LightRed,
    car: Color::Magenta,
    heading: Color::White,
    demo: Color::Cyan,
    trail: Color::Indexed(213),
    failed: Color::LightRed,
    reached: Color::LightGreen,
    test_run: Color::LightBlue,
    rollout: Color::White,
    test_start: Color::DarkGray,
    suggested: Color::DarkGray,
};

/// The lot without colour: the terminal's own everywhere (the canvas draws glyphs).
const LOT_MONO: Lot = Lot {
    asphalt: Color::Reset,
    paint: Color::Reset,
    parked: Color::Reset,
    line: Color::Reset,
    goal: Color::Reset,
    start: Color::Reset,
    star: Color::Reset,
    car: Color::Reset,
    heading: Color::Reset,
    demo: Color::Reset,
    trail: Color::Reset,
    failed: Color::Reset,
    reached: Color::Reset,
    test_run: Color::Reset,
    rollout: Color::Reset,
    test_start: Color::Reset,
    suggested: Color::Reset,
};

impl Theme {
    /// For a dark terminal background.
    pub const fn dark() -> Theme {
        let bold = Modifier::BOLD;
        Theme {
            name: "dark",
            mono: false,
            star: Style::new().fg(Color::LightRed).add_modifier(bold),
            suggested: Style::new().fg(Color::LightMagenta),
            cursor: Style::new().bg(Color::Magenta),
            on_cursor: Style::new().fg(Color::White).add_modifier(bold),
            demo: Style::new().fg(Color::Cyan),
            draft: Style::new().fg(Color::Yellow),
            failed: Style::new().fg(Color::LightRed),
            reached: Style::new().fg(Color::LightGreen),
            test_start: Style::new().fg(Color::DarkGray),
            test_run: Style::new().fg(Color::Indexed(117)),
            key: Style::new().fg(Color::Cyan).add_modifier(bold),
            message: Style::new().fg(Color::Yellow),
            error: Style::new().fg(Color::LightRed),
            gauge: Style::new().fg(Color::Cyan).bg(Color::DarkGray),
            curve: Style::new().fg(Color::LightCyan).add_modifier(bold),
            trail: Style::new().fg(Color::Indexed(213)),
            train_start: Style::new().fg(Color::Cyan),
            ok: Style::new().fg(Color::LightGreen),
            label: Style::new().fg(Color::White),
            wall: Color::Gray,
            goal: Color::Green,
            on_goal: Color::Black,
            star_cell: Color::Red,
            on_star: Color::White,
            lot: LOT,
        }
    }

    /// For a light terminal background: darker inks, the same roles.
    pub const fn light() -> Theme {
        let bold = Modifier::BOLD;
        Theme {
            name: "light",
            mono: false,
            star: Style::new().fg(Color::Red).add_modifier(bold),
            suggested: Style::new().fg(Color::Magenta),
            cursor: Style::new().bg(Color::LightMagenta),
            on_cursor: Style::new().fg(Color::Black).add_modifier(bold),
            demo: Style::new().fg(Color::Indexed(30)),
            draft: Style::new().fg(Color::Indexed(130)),
            failed: Style::new().fg(Color::Red),
            reached: Style::new().fg(Color::Green),
            test_start: Style::new().fg(Color::DarkGray),
            test_run: Style::new().fg(Color::Blue),
            key: Style::new().fg(Color::Blue).add_modifier(bold),
            message: Style::new().fg(Color::Indexed(130)),
            error: Style::new().fg(Color::Red),
            gauge: Style::new().fg(Color::Blue).bg(Color::Gray),
            curve: Style::new().fg(Color::Blue).add_modifier(bold),
            trail: Style::new().fg(Color::Indexed(127)),
            train_start: Style::new().fg(Color::Indexed(30)),
            ok: Style::new().fg(Color::Green),
            label: Style::new().fg(Color::Black),
            wall: Color::Gray,
            goal: Color::Green,
            on_goal: Color::Black,
            star_cell: Color::Red,
            on_star: Color::White,
            lot: LOT,
        }
    }

    /// No colours (`NO_COLOR`): glyphs and bold / reversed cells only.
    pub const fn mono() -> Theme {
        let (bold, rev) = (Modifier::BOLD, Modifier::REVERSED);
        let plain = Style::new();
        Theme {
            name: "mono",
            mono: true,
            star: plain.add_modifier(bold),
            suggested: plain.add_modifier(Modifier::DIM),
            cursor: plain.add_modifier(rev),
            on_cursor: plain.add_modifier(bold),
            demo: plain,
            draft: plain.add_modifier(bold),
            failed: plain,
            reached: plain,
            test_start: plain,
            test_run: plain.add_modifier(bold),
            key: plain.add_modifier(bold),
            message: plain,
            error: plain.add_modifier(bold),
            gauge: plain,
            curve: plain.add_modifier(bold),
            trail: plain.add_modifier(bold),
            train_start: plain,
            ok: plain,
            label: plain,
            wall: Color::Reset,
            goal: Color::Reset,
            on_goal: Color::Reset,
            star_cell: Color::Reset,
            on_star: Color::Reset,
            lot: LOT_MONO,
        }
    }

    /// The theme the environment asks for: mono when `NO_COLOR` is non-empty, light when
    /// `HIIRL_THEME=light`, dark otherwise.
    pub(crate) fn from_env() -> Theme {
        let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty());
        if var("NO_COLOR").is_some() {
            Theme::mono()
        } else if var("HIIRL_THEME").is_some_and(|v| v == "light") {
            Theme::light()
        } else {
            Theme::dark()
        }
    }

    /// `c` when the theme has colours, the terminal's own colour otherwise (for colours that
    /// are not a role: terrain swatches stay, marks lose theirs).
    pub fn color(&self, c: Color) -> Color {
        if self.mono {
            Color::Reset
        } else {
            c
        }
    }
}

/// `c` drawn with the theme in use: itself on a colour terminal, the terminal's own colour under
/// `NO_COLOR` (for colours that are no role; the marks keep their glyphs).
pub(crate) fn ink(c: Color) -> Color {
    theme().color(c)
}

thread_local! {
    /// A theme this thread draws with instead of the environment's (tests, previews).
    static CHOSEN: Cell<Option<Theme>> = const { Cell::new(None) };
}

/// The theme to draw with: the one [`with_theme`] set on this thread, else the environment's.
pub fn theme() -> Theme {
    CHOSEN.with(Cell::get).unwrap_or_else(|| {
        static ENV: std::sync::OnceLock<Theme> = std::sync::OnceLock::new();
        *ENV.get_or_init(Theme::from_env)
    })
}

/// Run `f` drawing with `t` on this thread (then the previous choice again).
pub fn with_theme<R>(t: Theme, f: impl FnOnce() -> R) -> R {
    let before = CHOSEN.with(|c| c.replace(Some(t)));
    let out = f();
    CHOSEN.with(|c| c.set(before));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_theme_keeps_its_marks_apart_and_mono_has_no_colour() {
        for t in [Theme::dark(), Theme::light(), Theme::mono()] {
            let marks = [t.star, t.suggested, t.draft, t.demo, t.test_run, t.trail];
            for (i, a) in marks.iter().enumerate() {
                for b in &marks[i + 1..] {
                    // In mono the glyphs differ (★ ☆ • ◦); with colour the styles do too.
                    assert!(t.mono || a != b, "{}: {a:?} = {b:?}", t.name);
                }
            }
            // The star under the cursor is drawn in on_cursor, never the cursor's own colour.
            assert!(t.mono || t.on_cursor.fg != t.cursor.bg, "{}", t.name);
        }
        let m = Theme::mono();
        for s in [m.star, m.cursor, m.demo, m.gauge, m.trail, m.error] {
            assert_eq!((s.fg, s.bg), (None, None), "{s:?}");
        }
        assert_eq!(with_theme(Theme::light(), || theme().name), "light");
    }
}
