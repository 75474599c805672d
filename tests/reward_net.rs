//! The deep reward nets and IRLFF on the bundled maps: learning, failures, determinism, persistence.

use hiirl::irl::irlff::{TrainConfig, TrainError, Trainer};
use hiirl::irl::net::{build_net, load_weights, save_weights, to_f64, NetKind, NetShape};
use hiirl::irl::rollout::rollout_greedy;
use hiirl::irl::state_visitation;
use hiirl::irl::DemoStats;
use hiirl::world::map_file::load_world;
use hiirl::world::{paths, Trajectory, World};
use std::path::Path;

fn world(name: &str) -> World {
    load_world(&Path::new(env!("CARGO_MANIFEST_DIR")).join("maps").join(name)).expect("bundled map loads")
}

fn expert(world: &World) -> Trajectory {
    let mdp = &world.mdp;
    paths::shortest_path(mdp, mdp.start, &mdp.goals).expect("goal reachable")
}

#[test]
fn one_expert_demo_teaches_the_shortest_path_on_grid12_with_each_net() {
    let w = world("grid12.ron");
    let demo = expert(&w);
    assert_eq!(demo.len(), 24);
    for net in [NetKind::MapFcn, NetKind::StateCnn] {
        let cfg = TrainConfig {
            net,
            ..TrainConfig::default()
        };
        let mut t = Trainer::new(&w, cfg, 7).unwrap();
        t.train_round(&w, std::slice::from_ref(&demo), &[], None, |_| {}).unwrap();
        let plan = t.plan(&w);
        let run = rollout_greedy(&w.mdp, &plan, w.mdp.start, 100);
        assert!(w.mdp.is_goal(run.last()), "{}: greedy rollout did not reach the goal", net.name());
        assert_eq!(run.len(), 24, "{}: greedy rollout took {} steps", net.name(), run.len());
    }
}

#[test]
fn same_seed_gives_bit_identical_rewards() {
    let w = world("grid12.ron");
    let demo = expert(&w);
    let run = |seed| {
        let mut t = Trainer::new(&w, TrainConfig { iters: 15, ..TrainConfig::default() }, seed).unwrap();
        t.train_round(&w, std::slice::from_ref(&demo), &[], None, |_| {}).unwrap();
        t.reward().to_vec()
    };
    let (a, b, c) = (run(3), run(3), run(4));
    assert_eq!(a, b, "same seed, different rewards");
    assert_ne!(a, c, "different seeds gave the same rewards");
}

#[test]
fn output_shapes_agree_with_every_bundled_map() {
    for name in ["grid12.ron", "grid16.ron", "grid32.ron", "parking.ron"] {
        let w = world(name);
        let shape = NetShape::default();
        for kind in [NetKind::MapFcn, NetKind::StateCnn] {
            if kind == NetKind::StateCnn && name == "parking.ron" {
                continue; // measured in the benchmark; one forward costs seconds (5,255 images)
            }
            let net = build_net(kind, &w, shape, 1).unwrap();
            let out = net.forward().unwrap();
            assert_eq!(out.reward.dims(), &[w.mdp.n_states], "{name} {}", kind.name());
            assert_eq!(out.fc1.dims(), &[w.mdp.n_states, shape.fc1], "{name} {}", kind.name());
            assert!(to_f64(&out.reward).unwrap().iter().all(|r| r.is_finite()));
        }
    }
}

#[test]
fn weights_round_trip_through_safetensors() {
    let w = world("grid16.ron");
    let dir = tempfile::tempdir().unwrap();
    for kind in [NetKind::MapFcn, NetKind::StateCnn] {
        let a = build_net(kind, &w, NetShape::default(), 11).unwrap();
        let path = dir.path().join(format!("{}.safetensors", kind.name()));
        save_weights(a.as_ref(), &path).unwrap();
        let mut b = build_net(kind, &w, NetShape::default(), 12).unwrap();
        let before = to_f64(&b.forward().unwrap().reward).unwrap();
        load_weights(b.as_mut(), &path).unwrap();
        let want = to_f64(&a.forward().unwrap().reward).unwrap();
        let got = to_f64(&b.forward().unwrap().reward).unwrap();
        assert_ne!(before, want);
        assert_eq!(got, want, "{}: loaded weights give another reward", kind.name());
    }
}

#[test]
fn a_non_finite_step_is_rolled_back_and_reported() {
    let w = world("grid12.ron");
    let demo = expert(&w);
    let cfg = TrainConfig {
        lr: 1e38,
        iters: 20,
        ..TrainConfig::default()
    };
    let mut t = Trainer::new(&w, cfg, 1).unwrap();
    let err = t.train_round(&w, std::slice::from_ref(&demo), &[], None, |_| {}).unwrap_err();
    assert!(matches!(err, TrainError::NonFinite { .. }), "{err}");
    assert!(t.reward().iter().all(|r| r.is_finite()), "a non-finite value reached the reward");
}

#[test]
fn irlff_uses_failures_to_lower_dead_end_reward_and_visitation() {
    // Failures that wander from the start into the left room's far corner and stop there.
    let w = world("grid12.ron");
    let mdp = &w.mdp;
    let demo = expert(&w);
    let grid = match &w.layout {
        hiirl::world::Layout::Grid(g) => g.clone(),
        _ => unreachable!(),
    };
    let corner = grid.state_at[1 * grid.cols + 1].expect("(1, 1) is free");
    let mut failures = Vec::new();
    for &start in &w.train_starts {
        if let Some(mut f) = paths::shortest_path(mdp, start, &[corner]) {
            for _ in 0..6 {
                f.push(mdp, 0);
            }
            failures.push(f);
        }
    }
    let on_demo: std::collections::HashSet<u32> = demo.states.iter().copied().collect();
    let dead: Vec<u32> = failures
        .iter()
        .flat_map(|f| f.states.iter().copied())
        .filter(|s| !on_demo.contains(s))
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    assert!(!dead.is_empty());
    let train = |fails: &[Trajectory]| {
        let mut t = Trainer::new(&w, TrainConfig::default(), 5).unwrap();
        t.train_round(&w, std::slice::from_ref(&demo), fails, None, |_| {}).unwrap();
        let r = t.reward().to_vec();
        let plan = t.plan(&w);
        let cfg = t.config().planner;
        let starts: Vec<Trajectory> = w.train_starts.iter().map(|&s| Trajectory::at(s)).collect();
        let p0 = DemoStats::new(mdp, &cfg, &starts).p0;
        let d = state_visitation(mdp, &plan.policy, &cfg, &p0, cfg.svf_horizon());
        let mean_r = r.iter().sum::<f64>() / r.len() as f64;
        let dead_r = dead.iter().map(|&s| r[s as usize] - mean_r).sum::<f64>() / dead.len() as f64;
        let dead_v: f64 = dead.iter().map(|&s| d[s as usize]).sum();
        (dead_r, dead_v)
    };
    let (r_without, v_without) = train(&[]);
    let (r_with, v_with) = train(&failures);
    eprintln!("dead-end reward (vs mean) {r_without:.4} -> {r_with:.4}, visitation {v_without:.5} -> {v_with:.5}");
    assert!(r_with < r_without, "failures did not lower the dead-end reward: {r_without} -> {r_with}");
    assert!(v_with < v_without, "failures did not lower dead-end visitation: {v_without} -> {v_with}");
}
