//! The parking lot's view: the raster at half-block resolution with the target bay, the paths,
//! the stars and the car, and the heading arrows over them.

use super::heatmap::{heat_color, Normaliser};
use super::shown::{paths_of, stars_of, suggested_of, test_run, PathKind};
use crate::irl::rollout::rollout_greedy;
use crate::teach::eval::eval_cap;
use crate::tui::app::{App, Screen};
use crate::tui::geometry::ViewGeom;
use crate::tui::kit::pixels::{Canvas, Px};
use crate::tui::kit::theme::theme;
use crate::world::{ParkingLayout, Pose, Trajectory};
use ratatui::buffer::Buffer;
use ratatui::style::{Color, Modifier};

fn car_rect(p: &ParkingLayout, pose: Pose) -> (i32, i32, i32, i32) {
    let (dx, dy) = p.extent(pose.heading);
    (pose.x, pose.y, pose.x + dx - 1, pose.y + dy - 1)
}

fn heading_arrow(h: u8) -> &'static str {
    ["→", "↓", "←", "↑"][usize::from(h % 4)]
}

/// The parking lot in half-block pixels: the raster (or the heat map on bare asphalt), the
/// target bay, the paths, the stars' and the car's outlines, then the heading arrows.
pub(super) fn render_parking(
    app: &App,
    p: &ParkingLayout,
    geom: &ViewGeom,
    scale: usize,
    buf: &mut Buffer,
) {
    let world = app.world();
    let (w, h) = (geom.inner.width as usize, geom.inner.height as usize * 2);
    let rows: Vec<&[u8]> = p.raster.chunks(p.width.max(1)).collect();
    let mut cv = Canvas::lot(w, h, scale, &rows);
    heat_on_asphalt(app, p, scale, &mut cv, (w, h));
    cv.rect(car_rect(p, p.target), Px::Goal, true);
    let all = paths_of(app);
    let agent = all.agent;
    let mut paths = all.list;
    let rollout: Option<Trajectory> = app
        .learned()
        .plan
        .as_ref()
        .filter(|_| app.view().policy)
        .map(|plan| rollout_greedy(&world.mdp, plan, world.mdp.start, eval_cap(world)));
    if let Some(r) = &rollout {
        paths.insert(0, (&r.states, PathKind::Rollout));
    }
    if let Some(run) = test_run(app) {
        paths.push((run, PathKind::TestRun));
    }
    // The trail being driven in its own colour: the paint's yellow is the centre line's.
    let lot = theme().lot;
    for (states, kind) in paths {
        let dot = Px::Path(kind.lot_ink(&lot), kind.lot_glyph());
        for &s in states {
            if let Some(pose) = p.pose_of(s) {
                let (cx, cy) = p.center(pose);
                cv.dot(cx, cy, dot);
            }
        }
    }
    // A star is a pose: the car's outline there, bright and over the paths (the cursor's car
    // is drawn over it).
    for &s in stars_of(app) {
        if let Some(pose) = p.pose_of(s) {
            cv.rect(car_rect(p, pose), Px::Star, true);
        }
    }
    let car = match app.screen() {
        Screen::Marking | Screen::PickStart => Some(app.marking().cursor),
        _ => app.draft().map(|d| d.traj.last()).or(agent),
    };
    if let Some(pose) = car.and_then(|s| p.pose_of(s)) {
        cv.rect(car_rect(p, pose), Px::Car, false);
    }
    cv.draw(geom.inner, buf);
    heading_arrows(app, p, geom, car, buf);
}

/// The heat map of the learned reward on the bare asphalt (each sub-pixel the best reward of
/// the poses centred in it), when the heat view is on.
fn heat_on_asphalt(
    app: &App,
    p: &ParkingLayout,
    scale: usize,
    cv: &mut Canvas,
    (w, h): (usize, usize),
) {
    if let Some(reward) = app
        .learned()
        .reward
        .as_deref()
        .filter(|_| app.view().heatmap)
    {
        let n = Normaliser::new(reward);
        let mut best = vec![f64::NEG_INFINITY; w * h];
        for (s, pose) in p.poses.iter().enumerate() {
            let (cx, cy) = p.center(*pose);
            let (x, y) = ((cx / scale as f32) as usize, (cy / scale as f32) as usize);
            if x < w && y < h {
                let v = reward.get(s).copied().unwrap_or(f64::NEG_INFINITY);
                let i = y * w + x;
                best[i] = best[i].max(v);
            }
        }
        let tc = app.view().truecolor;
        for (px, &v) in cv.pixels_mut().iter_mut().zip(&best) {
            if v.is_finite() && *px == Px::Asphalt {
                *px = Px::Heat(heat_color(n.at(v), tc));
            }
        }
    }
}

/// The heading arrows over the picture: test starts, the test rollout's start, suggested and
/// marked stars, and the car.
fn heading_arrows(
    app: &App,
    p: &ParkingLayout,
    geom: &ViewGeom,
    car: Option<crate::world::StateId>,
    buf: &mut Buffer,
) {
    let world = app.world();
    let lot = theme().lot;
    let mut arrow = |pose: Pose, color: Color| {
        let (cx, cy) = p.center(pose);
        if let Some((x, y, _)) = geom.screen_of_pixel(cx, cy) {
            if let Some(cell) = buf.cell_mut((x, y)) {
                cell.set_symbol(heading_arrow(pose.heading));
                cell.set_fg(color);
                cell.modifier.insert(Modifier::BOLD);
            }
        }
    };
    if app.view().test_starts {
        for &s in &world.task.test_starts {
            if let Some(pose) = p.pose_of(s) {
                arrow(pose, lot.test_start);
            }
        }
    }
    if let Some(pose) = test_run(app)
        .and_then(|t| t.first())
        .and_then(|&s| p.pose_of(s))
    {
        arrow(pose, lot.test_run);
    }
    for s in suggested_of(app) {
        if let Some(pose) = p.pose_of(s) {
            arrow(pose, lot.suggested);
        }
    }
    for &s in stars_of(app) {
        if let Some(pose) = p.pose_of(s) {
            arrow(pose, lot.star);
        }
    }
    if let Some(pose) = car.and_then(|s| p.pose_of(s)) {
        arrow(pose, lot.heading);
    }
}
