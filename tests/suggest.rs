//! The subgoals the agent suggests (issue 14): on every bundled map they include each of the
//! map's stars that is a door or a bridge, and number at most twice the map's stars.

use crate::support;
use hiirl::teach::{
    suggest_subgoals, Answer, AutoExpert, Method, Need, Protocol, ProtocolConfig, SubgoalSource,
    SuggestRule, Teacher,
};
use hiirl::world::{paths, Mdp, StateId, World, N_ACTIONS};

/// `mdp` with `s` made a wall: every move into it stays put.
fn without(mdp: &Mdp, s: StateId) -> Mdp {
    let mut m = mdp.clone();
    for from in 0..m.n_states {
        for a in 0..N_ACTIONS {
            if m.next[from * N_ACTIONS + a] == s {
                m.next[from * N_ACTIONS + a] = from as StateId;
            }
        }
    }
    m
}

/// The map's stars that are a door or a bridge, measured: removing one (as a wall) disconnects
/// the map's start from the goal or raises the least (true) cost between them.
fn doors(world: &World) -> Vec<StateId> {
    let mdp = &world.mdp;
    let base = paths::cost_min(mdp, mdp.start, &mdp.goals).expect("validated maps reach the goal");
    world
        .task
        .subgoals
        .iter()
        .copied()
        .filter(|&s| {
            paths::cost_min(&without(mdp, s), mdp.start, &mdp.goals).is_none_or(|c| c > base)
        })
        .collect()
}

/// What the protocol suggests after the first demonstration (the expert's, from the start).
fn suggested(world: &World) -> Vec<StateId> {
    let mdp = &world.mdp;
    let demo = paths::shortest_path(mdp, mdp.start, &mdp.goals).expect("reachable");
    suggest_subgoals(world, &[demo], SuggestRule::Bottleneck)
}

fn check(name: &str, least_doors: usize) {
    let world = support::bundled(&format!("{name}.ron"));
    let doors = doors(&world);
    assert!(
        doors.len() >= least_doors,
        "{name}: {} of the stars {:?} are doors",
        doors.len(),
        world.task.subgoals
    );
    let got = suggested(&world);
    let label = |v: &[StateId]| v.iter().map(|&s| world.state_label(s)).collect::<Vec<_>>();
    for d in &doors {
        assert!(
            got.contains(d),
            "{name}: the door {} is not among the suggested {:?}",
            world.state_label(*d),
            label(&got)
        );
    }
    assert!(
        got.len() <= 2 * world.task.subgoals.len(),
        "{name}: {} suggested ({:?}) against {} stars",
        got.len(),
        label(&got),
        world.task.subgoals.len()
    );
}

#[test]
fn grid12_suggests_its_doors() {
    check("grid12", 3);
}

#[test]
fn grid16_suggests_its_doors() {
    check("grid16", 5);
}

#[test]
fn grid32_suggests_its_doors() {
    check("grid32", 2);
}

#[test]
fn parking_suggests_its_doors() {
    check("parking", 0);
}

#[test]
fn terrain16_suggests_its_wall_gap() {
    check("terrain16", 1);
}

#[test]
fn terrain32_suggests_its_wall_gaps() {
    check("terrain32", 2);
}

/// A protocol of `method` with `source`, after the expert's first demonstration.
fn after_first_demo(world: &World, method: Method, source: SubgoalSource, seed: u64) -> Protocol {
    let cfg = ProtocolConfig {
        subgoals: source,
        ..ProtocolConfig::for_world(world)
    };
    let mut p = Protocol::new(world, method, cfg, seed);
    let need = p.need();
    let demo = AutoExpert
        .answer(world, &need)
        .expect("a full demonstration");
    p.answer(world, demo).expect("accepted");
    p
}

#[test]
fn the_subgoal_source_decides_where_hiirls_stars_come_from() {
    let world = support::bundled("terrain16.ron");
    // The map's: asked of the teacher, as always.
    let map = after_first_demo(&world, Method::HiIrl, SubgoalSource::Map, 1);
    assert_eq!(map.need(), Need::Subgoals);
    // Suggested: the protocol takes the suggestion itself and goes on to train.
    for (source, rule) in [
        (SubgoalSource::Suggested, SuggestRule::Bottleneck),
        (SubgoalSource::SuggestedStart, SuggestRule::StartBottleneck),
        (SubgoalSource::SuggestedChanges, SuggestRule::Changes),
    ] {
        let p = after_first_demo(&world, Method::HiIrl, source, 1);
        assert_eq!(p.need(), Need::Train, "{source:?}");
        let want = suggest_subgoals(&world, &p.demo_trajs(), rule);
        assert!(!want.is_empty());
        assert_eq!(p.subgoals(), want.as_slice(), "{source:?}");
    }
    // Random: what wr draws with the same seed; wr itself ignores the source.
    for seed in 1..4 {
        let random = after_first_demo(&world, Method::HiIrl, SubgoalSource::Random, seed);
        let wr = after_first_demo(&world, Method::Wr, SubgoalSource::Map, seed);
        let wr_suggested = after_first_demo(&world, Method::Wr, SubgoalSource::Suggested, seed);
        assert_eq!(random.subgoals(), wr.subgoals());
        assert_eq!(wr_suggested.subgoals(), wr.subgoals());
        assert_eq!(random.subgoals().len(), world.task.subgoals.len());
    }
    // The map's stars answered: the protocol keeps them.
    let mut p = map;
    p.answer(&world, Answer::Subgoals(world.task.subgoals.clone()))
        .unwrap();
    assert_eq!(p.subgoals(), world.task.subgoals.as_slice());
}
