//! Teach (terrain16, the parking lot) and the editor at 80x24, 140x45 and 200x60 in the dark and
//! the light theme, snapshotted with their colours, and the screens under `NO_COLOR`: no colour
//! at all, the parking lot drawn in glyphs.

use crate::support::tui::{ch, draw, key, stuck_plan, trained, world};
use hiirl::teach::{Method, Need};
use hiirl::tui::app::{App, Screen};
use hiirl::tui::editor::Editor;
use hiirl::tui::event::Event;
use hiirl::tui::kit::theme::{with_theme, Theme};
use ratatui::backend::TestBackend;
use ratatui::buffer::Buffer;
use ratatui::crossterm::event::KeyCode;
use ratatui::style::{Color, Modifier};
use ratatui::Terminal;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

/// The sizes a person uses.
const SIZES: [(u16, u16); 3] = [(80, 24), (140, 45), (200, 60)];

/// A buffer as text, then its styles: each distinct (foreground, background, modifiers) gets a
/// letter in first-seen order, a grid of those letters, and the legend of the letters; so a
/// snapshot shows where each colour is, and a theme's change shows as a change of the legend.
fn styled(buf: &Buffer) -> String {
    let area = buf.area;
    let mut text = String::new();
    let mut codes = String::new();
    let mut seen: Vec<(Color, Color, Modifier)> = Vec::new();
    const LETTERS: &[u8] = b"abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
    for y in area.top()..area.bottom() {
        for x in area.left()..area.right() {
            let cell = &buf[(x, y)];
            text.push_str(cell.symbol());
            let style = (cell.fg, cell.bg, cell.modifier);
            let i = seen.iter().position(|s| *s == style).unwrap_or_else(|| {
                seen.push(style);
                seen.len() - 1
            });
            codes.push(LETTERS.get(i).map_or('?', |&b| char::from(b)));
        }
        text.push('\n');
        codes.push('\n');
    }
    let mut legend = String::new();
    for (i, (fg, bg, m)) in seen.iter().enumerate() {
        let letter = LETTERS.get(i).map_or('?', |&b| char::from(b));
        let _ = writeln!(legend, "{letter}: fg {fg:?} bg {bg:?} {m:?}");
    }
    format!("{text}--- styles ---\n{codes}--- legend ---\n{legend}")
}

/// Teach on terrain16 at a request: the expert's demonstration, the suggested stars marked, a
/// first round that fails the subtask (the red path), so the request panel, the legend, the
/// chart and the status line all show.
pub(crate) fn terrain16_request(w: u16, h: u16) -> App {
    request_on("terrain16", w, h)
}

/// Teach on map `name` at its first request (the expert's demonstration, the suggested stars,
/// a first round that fails).
pub(crate) fn request_on(name: &str, w: u16, h: u16) -> App {
    request_in(world(name), w, h)
}

/// Teach in `wd` at its first request.
pub(crate) fn request_in(wd: std::sync::Arc<hiirl::world::World>, w: u16, h: u16) -> App {
    let cfg = hiirl::teach::ProtocolConfig {
        protocol: hiirl::teach::ProtocolVariant::Paper,
        ..hiirl::teach::ProtocolConfig::for_world(&wd)
    };
    let mut app = App::with_config(wd.clone(), Method::HiIrl, cfg, 1, false);
    let _ = app.update(Event::Resize(w, h));
    for e in [ch('e'), ch('g'), key(KeyCode::Enter)] {
        let _ = app.update(e);
    }
    assert_eq!(app.protocol().need(), Need::Train);
    let _ = app.update(trained(&wd, 0, stuck_plan(&wd)));
    let _ = app.update(key(KeyCode::Tab));
    assert!(
        matches!(app.screen(), Screen::Drawing { request: Some(_) }),
        "{:?}",
        app.screen()
    );
    app
}

/// Teach on the parking lot, marking: the expert's demonstration and the map's stars.
pub(crate) fn parking_marking(w: u16, h: u16) -> App {
    let wd = world("parking");
    let mut app = App::with_config(
        wd.clone(),
        Method::HiIrl,
        hiirl::teach::ProtocolConfig::for_world(&wd),
        1,
        false,
    );
    let _ = app.update(Event::Resize(w, h));
    let _ = app.update(ch('e'));
    let _ = app.update(ch('e'));
    assert_eq!(app.screen(), Screen::Marking);
    assert!(!app.marking().marks.is_empty(), "parking has stars");
    app
}

/// The editor on terrain16 with the cursor moved off the corner.
pub(crate) fn editor(w: u16, h: u16) -> Editor {
    let mut ed = Editor::open(Path::new("maps/terrain16.ron"), (16, 16)).expect("opens");
    let _ = ed.update(Event::Resize(w, h));
    for _ in 0..3 {
        let _ = ed.update(key(KeyCode::Down));
        let _ = ed.update(key(KeyCode::Right));
    }
    ed
}

pub(crate) fn draw_editor(ed: &Editor, w: u16, h: u16) -> Terminal<TestBackend> {
    let mut t = Terminal::new(TestBackend::new(w, h)).expect("backend");
    t.draw(|f| f.render_widget(ed, f.area())).expect("draw");
    t
}

/// The three screens at `w` x `h` drawn in theme `t`: (name, buffer).
fn screens(t: Theme, w: u16, h: u16) -> Vec<(&'static str, Buffer)> {
    with_theme(t, || {
        vec![
            (
                "teach_terrain16",
                draw(&terrain16_request(w, h), w, h)
                    .backend()
                    .buffer()
                    .clone(),
            ),
            (
                "teach_parking",
                draw(&parking_marking(w, h), w, h)
                    .backend()
                    .buffer()
                    .clone(),
            ),
            (
                "editor_terrain16",
                draw_editor(&editor(w, h), w, h).backend().buffer().clone(),
            ),
        ]
    })
}

/// Each screen at each size in the dark and the light theme: snapshotted with its colours, and
/// the two themes differ in their colours only (the same text).
#[test]
fn screens_in_the_dark_and_the_light_theme() {
    for (w, h) in SIZES {
        let dark = screens(Theme::dark(), w, h);
        let light = screens(Theme::light(), w, h);
        for ((name, d), (_, l)) in dark.iter().zip(&light) {
            let text = |b: &Buffer| b.content().iter().map(|c| c.symbol()).collect::<String>();
            assert_eq!(
                text(d),
                text(l),
                "{name} {w}x{h}: the themes change the text"
            );
            assert_ne!(d, l, "{name} {w}x{h}: the themes draw the same colours");
            insta::assert_snapshot!(format!("{name}_{w}x{h}_dark"), styled(d));
            insta::assert_snapshot!(format!("{name}_{w}x{h}_light"), styled(l));
        }
    }
}

/// Under `NO_COLOR` no cell of any screen has a colour (the terminal's own throughout, terrain
/// too: its classes show their letters), and the parking lot is drawn in glyphs: parked cars,
/// the car, the stars.
#[test]
fn no_color_draws_every_screen_without_colour() {
    let (w, h) = (140, 45);
    for (name, buf) in screens(Theme::mono(), w, h) {
        let mut bad = BTreeMap::new();
        for (i, c) in buf.content().iter().enumerate() {
            for col in [c.fg, c.bg] {
                if col != Color::Reset {
                    bad.entry(format!("{col:?}")).or_insert(i);
                }
            }
        }
        assert!(bad.is_empty(), "{name}: colours under NO_COLOR: {bad:?}");
        let text: String = buf.content().iter().map(|c| c.symbol()).collect();
        if name == "teach_parking" {
            for glyph in ["▒", "█", "@", "★", "•"] {
                assert!(text.contains(glyph), "{name}: no {glyph} in\n{text}");
            }
            assert!(!text.contains('▀'), "{name}: half blocks need colour");
        }
        insta::assert_snapshot!(format!("{name}_{w}x{h}_no_color"), styled(&buf));
    }
}

/// The top and bottom rows of the world pane of `app` drawn at `w` x `h`.
fn world_borders(app: &App, w: u16, h: u16) -> (String, String) {
    let t = draw(app, w, h);
    let pane = app.geometry().expect("fits").panes.world;
    let row = |y: u16| -> String {
        (pane.left()..pane.right())
            .map(|x| t.backend().buffer()[(x, y)].symbol().to_string())
            .collect()
    };
    (row(pane.top()), row(pane.bottom() - 1))
}

/// The paths' legend has a place whatever the pane's width: beside the title when it fits
/// (terrain16, even at 80x24); split between the top and the bottom border when the title
/// leaves too little room (grid12 at 80x24 during a request: given, failed and passed tries,
/// where the whole legend fitted nowhere and none was drawn); in the title's place when the
/// borders beside the title and the terrain legend cannot hold it all (the title bar names the
/// map then).
#[test]
fn the_path_legend_finds_room_in_a_narrow_pane() {
    for (w, h) in [(140, 45), (80, 24)] {
        let (top, bottom) = world_borders(&terrain16_request(w, h), w, h);
        assert!(
            top.contains("terrain16") && top.contains("• given"),
            "{w}x{h}: {top}"
        );
        assert!(
            top.contains("× failed") && !bottom.contains("given"),
            "{bottom}"
        );
    }
    let (top, bottom) = world_borders(&request_on("grid12", 80, 24), 80, 24);
    assert!(top.contains("grid12") && top.contains("• given"), "{top}");
    assert!(
        bottom.contains("× failed") && bottom.contains("· passed"),
        "grid12 80x24: the rest of the legend not below: {bottom}"
    );
    // Ten columns with a terrain class: the pane is 22 wide and the terrain legend fills the
    // bottom, so the legend takes the title's place.
    let text = r#"(
        version: 1,
        name: "narrow-map",
        description: "Ten columns of mud and plain, to see the legend's place.",
        world: Grid(
            cells: [
                "S.........", "..........", "..........", "mmmmmmmmm.", "..........",
                "..........", ".mmmmmmmmm", "..........", "..........", "G.........",
            ],
            terrain: [(char: 'm', name: "mud", cost: 4.0)],
        ),
        test_starts: [Cell(0, 5)],
        train_starts: [Cell(0, 0)],
    )"#;
    let narrow = std::sync::Arc::new(
        hiirl::world::map_file::parse_world(text, "narrow.ron").expect("the map loads"),
    );
    let app = request_in(narrow, 80, 24);
    let pane = app.geometry().expect("fits").panes.world;
    assert_eq!(pane.width, 22);
    let (top, bottom) = world_borders(&app, 80, 24);
    assert!(
        top.contains("• given") && top.contains("× failed") && !top.contains("narrow-map"),
        "{top}\n{bottom}"
    );
    assert!(
        bottom.contains("mud 4") && !bottom.contains("given"),
        "{bottom}"
    );
}

/// `g` on a demonstration the agent finds no star on says so (it said "all marked already"
/// with no star marked).
#[test]
fn g_without_suggestions_says_there_are_none() {
    let mut app = App::with_config(
        world("parking"),
        Method::HiIrl,
        hiirl::teach::ProtocolConfig::for_world(&world("parking")),
        1,
        false,
    );
    let _ = app.update(Event::Resize(140, 45));
    let _ = app.update(ch('e'));
    assert!(
        app.marking().suggested.is_empty(),
        "no suggestion on parking's demonstration"
    );
    let _ = app.update(ch('g'));
    let msg = &app.status().message;
    assert!(msg.starts_with("The agent has no star to suggest"), "{msg}");
    assert!(app.marking().marks.is_empty());
}
