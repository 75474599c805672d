//! The deep reward nets and IRLFF on the bundled maps: learning, failures, determinism, persistence.

use crate::support;
use hiirl::irl::irlff::{TrainConfig, TrainError, Trainer};
use hiirl::irl::net::{
    build_net, load_weights, save_weights, sorted_vars, to_f64, NetKind, NetShape,
};
use hiirl::irl::rollout::rollout_greedy;
use hiirl::irl::state_visitation;
use hiirl::world::{paths, Trajectory, World};

fn world(name: &str) -> World {
    support::bundled(name)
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
        t.train_round(&w, std::slice::from_ref(&demo), &[], None, |_| {})
            .unwrap();
        let plan = t.plan(&w);
        let run = rollout_greedy(&w.mdp, &plan, w.mdp.start, 100);
        assert!(
            w.mdp.is_goal(run.last()),
            "{}: greedy rollout did not reach the goal",
            net.name()
        );
        assert_eq!(
            run.len(),
            24,
            "{}: greedy rollout took {} steps",
            net.name(),
            run.len()
        );
    }
}

#[test]
fn same_seed_gives_bit_identical_rewards() {
    let w = world("grid12.ron");
    let demo = expert(&w);
    let run = |seed| {
        let mut t = Trainer::new(
            &w,
            TrainConfig {
                iters: 15,
                ..TrainConfig::default()
            },
            seed,
        )
        .unwrap();
        t.train_round(&w, std::slice::from_ref(&demo), &[], None, |_| {})
            .unwrap();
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
            assert_eq!(
                out.reward.dims(),
                &[w.mdp.n_states],
                "{name} {}",
                kind.name()
            );
            assert_eq!(
                out.fc1.dims(),
                &[w.mdp.n_states, shape.fc1],
                "{name} {}",
                kind.name()
            );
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
        assert_eq!(
            got,
            want,
            "{}: loaded weights give another reward",
            kind.name()
        );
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
    let err = t
        .train_round(&w, std::slice::from_ref(&demo), &[], None, |_| {})
        .unwrap_err();
    assert!(matches!(err, TrainError::NonFinite { .. }), "{err}");
    assert!(
        t.reward().iter().all(|r| r.is_finite()),
        "a non-finite value reached the reward"
    );
}

#[test]
fn irlff_uses_failures_to_lower_dead_end_reward_and_visitation() {
    // Failures that wander past the door into the top-right room's far corner and stop there.
    let w = world("grid12.ron");
    let mdp = &w.mdp;
    let demo = expert(&w);
    let grid = match &w.layout {
        hiirl::world::Geometry::Grid(g) => g.clone(),
        _ => unreachable!(),
    };
    let corner = grid.state_at[grid.cols + 10].expect("(1, 10) is free");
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
    let near_start = |s: u32| {
        w.train_starts
            .iter()
            .any(|&t| paths::step_min(mdp, t, &[s]).is_some_and(|d| d < 3))
    };
    let dead: Vec<u32> = failures
        .iter()
        .flat_map(|f| f.states.iter().copied())
        .filter(|&s| !on_demo.contains(&s) && !near_start(s))
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    assert!(!dead.is_empty());
    // A short round, so that the policy is still soft enough to visit the dead end without F,
    // and a lambda small enough for F to act within it (the default, 1000 down to 100, is set
    // for parking's long failure windows, where 100 down to 10 swamped the reward).
    let cfg = TrainConfig {
        iters: 4,
        lambda: 100.0,
        lambda_min: 10.0,
        ..TrainConfig::default()
    };
    let train = |fails: &[Trajectory]| {
        let mut t = Trainer::new(&w, cfg, 5).unwrap();
        t.train_round(&w, std::slice::from_ref(&demo), fails, None, |_| {})
            .unwrap();
        let r = t.reward().to_vec();
        let plan = t.plan(&w);
        let cfg = t.config().planner;
        let mut p0 = vec![0.0; mdp.n_states];
        for &s in &w.train_starts {
            p0[s as usize] += 1.0 / w.train_starts.len() as f64;
        }
        let d = state_visitation(mdp, &plan.policy, &cfg, &p0, cfg.svf_horizon());
        // The dead end's reward measured against the demonstrated path's.
        let path_r =
            demo.states.iter().map(|&s| r[s as usize]).sum::<f64>() / demo.states.len() as f64;
        let dead_r = dead.iter().map(|&s| r[s as usize] - path_r).sum::<f64>() / dead.len() as f64;
        let dead_v: f64 = dead.iter().map(|&s| d[s as usize]).sum();
        let run = rollout_greedy(mdp, &plan, mdp.start, 100);
        (dead_r, dead_v, run.len(), mdp.is_goal(run.last()))
    };
    let (r_without, v_without, _, _) = train(&[]);
    let (r_with, v_with, steps, reached) = train(&failures);
    eprintln!("dead-end reward (vs the path) {r_without:.4} -> {r_with:.4}, visitation {v_without:.3e} -> {v_with:.3e}");
    assert!(
        v_without > 1e-6,
        "the dead end was not visited even without F: {v_without:e}"
    );
    assert!(
        r_with < r_without,
        "failures did not lower the dead-end reward: {r_without} -> {r_with}"
    );
    assert!(
        v_with < 0.1 * v_without,
        "failures did not cut dead-end visitation tenfold: {v_without:e} -> {v_with:e}"
    );
    assert!(
        reached,
        "with F the greedy policy no longer reaches the goal ({steps} steps)"
    );
}

/// SHA-256 of the initial weights (each name, then its f32 values' little-endian bytes, in
/// sorted-name order) and of the learned reward (f64 bytes) after 3 IRLFF steps on the expert's
/// demonstration, with `failures` if given.
fn fingerprint(
    w: &World,
    net: NetKind,
    failures: impl Fn(&Trajectory) -> Vec<Trajectory>,
) -> (String, String) {
    use sha2::{Digest, Sha256};
    // On the reference solver, whose bits are those of sessions saved before the fast solver
    // became the default (a save that names no solver resumes with it); this pins the nets.
    let mut cfg = TrainConfig {
        net,
        iters: 3,
        ..TrainConfig::for_world(w)
    };
    cfg.planner.solver = hiirl::irl::Solver::Reference;
    let mut t = Trainer::new(w, cfg, 7).unwrap();
    let mut weights = Sha256::new();
    for (name, var) in sorted_vars(t.net().varmap()) {
        weights.update(name.as_bytes());
        for x in var
            .as_tensor()
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap()
        {
            weights.update(x.to_le_bytes());
        }
    }
    let demo = expert(w);
    let fails = failures(&demo);
    let done = t
        .train_round(w, std::slice::from_ref(&demo), &fails, None, |_| {})
        .unwrap();
    assert_eq!(done, 3);
    let mut reward = Sha256::new();
    for r in t.reward() {
        reward.update(r.to_le_bytes());
    }
    let hex = |d: Sha256| {
        d.finalize()
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect::<String>()
    };
    (hex(weights), hex(reward))
}

/// The first half of the expert's path: a partial run that stops short of the goal.
fn half_of(demo: &Trajectory) -> Vec<Trajectory> {
    let half = demo.len() / 2;
    vec![Trajectory {
        states: demo.states[..=half].to_vec(),
        actions: demo.actions[..half].to_vec(),
    }]
}

#[test]
fn initial_weights_and_three_irlff_steps_are_pinned() {
    // These hashes pin the behaviour of the reward nets as of commit 3e87e47, before the
    // src/irl/ refactor of issue 10: the seeded initial weights (ChaCha8, Kaiming-normal, drawn
    // in sorted variable-name order, names included) and the reward after three IRLFF steps.
    // docs/results figures depend on both; a change here must be deliberate.
    // Since issue 13 map-fcn runs as matrix products with fused custom ops
    // (src/irl/net/ops.rs): the same function to f32 rounding (tests/map_fcn.rs), not the same
    // bits; the three-step rewards moved by at most 2.5e-5 (grid12, of |r| <= 4.7) and 2.9e-6
    // (parking), the initial weights not at all.
    let grid = world("grid12.ron");
    let parking = world("parking.ron");
    let cases: [(&str, &World, NetKind, bool, &str, &str); 4] = [
        (
            "grid12 map-fcn",
            &grid,
            NetKind::MapFcn,
            false,
            "3a058b7512dd6db737fc656cd58d6a01c301897a0c377eb8a6f6f2ccafe61d48",
            "11c90c3618f89d8d1959ad30cf382e8d2d0c94f98179be378e408211587e1dbf",
        ),
        (
            "grid12 map-fcn + failure",
            &grid,
            NetKind::MapFcn,
            true,
            "3a058b7512dd6db737fc656cd58d6a01c301897a0c377eb8a6f6f2ccafe61d48",
            "7e6cefeb8f124db78412c59034772f53c69be816d2212213f86df40eb10530a0",
        ),
        (
            "grid12 state-cnn",
            &grid,
            NetKind::StateCnn,
            false,
            "81f4a3fafb58acb881d0064bf57c8fd669e868fcd161e6f3b4fde6e0114662b1",
            // Since issue 13 the per-state net runs as background plus windows: the same
            // function to f32 rounding (tests/state_cnn.rs), not the same bits. Since its
            // windows became custom ops (src/irl/net/window_ops.rs, batch-norm sums in f64)
            // the three-step reward moved by at most 2.0e-5 (of |r| <= 2.3), the weights not.
            "f15a24d696b2cfb83db6c9c726d15efaf22a11dd8168fde8766f0992aea0025e",
        ),
        (
            "parking map-fcn",
            &parking,
            NetKind::MapFcn,
            false,
            "e2ad0723c49a01ea838b037eebfedc64d5ded912244ef81327965f5c7da50c06",
            "d06bee8e328d99fa5e86773385265c9ffa461f5d6bcee946730b4aed97eb026e",
        ),
    ];
    let mut wrong = Vec::new();
    for (label, w, net, with_failure, want_w, want_r) in cases {
        let (got_w, got_r) =
            fingerprint(
                w,
                net,
                |d| if with_failure { half_of(d) } else { Vec::new() },
            );
        eprintln!("{label}: weights {got_w} reward {got_r}");
        if got_w != want_w || got_r != want_r {
            wrong.push(label);
        }
    }
    assert!(wrong.is_empty(), "changed: {wrong:?}");
}

/// The tabular model's training settings on `w` (its own learning rate, 0.05).
fn tabular_cfg(w: &World) -> TrainConfig {
    TrainConfig::for_world_net(w, NetKind::Tabular)
}

#[test]
fn tabular_defaults_take_its_own_learning_rate_and_leave_the_nets_alone() {
    let w = world("grid12.ron");
    assert_eq!(tabular_cfg(&w).lr, 0.05);
    assert_eq!(tabular_cfg(&w).net, NetKind::Tabular);
    for net in [NetKind::MapFcn, NetKind::StateCnn] {
        let cfg = TrainConfig::for_world_net(&w, net);
        assert_eq!(cfg.lr, TrainConfig::for_world(&w).lr);
        assert_eq!(cfg.lr, 0.01);
    }
    assert_eq!(NetKind::parse("tabular"), Some(NetKind::Tabular));
    assert_eq!(NetKind::Tabular.name(), "tabular");
}

#[test]
fn tabular_one_expert_demo_makes_the_greedy_policy_follow_it_on_grid12() {
    let w = world("grid12.ron");
    let demo = expert(&w);
    let mut t = Trainer::new(&w, tabular_cfg(&w), 3).unwrap();
    // Zero initial reward: the first greedy step is "stay" (lowest action), not the demonstration.
    let before = rollout_greedy(&w.mdp, &t.plan(&w), w.mdp.start, 100);
    assert_ne!(before.states, demo.states);
    let mut nll = Vec::new();
    t.train_round(&w, std::slice::from_ref(&demo), &[], None, |r| {
        nll.push(r.nll)
    })
    .unwrap();
    assert!(
        nll.last().unwrap() < &(0.5 * nll[0]),
        "NLL did not fall: {nll:?}"
    );
    let run = rollout_greedy(&w.mdp, &t.plan(&w), w.mdp.start, 100);
    assert_eq!(
        run.states, demo.states,
        "greedy path differs from the demonstration"
    );
    // The gradient is D_pi - D_D per state: the demonstrated states gained reward over the rest.
    let on: std::collections::HashSet<u32> = demo.states.iter().copied().collect();
    let r = t.reward();
    let mean = |pick: bool| {
        let v: Vec<f64> = (0..w.mdp.n_states as u32)
            .filter(|s| on.contains(s) == pick)
            .map(|s| r[s as usize])
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    assert!(
        mean(true) > mean(false),
        "{} <= {}",
        mean(true),
        mean(false)
    );
}

#[test]
fn tabular_weights_and_state_round_trip_bit_exact() {
    let w = world("grid16.ron");
    let demo = expert(&w);
    let failures = half_of(&demo);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tabular.safetensors");
    let cfg = TrainConfig {
        iters: 20,
        ..tabular_cfg(&w)
    };
    let mut a = Trainer::new(&w, cfg, 5).unwrap();
    a.train_round(&w, std::slice::from_ref(&demo), &failures, None, |_| {})
        .unwrap();
    save_weights(a.net(), &path).unwrap();
    let mut b = Trainer::new(&w, cfg, 6).unwrap();
    assert_ne!(b.reward(), a.reward());
    load_weights(b.net_mut(), &path).unwrap();
    b.restore_state(a.state()).unwrap();
    let bits = |t: &Trainer| t.reward().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&b), bits(&a));
    // Resuming gives the very same next round.
    a.train_round(&w, std::slice::from_ref(&demo), &[], None, |_| {})
        .unwrap();
    b.train_round(&w, std::slice::from_ref(&demo), &[], None, |_| {})
        .unwrap();
    assert_eq!(bits(&b), bits(&a));
    // A tabular file does not fit a net, nor a map of another size.
    let mut net = build_net(NetKind::MapFcn, &w, NetShape::default(), 1).unwrap();
    assert!(load_weights(net.as_mut(), &path).is_err());
    let other = world("grid12.ron");
    let mut small = build_net(NetKind::Tabular, &other, NetShape::default(), 1).unwrap();
    assert!(load_weights(small.as_mut(), &path).is_err());
}

#[test]
fn tabular_theta_f_is_the_dense_one_hot_formula() {
    use hiirl::irl::irlff::theta_f_update;
    use hiirl::irl::soft_vi::SoftPlanner;
    use hiirl::irl::DemoStats;
    let w = world("grid12.ron");
    let n = w.mdp.n_states;
    let demo = expert(&w);
    let failures = half_of(&demo);
    let cfg = TrainConfig {
        iters: 1,
        ..tabular_cfg(&w)
    };
    let mut t = Trainer::new(&w, cfg, 1).unwrap();
    t.train_round(&w, std::slice::from_ref(&demo), &failures, None, |_| {})
        .unwrap();
    // The one step planned on the zero initial reward: redo it with a dense identity phi.
    let mut planner = SoftPlanner::new(&w.mdp, cfg.planner);
    let plan = planner.plan(&w.mdp, &vec![0.0; n]);
    let stats = DemoStats::new(&w.mdp, &cfg.planner, &failures);
    let d_pi_f = planner.visitation(&w.mdp, &plan, &stats.p0);
    let mut phi = vec![0.0; n * n];
    for s in 0..n {
        phi[s * n + s] = 1.0;
    }
    let dense = theta_f_update(&phi, n, &d_pi_f, &stats.counts, cfg.lambda);
    assert_eq!(t.theta_f().len(), n);
    for (s, (a, b)) in t.theta_f().iter().zip(&dense).enumerate() {
        assert!((a - b).abs() <= 1e-12, "state {s}: {a} vs {b}");
    }
    assert!(dense.iter().any(|x| x.abs() > 1e-6), "theta_f is all zero");
    // And the reward is g + theta_f, state by state.
    let g = to_f64(&t.net().forward().unwrap().reward).unwrap();
    for (s, (&r, &gs)) in t.reward().iter().zip(&g).enumerate() {
        assert_eq!(r, gs + t.theta_f()[s], "state {s}");
    }
}

#[test]
fn tabular_training_is_deterministic_and_starts_at_zero() {
    let w = world("grid12.ron");
    let demo = expert(&w);
    let failures = half_of(&demo);
    let run = |seed| {
        let mut t = Trainer::new(&w, tabular_cfg(&w), seed).unwrap();
        assert!(t.reward().iter().all(|&r| r == 0.0));
        t.train_round(&w, std::slice::from_ref(&demo), &failures, None, |_| {})
            .unwrap();
        t.reward().iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    };
    let a = run(1);
    assert_eq!(a, run(1));
    // Zero initial weights: the seed does not enter the tabular model at all.
    assert_eq!(a, run(2));
    assert!(a.iter().any(|&b| f64::from_bits(b) != 0.0));
}

#[test]
fn a_tabular_step_that_overflows_is_rolled_back_and_reported() {
    let w = world("grid12.ron");
    let demo = expert(&w);
    let cfg = TrainConfig {
        lr: 1e308,
        iters: 20,
        ..tabular_cfg(&w)
    };
    let mut t = Trainer::new(&w, cfg, 1).unwrap();
    let err = t
        .train_round(
            &w,
            std::slice::from_ref(&demo),
            &half_of(&demo),
            None,
            |_| {},
        )
        .unwrap_err();
    assert!(matches!(err, TrainError::NonFinite { .. }), "{err}");
    assert!(
        t.reward().iter().all(|r| r.is_finite()),
        "a non-finite value reached the reward"
    );
}
