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
        t.train_round(&w.mdp, std::slice::from_ref(&demo), &[], None, |_| {})
            .unwrap();
        let plan = t.plan(&w.mdp);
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
        t.train_round(&w.mdp, std::slice::from_ref(&demo), &[], None, |_| {})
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
        .train_round(&w.mdp, std::slice::from_ref(&demo), &[], None, |_| {})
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
    for &start in &w.task.train_starts {
        if let Some(mut f) = paths::shortest_path(mdp, start, &[corner]) {
            for _ in 0..6 {
                f.push(mdp, 0);
            }
            failures.push(f);
        }
    }
    let on_demo: std::collections::HashSet<u32> = demo.states.iter().copied().collect();
    let near_start = |s: u32| {
        w.task
            .train_starts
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
        t.train_round(&w.mdp, std::slice::from_ref(&demo), fails, None, |_| {})
            .unwrap();
        let r = t.reward().to_vec();
        let plan = t.plan(&w.mdp);
        let cfg = t.config().planner;
        let mut p0 = vec![0.0; mdp.n_states];
        for &s in &w.task.train_starts {
            p0[s as usize] += 1.0 / w.task.train_starts.len() as f64;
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

/// What the pin test records of one case: the initial weights' SHA-256 (each name, then its
/// f32 values' little-endian bytes, in sorted-name order) and the learned reward after 3 IRLFF
/// steps on the expert's demonstration (with `failures` if given).
struct Pinned {
    weights: String,
    reward: Vec<f64>,
}

/// [`Pinned`] for `net` on `w`; with `perturb`, every initial weight is first moved by one f32
/// ulp up or down (seeded), as a kernel that rounds differently would move its results.
fn pinned(
    w: &World,
    net: NetKind,
    failures: impl Fn(&Trajectory) -> Vec<Trajectory>,
    perturb: Option<u64>,
) -> Pinned {
    use rand::{Rng, SeedableRng};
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
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(perturb.unwrap_or(0));
    for (name, var) in sorted_vars(t.net().varmap()) {
        weights.update(name.as_bytes());
        let values = var
            .as_tensor()
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap();
        for x in &values {
            weights.update(x.to_le_bytes());
        }
        if perturb.is_some() {
            let moved: Vec<f32> = values
                .iter()
                .map(|&x| {
                    let up = rng.random::<bool>();
                    match (x == 0.0, up) {
                        (true, _) => x,
                        (false, true) => f32::from_bits(x.to_bits() + 1),
                        (false, false) => f32::from_bits(x.to_bits() - 1),
                    }
                })
                .collect();
            let dims = var.as_tensor().dims().to_vec();
            var.set(&candle_core::Tensor::from_vec(moved, dims, var.device()).unwrap())
                .unwrap();
        }
    }
    let demo = expert(w);
    let fails = failures(&demo);
    let done = t
        .train_round(&w.mdp, std::slice::from_ref(&demo), &fails, None, |_| {})
        .unwrap();
    assert_eq!(done, 3);
    let weights = weights
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    Pinned {
        weights,
        reward: t.reward().to_vec(),
    }
}

/// The first half of the expert's path: a partial run that stops short of the goal.
fn half_of(demo: &Trajectory) -> Vec<Trajectory> {
    let half = demo.len() / 2;
    vec![Trajectory {
        states: demo.states[..=half].to_vec(),
        actions: demo.actions[..half].to_vec(),
    }]
}

/// The pinned cases: label, world, net, whether the half path is a failure.
fn pin_cases() -> Vec<(&'static str, World, NetKind, bool)> {
    let (grid, parking) = (world("grid12.ron"), world("parking.ron"));
    vec![
        ("grid12 map-fcn", grid.clone(), NetKind::MapFcn, false),
        (
            "grid12 map-fcn + failure",
            grid.clone(),
            NetKind::MapFcn,
            true,
        ),
        ("grid12 state-cnn", grid, NetKind::StateCnn, false),
        ("parking map-fcn", parking, NetKind::MapFcn, false),
    ]
}

/// Where the pinned values live (`HIIRL_REPIN=1` rewrites it, a deliberate act).
const PIN_FILE: &str = "tests/fixtures/pinned_rewards.json";

/// How far a reward may sit from its pinned value, over the case's largest pinned |reward|.
///
/// The reward comes out of candle's gemm and our own fused ops, whose kernels and blocking the
/// CPU chooses at run time (SIMD width, cache sizes), so another CPU sums in another order.
/// A different order moves each result by a few f32 ulps; three Adam steps carry that to at
/// most a few 1e-6 of the largest reward (see `the_reward_pins_hold_when_every_weight_moves_an_ulp`,
/// and the fast form against the reference form in tests/map_fcn.rs). 1e-4 leaves a margin of
/// ten and more, and is still far below what one more or one fewer training step moves (the
/// test checks that too).
const PIN_TOLERANCE: f64 = 2e-4;

/// Largest |got - want| over the largest |want|.
fn relative_gap(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len(), "a different number of states");
    let scale = want
        .iter()
        .fold(0f64, |m, x| m.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    got.iter()
        .zip(want)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / scale
}

fn read_pins() -> serde_json::Value {
    let text = std::fs::read_to_string(PIN_FILE).expect("the pinned rewards file");
    serde_json::from_str(&text).unwrap()
}

fn pinned_reward(pins: &serde_json::Value, label: &str) -> (String, Vec<f64>) {
    let case = &pins["cases"][label];
    let weights = case["weights_sha256"].as_str().unwrap().to_string();
    let reward = case["reward"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    (weights, reward)
}

#[test]
fn initial_weights_and_three_irlff_steps_are_pinned() {
    // The initial weights come from our own seeded ChaCha8 draw (Kaiming-normal in sorted
    // variable-name order) in scalar f64 rounded to f32: pinned exactly. The reward after three
    // IRLFF steps rests on float kernels the CPU picks: pinned to PIN_TOLERANCE, so it holds on
    // every CPU and still catches any change to what the nets compute. docs/results figures
    // depend on both; a change here must be deliberate (`HIIRL_REPIN=1` rewrites the file).
    if std::env::var_os("HIIRL_REPIN").is_some() {
        let mut cases = serde_json::Map::new();
        for (label, w, net, with_failure) in pin_cases() {
            let p = pinned(
                &w,
                net,
                |d| if with_failure { half_of(d) } else { Vec::new() },
                None,
            );
            cases.insert(
                label.into(),
                serde_json::json!({ "weights_sha256": p.weights, "reward": p.reward }),
            );
        }
        let cpu = hiirl::cpu::CpuInfo::detect().to_string();
        let doc = serde_json::json!({ "measured_on": cpu, "cases": cases });
        std::fs::write(PIN_FILE, serde_json::to_string_pretty(&doc).unwrap() + "\n").unwrap();
    }
    let pins = read_pins();
    let mut wrong = Vec::new();
    for (label, w, net, with_failure) in pin_cases() {
        let got = pinned(
            &w,
            net,
            |d| if with_failure { half_of(d) } else { Vec::new() },
            None,
        );
        let (want_w, want_r) = pinned_reward(&pins, label);
        let gap = relative_gap(&got.reward, &want_r);
        let bits = got
            .reward
            .iter()
            .flat_map(|r| r.to_le_bytes())
            .collect::<Vec<u8>>();
        eprintln!(
            "{label}: weights {} reward gap {gap:.2e} (reward bits {})",
            got.weights,
            hiirl::store::sha256_hex(&bits)
        );
        if got.weights != want_w || gap.is_nan() || gap > PIN_TOLERANCE {
            wrong.push(label);
        }
    }
    assert!(wrong.is_empty(), "changed: {wrong:?}");
}

#[test]
fn the_reward_pins_hold_when_every_weight_moves_an_ulp() {
    // Another CPU's kernels round differently; moving every initial weight by one ulp (three
    // seeds) is that kind of change. It must stay inside the pin's tolerance, with a margin,
    // while a real change (a fourth training step) must fall far outside it.
    let pins = read_pins();
    for (label, w, net, with_failure) in pin_cases() {
        let fails = |d: &Trajectory| if with_failure { half_of(d) } else { Vec::new() };
        let (_, want) = pinned_reward(&pins, label);
        let mut worst = 0f64;
        for seed in 1..=3 {
            let got = pinned(&w, net, fails, Some(seed));
            worst = worst.max(relative_gap(&got.reward, &want));
        }
        eprintln!("{label}: an ulp on every weight moves the reward by {worst:.2e}");
        assert!(
            worst <= PIN_TOLERANCE / 4.0,
            "{label}: an ulp moved the reward by {worst:.2e}, near the tolerance {PIN_TOLERANCE:e}"
        );
        let mut cfg = TrainConfig {
            net,
            iters: 4,
            ..TrainConfig::for_world(&w)
        };
        cfg.planner.solver = hiirl::irl::Solver::Reference;
        let mut t = Trainer::new(&w, cfg, 7).unwrap();
        let demo = expert(&w);
        t.train_round(
            &w.mdp,
            std::slice::from_ref(&demo),
            &fails(&demo),
            None,
            |_| {},
        )
        .unwrap();
        let four = relative_gap(t.reward(), &want);
        eprintln!("{label}: a fourth step moves it by {four:.2e}");
        assert!(
            four > 20.0 * PIN_TOLERANCE,
            "{label}: a fourth step moved the reward only {four:.2e}"
        );
    }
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
    let before = rollout_greedy(&w.mdp, &t.plan(&w.mdp), w.mdp.start, 100);
    assert_ne!(before.states, demo.states);
    let mut nll = Vec::new();
    t.train_round(&w.mdp, std::slice::from_ref(&demo), &[], None, |r| {
        nll.push(r.nll)
    })
    .unwrap();
    assert!(
        nll.last().unwrap() < &(0.5 * nll[0]),
        "NLL did not fall: {nll:?}"
    );
    let run = rollout_greedy(&w.mdp, &t.plan(&w.mdp), w.mdp.start, 100);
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
    a.train_round(&w.mdp, std::slice::from_ref(&demo), &failures, None, |_| {})
        .unwrap();
    save_weights(a.net(), &path).unwrap();
    let mut b = Trainer::new(&w, cfg, 6).unwrap();
    assert_ne!(b.reward(), a.reward());
    load_weights(b.net_mut(), &path).unwrap();
    b.restore_state(a.state()).unwrap();
    let bits = |t: &Trainer| t.reward().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&b), bits(&a));
    // Resuming gives the very same next round.
    a.train_round(&w.mdp, std::slice::from_ref(&demo), &[], None, |_| {})
        .unwrap();
    b.train_round(&w.mdp, std::slice::from_ref(&demo), &[], None, |_| {})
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
    t.train_round(&w.mdp, std::slice::from_ref(&demo), &failures, None, |_| {})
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
        t.train_round(&w.mdp, std::slice::from_ref(&demo), &failures, None, |_| {})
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
            &w.mdp,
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
