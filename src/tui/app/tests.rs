//! Unit tests of the App model that need its private parts.

use super::*;
use crate::world::map_file::load_world;
use crate::world::paths;

/// Watch mode asks the teacher it was given, not the expert: its first demonstration is the
/// noisy teacher's from the run's teacher seed, and the teacher's stream moved on.
#[test]
fn watch_mode_answers_with_the_teacher_it_was_given() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid12.ron");
    let world = Arc::new(load_world(&path).unwrap());
    let kind = TeacherKind::Noisy { eps: 0.3 };
    let mut app = App::new(Arc::clone(&world), Method::HiIrl, 1, true);
    app.set_teacher(kind.build(teacher_seed(1)));
    let _ = app.update(Event::Resize(100, 30));
    for _ in 0..4 * AUTO_PACE_TICKS {
        let _ = app.update(Event::Tick);
        if !app.protocol().demos().is_empty() {
            break;
        }
    }
    let demos = app.protocol().demos();
    assert_eq!(demos.len(), 1, "watch mode gave no demonstration");
    let mdp = &world.mdp;
    let want = kind
        .build(teacher_seed(1))
        .demonstrate(mdp, mdp.start, &mdp.goals)
        .unwrap();
    assert_eq!(demos[0].traj, want);
    let shortest = paths::shortest_path(mdp, mdp.start, &mdp.goals).unwrap();
    assert_ne!(
        demos[0].traj, shortest,
        "the noisy teacher took the expert's path"
    );
    assert_ne!(app.teacher().rng(), kind.build(teacher_seed(1)).rng());
}
