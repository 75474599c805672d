//! Issue 28's trial of the screens as a person: terrain without colour, a chart too short to
//! draw, the start picker of `m`, help dialogs that scroll, watch mode's offer and keys, the
//! cost of a demonstration being drawn on terrain; and its LOW findings: a click on the bay
//! driving `info`'s steps, the chart standing still while a path is drawn, the parking lot's
//! legends, the editor's words and `e`'s help.

use crate::support::tui::{ch, draw, expert_plan, key, mouse, trained, world};
use crate::tui_themes::{draw_editor, editor, terrain16_request};
use hiirl::teach::{Method, Need, ProtocolConfig, ProtocolVariant};
use hiirl::tui::app::{App, Screen};
use hiirl::tui::event::Event;
use hiirl::tui::kit::theme::{with_theme, Theme};
use hiirl::tui::ui::status::keys_hint;
use hiirl::world::{Geometry, StateId, World};
use ratatui::buffer::Buffer;
use ratatui::crossterm::event::{KeyCode, MouseButton, MouseEventKind};
use ratatui::layout::Rect;
use ratatui::style::Color;

/// The text of `area` in `buf`, a line per row.
fn text_of(buf: &Buffer, area: Rect) -> String {
    let mut s = String::new();
    for y in area.top()..area.bottom() {
        for x in area.left()..area.right() {
            s.push_str(buf[(x, y)].symbol());
        }
        s.push('\n');
    }
    s
}

/// Teach on `name` as Algorithm 1 is written, `auto` for watch mode, at `w` x `h`.
fn app_on(name: &str, auto: bool, w: u16, h: u16) -> App {
    let wd = world(name);
    let cfg = ProtocolConfig {
        protocol: ProtocolVariant::Paper,
        ..ProtocolConfig::for_world(&wd)
    };
    let mut app = App::with_config(wd, Method::HiIrl, cfg, 1, auto);
    let _ = app.update(Event::Resize(w, h));
    app
}

/// The expert's plan except at the test starts, where it stays put: every try from the
/// training start reaches its target (nothing is asked) while the test is far above the oracle.
fn lazy_at_tests_plan(world: &World) -> hiirl::irl::SoftPlan {
    let mut plan = expert_plan(world);
    let n = hiirl::world::N_ACTIONS;
    for &s in &world.task.test_starts {
        for a in 0..n {
            plan.policy[s as usize * n + a] = if a == 0 { 1.0 } else { 0.0 };
        }
    }
    plan
}

fn grid(world: &World) -> &hiirl::world::grid::GridLayout {
    match &world.layout {
        Geometry::Grid(g) => g,
        _ => panic!("a grid map expected"),
    }
}

/// P2: under `NO_COLOR` no cell has a colour, every terrain class shows its letter on the map
/// and in the legend, a path over terrain keeps the letter beside its dot, and the chart's
/// legend names each line's mark (before, terrain drew as blank cells and the legend's
/// swatches were empty).
#[test]
fn no_color_shows_every_terrain_class_by_its_letter() {
    for (w, h) in [(80, 24), (140, 45)] {
        let app = with_theme(Theme::mono(), || terrain16_request(w, h));
        let t = with_theme(Theme::mono(), || draw(&app, w, h));
        let buf = t.backend().buffer();
        for (i, c) in buf.content().iter().enumerate() {
            assert!(
                c.fg == Color::Reset && c.bg == Color::Reset,
                "{w}x{h}: a colour at cell {i}: {c:?}"
            );
        }
        let geom = app.geometry().expect("fits");
        let pane = geom.panes.world;
        let inside = Rect::new(pane.x + 1, pane.y + 1, pane.width - 2, pane.height - 2);
        let map = text_of(buf, inside);
        let border = text_of(buf, Rect::new(pane.x, pane.bottom() - 1, pane.width, 1));
        let g = grid(app.world());
        for t in &g.terrains {
            assert!(map.contains(t.ch), "{w}x{h}: no {} on the map\n{map}", t.ch);
            let item = format!("{} {} {}", t.ch, t.name, t.cost);
            assert!(border.contains(&item), "{w}x{h}: no {item:?} in {border}");
        }
        // A demonstrated cell on terrain: its dot, and the class's letter beside it.
        let on_terrain = (app.protocol().demos().iter())
            .flat_map(|d| d.traj.states.iter().copied())
            .find_map(|s| {
                let k = g.terrain.get(s as usize).copied().flatten()?;
                Some((s, g.terrains[usize::from(k)].ch))
            })
            .expect("the expert's path crosses terrain");
        let (r, c) = g.cell_of(on_terrain.0);
        let (x, y) = geom.screen_of_cell(r as usize, c as usize);
        let two = format!("{}{}", buf[(x, y)].symbol(), buf[(x + 1, y)].symbol());
        assert_eq!(two, format!("•{}", on_terrain.1), "{w}x{h}");
        if w == 140 {
            let side = text_of(buf, geom.panes.side);
            assert!(
                side.contains("▄ oracle") && side.contains("• HI-IRL"),
                "the chart's legend names no mark:\n{side}"
            );
        }
    }
    // The editor too: no colour at all, the classes by their letters.
    let ed = editor(140, 45);
    let t = with_theme(Theme::mono(), || draw_editor(&ed, 140, 45));
    let colours: Vec<_> = (t.backend().buffer().content().iter())
        .filter(|c| c.fg != Color::Reset || c.bg != Color::Reset)
        .collect();
    assert!(
        colours.is_empty(),
        "the editor under NO_COLOR: {} coloured cells, the first {:?}",
        colours.len(),
        colours.first()
    );
}

/// A chart pane too short for an axis that means something (80x24 during a request: two rows
/// labelled 100 and 0 with the oracle on the "0" row) writes the figures out instead; a taller
/// one draws each line on the row its ticks say.
#[test]
fn a_short_chart_writes_its_figures_and_a_tall_one_is_true_to_its_ticks() {
    let app = terrain16_request(80, 24);
    let t = draw(&app, 80, 24);
    let side = text_of(
        t.backend().buffer(),
        app.geometry().expect("fits").panes.side,
    );
    let o = app.oracle_cost();
    let last = app
        .protocol()
        .curve()
        .last()
        .expect("a round")
        .eval
        .mean_cost;
    let want = format!("cost {last:.1}, {:.2}x the oracle's {o:.1}", last / o);
    let flat: Vec<&str> = side
        .split(['│', '\n', ' '])
        .filter(|w| !w.is_empty())
        .collect();
    assert!(flat.join(" ").contains(&want), "no {want:?} in\n{side}");
    assert!(side.contains("By round: 0:"), "{side}");
    assert!(!side.contains("0  │"), "an axis of too few rows:\n{side}");
    // Taller charts: the oracle's line lies within a row of where the tick labels put it.
    for h in 9..=20u16 {
        let mut buf = Buffer::empty(Rect::new(0, 0, 60, h));
        with_theme(Theme::dark(), || {
            hiirl::tui::ui::chart::render_chart(&app, Rect::new(0, 0, 60, h), &mut buf)
        });
        let ticks: Vec<(f64, f64)> = (1..h - 3)
            .filter_map(|y| {
                let row: String = (1..8).map(|x| buf[(x, y)].symbol()).collect();
                let label = row.split('│').next().unwrap_or("");
                label.trim().parse::<f64>().ok().map(|v| (f64::from(y), v))
            })
            .collect();
        let all = text_of(&buf, Rect::new(0, 0, 60, h));
        assert!(ticks.len() >= 2, "h {h}: ticks {ticks:?}\n{all}");
        let ((y0, v0), (y1, v1)) = (ticks[ticks.len() - 1], ticks[0]);
        let row = y0 + (o - v0) * (y1 - y0) / (v1 - v0);
        let line = (1..h - 1)
            .find(|&y| (10..50).all(|x| buf[(x, y)].fg == Color::DarkGray))
            .expect("the oracle's line");
        assert!(
            (f64::from(line) - row).abs() <= 1.0,
            "h {h}: the oracle {o} drawn on row {line}, its ticks say {row:.1}: {ticks:?}\n{all}"
        );
    }
}

/// `m`'s start picker starts on the start (the marking cursor had been left on a wall, which the
/// picker showed while it said "Start: (0, 0)"), and it never rests on a wall: it jumps over
/// walls to the next free cell, and stops at the edge.
#[test]
fn the_start_picker_starts_at_the_start_and_skips_walls() {
    let w = world("grid12");
    let mut app = app_on("grid12", false, 120, 45);
    let _ = app.update(ch('e'));
    let _ = app.update(ch('e'));
    assert_eq!(app.screen(), Screen::Marking);
    for _ in 0..3 {
        let _ = app.update(key(KeyCode::Up));
    }
    assert!(
        app.marking().on_wall.is_some(),
        "the marking cursor on a wall"
    );
    let _ = app.update(key(KeyCode::Enter));
    let _ = app.update(trained(&w, 0, lazy_at_tests_plan(&w)));
    assert!(app.more_offered().is_some(), "{}", app.status().message);
    let _ = app.update(ch('m'));
    assert_eq!(app.screen(), Screen::PickStart);
    let g = grid(&w);
    let start = w.mdp.start;
    let (sr, sc) = g.cell_of(start);
    assert_eq!(app.marking().cursor_cell(g), (sr as usize, sc as usize));
    let t = draw(&app, 120, 45);
    let side = text_of(
        t.backend().buffer(),
        app.geometry().expect("fits").panes.side,
    );
    let label = format!("Start: {}", w.state_label(start));
    assert!(side.contains(&label), "no {label:?} in\n{side}");
    // Up to the edge: never on a wall.
    for _ in 0..g.rows {
        let _ = app.update(key(KeyCode::Up));
        assert_eq!(app.marking().on_wall, None, "{}", app.status().message);
    }
    // Across a wall: from (1, 7) left over the wall at (1, 6) to (1, 5).
    assert!(g.state_at_cell(1, 6).is_none() && g.state_at_cell(1, 5).is_some());
    let at: StateId = g.state_at_cell(1, 7).expect("free");
    let (x, y) = app.geometry().expect("fits").screen_of_cell(1, 7);
    let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
    assert_eq!(app.marking().cursor, at);
    let _ = app.update(key(KeyCode::Left));
    assert_eq!(app.marking().cursor, g.state_at_cell(1, 5).expect("free"));
    assert_eq!(app.marking().on_wall, None);
}

/// Every row of a help dialog can be read at 80x24: it scrolls (↑ ↓ PgUp PgDn Home End) when
/// it does not fit, and says so in its title (teach's lost Ctrl-S, the editor's its last rows).
#[test]
fn both_help_dialogs_scroll_to_their_last_row_at_80x24() {
    let (w, h) = (80, 24);
    let mut app = app_on("grid12", false, w, h);
    let _ = app.update(ch('?'));
    let first = text_of(draw(&app, w, h).backend().buffer(), Rect::new(0, 0, w, h));
    assert!(first.contains("scroll"), "{first}");
    let _ = app.update(key(KeyCode::End));
    let last = text_of(draw(&app, w, h).backend().buffer(), Rect::new(0, 0, w, h));
    assert!(
        last.contains("Ctrl-S") && last.contains("save now"),
        "{last}"
    );
    let _ = app.update(key(KeyCode::Home));
    let again = text_of(draw(&app, w, h).backend().buffer(), Rect::new(0, 0, w, h));
    assert_eq!(again, first);
    let mut ed = editor(w, h);
    let _ = ed.update(ch('?'));
    let rows: Vec<_> = hiirl::tui::editor::keys::help_rows().collect();
    let mut seen = String::new();
    for _ in 0..rows.len() {
        seen.push_str(&text_of(
            draw_editor(&ed, w, h).backend().buffer(),
            Rect::new(0, 0, w, h),
        ));
        let _ = ed.update(key(KeyCode::Down));
    }
    let flat: String = seen.split_whitespace().collect();
    for (label, what) in rows {
        let words: String = format!("{label}{what}").split_whitespace().collect();
        let head: String = words.chars().take(12).collect();
        assert!(
            flat.contains(&head),
            "the editor's help never shows {label:?} {what:?}"
        );
    }
}

/// Watch mode: a round that asks for nothing while the test is far above the oracle warns (in
/// red, as the interactive screen does) instead of a green "f finishes now"; and while the
/// expert answers, the key bar shows the keys that act, not the drawing keys it refuses.
#[test]
fn watch_mode_warns_above_the_oracle_and_shows_only_its_keys() {
    let w = world("grid12");
    let mut app = app_on("grid12", true, 120, 45);
    assert!(matches!(app.screen(), Screen::Drawing { .. }));
    let hint = keys_hint(&app);
    assert!(
        hint.contains("e answer now") && !hint.contains("undo") && !hint.contains("draw"),
        "{hint}"
    );
    for _ in 0..200 {
        if app.protocol().need() == Need::Train {
            break;
        }
        let _ = app.update(Event::Tick);
    }
    assert_eq!(app.protocol().need(), Need::Train);
    let _ = app.update(trained(&w, 0, lazy_at_tests_plan(&w)));
    assert!(app.finish_offered());
    let msg = app.status().message.clone();
    assert!(
        msg.contains("above the oracle's") && msg.contains("f finishes as it is"),
        "{msg}"
    );
    let t = with_theme(Theme::dark(), || draw(&app, 120, 45));
    let buf = t.backend().buffer();
    let side = app.geometry().expect("fits").panes.side;
    let offer = (side.top()..side.bottom())
        .find(|&y| text_of(buf, Rect::new(side.x, y, side.width, 1)).contains("asked for nothing"))
        .expect("the offer in the panel");
    let x = (side.left()..side.right())
        .find(|&x| buf[(x, offer)].symbol() == "T")
        .expect("its text");
    assert_eq!(buf[(x, offer)].fg, Theme::dark().error.fg.expect("red"));
}

/// Drawing on a terrain map shows the cost so far against the least this piece can cost (the
/// requests are judged on cost; it showed the steps only).
#[test]
fn drawing_on_terrain_shows_the_cost_so_far() {
    let w = world("terrain16");
    let mut app = app_on("terrain16", false, 140, 45);
    for _ in 0..3 {
        let _ = app.update(key(KeyCode::Down));
    }
    let d = app.draft().expect("drawing").clone();
    assert_eq!(d.traj.len(), 3);
    let cost = hiirl::tui::kit::terrain::cost_text(w.mdp.path_cost(&d.traj.states));
    let least = hiirl::world::paths::cost_min(&w.mdp, w.mdp.start, &w.mdp.goals).expect("goal");
    let want = format!(
        "Steps so far: 3, cost {cost} (least {})",
        hiirl::tui::kit::terrain::cost_text(least)
    );
    let t = draw(&app, 140, 45);
    let side = text_of(
        t.backend().buffer(),
        app.geometry().expect("fits").panes.side,
    );
    assert!(side.contains(&want), "no {want:?} in\n{side}");
}

/// A click on the target bay parks the car by the shortest way to the bay (any pose the goal
/// accepts), in the steps `hiirl info` gives (128 from the start), at every size and wherever on
/// the bay the click falls (before, the drive went to the goal poses nearest the click: 129
/// steps "by the shortest way" at some).
#[test]
fn a_click_on_the_bay_drives_the_steps_info_gives() {
    let w = world("parking");
    let Geometry::Parking(p) = &w.layout else {
        panic!("parking")
    };
    let mdp = &w.mdp;
    let best = hiirl::world::paths::shortest_path(mdp, mdp.start, &mdp.goals)
        .expect("reachable")
        .len();
    assert_eq!(best, 128, "hiirl info maps/parking.ron: optimal steps 128");
    let (x0, y0, x1, y1) = {
        let (dx, dy) = p.extent(p.target.heading);
        (
            p.target.x,
            p.target.y,
            p.target.x + dx - 1,
            p.target.y + dy - 1,
        )
    };
    for (sw, sh) in [(80, 24), (100, 30), (120, 45), (140, 45), (200, 60)] {
        let app = app_on("parking", false, sw, sh);
        let geom = app.geometry().expect("fits");
        let mut clicks = std::collections::BTreeSet::new();
        for py in (y0..=y1).step_by(3) {
            for px in (x0..=x1).step_by(3) {
                if let Some((x, y, _)) = geom.screen_of_pixel(px as f32, py as f32) {
                    clicks.insert((x, y));
                }
            }
        }
        for &(x, y) in &clicks {
            let near = geom.poses_near(&w, x, y);
            if !near.iter().any(|&s| mdp.is_goal(s)) {
                continue;
            }
            let mut app = app_on("parking", false, sw, sh);
            let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
            let drawn = app.draft().expect("drawing").traj.clone();
            assert!(mdp.is_goal(drawn.last()), "{sw}x{sh} at ({x}, {y})");
            assert_eq!(drawn.len(), best, "{sw}x{sh} at ({x}, {y})");
            let msg = &app.status().message;
            assert!(
                msg.contains(&format!("in {best} steps by the shortest way")),
                "{sw}x{sh} at ({x}, {y}): {msg}"
            );
        }
    }
}

/// The editor's words are teach's: a terrain class by its character and name, not its place in
/// the file's list ("as terrain class 0 does"); a class with the default name once ("Brush:
/// terrain q", not "terrain q q"); a cell as `(0, 0)`, not the file's `Cell(0, 0)`; and its
/// "press ? for keys" never split after the "?" when the message wraps.
#[test]
fn the_editors_words_are_teachs() {
    let mut ed = editor(140, 45);
    let typed = |ed: &mut hiirl::tui::editor::Editor, text: &str| {
        for c in text.chars() {
            let _ = ed.update(ch(c));
        }
        let _ = ed.update(key(KeyCode::Enter));
    };
    let _ = ed.update(ch('+'));
    typed(&mut ed, "m 3");
    let hiirl::tui::editor::model::Mode::Prompt(p) = ed.mode() else {
        panic!("the prompt stays open: {:?}", ed.mode())
    };
    let why = p.error.clone().expect("refused");
    assert!(
        why.contains("as terrain class `m` (mud) does") && !why.contains("class 0"),
        "{why}"
    );
    let _ = ed.update(key(KeyCode::Esc));
    let _ = ed.update(ch('+'));
    typed(&mut ed, "q 20");
    let _ = ed.update(key(KeyCode::BackTab));
    let _ = ed.update(key(KeyCode::Tab));
    assert_eq!(ed.message(), "Brush: terrain q.");
    let screen = text_of(
        draw_editor(&ed, 140, 45).backend().buffer(),
        Rect::new(0, 0, 140, 45),
    );
    assert!(
        screen.contains("Brush: terrain q ") && !screen.contains("terrain q q"),
        "{screen}"
    );
    let (r, c) = ed.cursor();
    assert!(screen.contains(&format!("Cursor ({r}, {c})")), "{screen}");
    assert!(!screen.contains("Cell("), "{screen}");
    let _ = ed.update(ch('T'));
    let want = format!("Test start at ({r}, {c}): ");
    assert!(ed.message().starts_with(&want), "{}", ed.message());
    // The opening message at every width its status line wraps at.
    let opened = hiirl::tui::editor::Editor::open(std::path::Path::new("maps/grid12.ron"), (8, 8))
        .expect("opens");
    assert!(
        opened.message().ends_with("press ? for keys."),
        "{}",
        opened.message()
    );
    for w in 10..60 {
        let rows = hiirl::tui::kit::status::message_lines(opened.message(), w, 6);
        assert!(
            rows.iter().all(|r| !r.ends_with(" ?") && r.trim() != "?"),
            "{w}: {rows:?}"
        );
    }
}

/// The arrow key that takes action `a` in `world` (a grid's move, or the lot's forward, back and
/// turns).
fn arrow_for(world: &World, a: usize) -> KeyCode {
    use hiirl::world::grid::Dir;
    use hiirl::world::parking::{BACK, FORWARD, TURN_CCW};
    match (&world.layout, Dir::from_action(a)) {
        (Geometry::Parking(_), _) if a == FORWARD => KeyCode::Up,
        (Geometry::Parking(_), _) if a == BACK => KeyCode::Down,
        (Geometry::Parking(_), _) if a == TURN_CCW => KeyCode::Left,
        (Geometry::Parking(_), _) => KeyCode::Right,
        (_, Some(Dir::Up)) => KeyCode::Up,
        (_, Some(Dir::Down)) => KeyCode::Down,
        (_, Some(Dir::Left)) => KeyCode::Left,
        (_, _) => KeyCode::Right,
    }
}

/// The chart and its axis stay where they are while the first demonstration is drawn, step by
/// step (the task panel grew a row at the first step, "Steps so far", and the chart lost it, its
/// ticks with it), on a plain grid, on terrain (whose line grows with the cost) and the lot.
#[test]
fn the_chart_stands_still_while_the_first_demonstration_is_drawn() {
    for name in ["grid12", "terrain16", "parking"] {
        let w = world(name);
        let path = hiirl::world::paths::shortest_path(&w.mdp, w.mdp.start, &w.mdp.goals)
            .expect("reachable");
        for (sw, sh) in [(80, 24), (100, 30), (120, 45), (140, 45), (200, 60)] {
            let mut app = app_on(name, false, sw, sh);
            let chart = |app: &App| {
                let t = draw(app, sw, sh);
                let side = app.geometry().expect("fits").panes.side;
                let text = text_of(t.backend().buffer(), side);
                let from = text.find("┌ Test").map(|at| text[..at].lines().count());
                (
                    from,
                    text.lines()
                        .skip(from.unwrap_or(0))
                        .map(|l| l.split('│').nth(1).unwrap_or("").trim().to_string())
                        .collect::<Vec<_>>(),
                )
            };
            let before = chart(&app);
            assert!(before.0.is_some(), "{name} {sw}x{sh}: no chart");
            for (i, &a) in path.actions.iter().enumerate() {
                let _ = app.update(key(arrow_for(&w, usize::from(a))));
                assert_eq!(app.draft().map(|d| d.traj.len()), Some(i + 1), "{name}");
                if i % 7 == 0 || i + 1 == path.len() {
                    assert_eq!(
                        chart(&app),
                        before,
                        "{name} {sw}x{sh}: after step {}",
                        i + 1
                    );
                }
            }
        }
    }
}

/// The parking lot's legend (its bottom border) names the car, the target bay, a star, the
/// parked cars and the paint in the dark and the light theme (each by a swatch of the colour
/// the lot draws it in) and under `NO_COLOR` (each by the glyph the lot is then drawn in); and
/// its path legend gives each path the glyph it is drawn with (the passed tries' `·`, which it
/// left out).
#[test]
fn the_parking_legend_names_every_colour_in_both_themes_and_without_colour() {
    let w = world("parking");
    let lot = Theme::dark().lot;
    let items = [
        (lot.car, "@", "car"),
        (lot.goal, "G", "target bay"),
        (lot.star, "★", "star"),
        (lot.parked, "▒", "parked"),
        (lot.paint, "░", "paint"),
    ];
    for (theme, name) in [
        (Theme::dark(), "dark"),
        (Theme::light(), "light"),
        (Theme::mono(), "NO_COLOR"),
    ] {
        for (sw, sh) in [(120, 45), (140, 45), (200, 60)] {
            let mut app = app_on("parking", false, sw, sh);
            let _ = app.update(ch('e'));
            let t = with_theme(theme, || draw(&app, sw, sh));
            let buf = t.backend().buffer();
            let pane = app.geometry().expect("fits").panes.world;
            let y = pane.bottom() - 1;
            let border = text_of(buf, Rect::new(pane.x, y, pane.width, 1));
            let inside = Rect::new(pane.x + 1, pane.y + 1, pane.width - 2, pane.height - 2);
            let lot = text_of(buf, inside);
            for (color, glyph, what) in items {
                let label = format!(" {what}");
                let at = border
                    .find(&label)
                    .unwrap_or_else(|| panic!("{name} {sw}x{sh}: no {what:?} in {border}"));
                // The two columns before the word: its swatch.
                let col = pane.x + border[..at].chars().count() as u16;
                let swatch = [&buf[(col - 2, y)], &buf[(col - 1, y)]];
                if theme.mono {
                    assert_eq!(swatch[1].symbol(), glyph, "{name} {sw}x{sh}: {what}");
                    if what != "star" {
                        assert!(lot.contains(glyph), "{name}: the lot has no {glyph}\n{lot}");
                    }
                } else {
                    assert!(
                        swatch.iter().all(|c| c.bg == color),
                        "{name} {sw}x{sh}: {what}'s swatch is {:?}",
                        swatch[0]
                    );
                    let drawn =
                        (inside.positions()).any(|p| buf[p].fg == color || buf[p].bg == color);
                    assert!(
                        drawn || what == "star",
                        "{name}: no {what} drawn in {color:?}"
                    );
                }
            }
        }
        // After a round, the tries: "· passed" (and the given demonstration's "•") in the
        // path legend, drawn in those glyphs on the lot without colour.
        let mut app = app_on("parking", false, 140, 45);
        let _ = app.update(ch('e'));
        let _ = app.update(ch('e'));
        let _ = app.update(key(KeyCode::Enter));
        let _ = app.update(trained(&w, 0, expert_plan(&w)));
        let _ = app.update(key(KeyCode::Tab));
        let t = with_theme(theme, || draw(&app, 140, 45));
        let pane = app.geometry().expect("fits").panes.world;
        let buf = t.backend().buffer();
        let top = text_of(buf, Rect::new(pane.x, pane.y, pane.width, 1));
        let bottom = text_of(buf, Rect::new(pane.x, pane.bottom() - 1, pane.width, 1));
        let legend = format!("{top}{bottom}");
        assert!(
            legend.contains("• given") && legend.contains("· passed"),
            "{name}: {legend}"
        );
        if theme.mono {
            let inside = Rect::new(pane.x + 1, pane.y + 1, pane.width - 2, pane.height - 2);
            assert!(
                text_of(buf, inside).contains('·'),
                "{name}: no passed try drawn"
            );
        }
    }
}

/// `e` is described wherever it works, not only for requests: the help names the first
/// demonstration, a request's piece, the extra one from a picked start and the map's stars,
/// and the first demonstration's key bar offers it (where it does draw the demonstration).
#[test]
fn e_is_described_wherever_it_works() {
    let rows: Vec<_> = hiirl::tui::app::keys::help_rows().collect();
    let at = rows.iter().position(|r| r.0 == "e").expect("an e row");
    let help: String = rows[at..]
        .iter()
        .take_while(|r| r.0 == "e" || r.0.is_empty())
        .map(|r| format!("{} ", r.1))
        .collect();
    for says in [
        "the first demonstration",
        "a request's piece",
        "m's start",
        "map's stars",
    ] {
        assert!(help.contains(says), "the help of e lacks {says:?}: {help}");
    }
    for name in ["grid12", "parking"] {
        let mut app = app_on(name, false, 120, 45);
        let status = app.geometry().expect("fits").panes.status;
        let bar = text_of(draw(&app, 120, 45).backend().buffer(), status);
        assert!(bar.contains("e expert"), "{name}:\n{bar}");
        let _ = app.update(ch('e'));
        assert_eq!(app.protocol().demos().len(), 1, "{name}: e drew it");
    }
}
