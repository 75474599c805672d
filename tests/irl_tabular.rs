//! Tabular MaxEnt IRL checked against brute force: visitation, gradients, mass, stability.

use crate::support;
use hiirl::irl::demos::{log_likelihood, DemoStats};
use hiirl::irl::linear::reward_gradient;
use hiirl::irl::soft_vi::{SoftPlan, SoftPlanner, Solver};
use hiirl::irl::{soft_value_iteration, state_visitation, PlannerConfig};
use hiirl::world::{Mdp, Trajectory, N_ACTIONS};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A small random deterministic MDP with one goal.
fn tiny_mdp(n: usize, seed: u64) -> Mdp {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut next = Vec::with_capacity(n * N_ACTIONS);
    for s in 0..n {
        next.push(s as u32); // stay
        for _ in 1..N_ACTIONS {
            next.push(rng.random_range(0..n as u32));
        }
    }
    Mdp::new(next, 0, vec![n as u32 - 1])
}

fn tight(gamma: f64, absorbing: bool) -> PlannerConfig {
    PlannerConfig {
        gamma,
        absorbing_goals: absorbing,
        vi_tol: 1e-13,
        max_sweeps: 100_000,
        svf_tol: 1e-14,
        solver: Solver::Reference,
    }
}

/// `sum over all action sequences` of the discounted visitation, by enumeration.
fn brute_force_svf(
    mdp: &Mdp,
    policy: &[f64],
    cfg: &PlannerConfig,
    p0: &[f64],
    horizon: usize,
) -> Vec<f64> {
    /// What every step of the enumeration shares.
    struct Walk<'a> {
        mdp: &'a Mdp,
        policy: &'a [f64],
        cfg: &'a PlannerConfig,
        horizon: usize,
    }
    impl Walk<'_> {
        fn from(&self, s: usize, t: usize, prob: f64, out: &mut [f64]) {
            out[s] += prob * self.cfg.gamma.powi(t as i32);
            if t + 1 == self.horizon {
                return;
            }
            for a in 0..N_ACTIONS {
                let next = if self.cfg.absorbing_goals && self.mdp.is_goal[s] {
                    s
                } else {
                    self.mdp.step(s as u32, a) as usize
                };
                self.from(next, t + 1, prob * self.policy[s * N_ACTIONS + a], out);
            }
        }
    }
    let walk = Walk {
        mdp,
        policy,
        cfg,
        horizon,
    };
    let mut out = vec![0.0; mdp.n_states];
    for (s, &m) in p0.iter().enumerate() {
        if m != 0.0 {
            walk.from(s, 0, m, &mut out);
        }
    }
    out
}

#[test]
fn svf_equals_brute_force_enumeration() {
    for absorbing in [false, true] {
        let mdp = tiny_mdp(4, 7);
        let cfg = tight(0.9, absorbing);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let reward: Vec<f64> = (0..mdp.n_states)
            .map(|_| rng.random_range(-2.0..2.0))
            .collect();
        let plan = soft_value_iteration(&mdp, &reward, &cfg);
        let p0 = vec![0.5, 0.3, 0.2, 0.0];
        for horizon in [1, 2, 5, 7] {
            let fast = state_visitation(&mdp, &plan.policy, &cfg, &p0, horizon);
            let slow = brute_force_svf(&mdp, &plan.policy, &cfg, &p0, horizon);
            for (a, b) in fast.iter().zip(&slow) {
                assert!(
                    (a - b).abs() < 1e-9,
                    "horizon {horizon}: {fast:?} vs {slow:?}"
                );
            }
        }
    }
}

#[test]
fn visitation_mass_matches_the_horizon() {
    let mdp = tiny_mdp(6, 11);
    for absorbing in [false, true] {
        let cfg = tight(0.95, absorbing);
        let reward = vec![0.3, -1.0, 2.0, 0.0, 0.5, 1.0];
        let plan = soft_value_iteration(&mdp, &reward, &cfg);
        let p0 = vec![0.25, 0.25, 0.0, 0.5, 0.0, 0.0];
        for horizon in [1, 10, 100] {
            let d = state_visitation(&mdp, &plan.policy, &cfg, &p0, horizon);
            let mass: f64 = d.iter().sum();
            let want = (1.0 - cfg.gamma.powi(horizon as i32)) / (1.0 - cfg.gamma);
            assert!(
                (mass - want).abs() < 1e-9,
                "horizon {horizon}: {mass} vs {want}"
            );
        }
    }
}

/// `|V(s) - r(s) - log sum_a exp(gamma V(next(s, a)))|`: how far `plan` is from the soft Bellman
/// equation at `s`.
fn bellman_residual(
    mdp: &Mdp,
    cfg: &PlannerConfig,
    plan: &SoftPlan,
    reward: &[f64],
    s: usize,
) -> f64 {
    let lse: f64 = mdp
        .successors(s as u32)
        .iter()
        .map(|&t| (cfg.gamma * plan.v[t as usize]).exp())
        .sum::<f64>()
        .ln();
    (plan.v[s] - reward[s] - lse).abs()
}

#[test]
fn policy_rows_are_distributions_and_satisfy_the_soft_bellman_equation() {
    let mdp = tiny_mdp(8, 5);
    let cfg = tight(0.9, false);
    let reward: Vec<f64> = (0..8).map(|i| (i as f64 * 0.7).sin()).collect();
    let plan = soft_value_iteration(&mdp, &reward, &cfg);
    assert!(plan.converged);
    for s in 0..reward.len() {
        let p = plan.action_probs(s as u32);
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!(bellman_residual(&mdp, &cfg, &plan, &reward, s) < 1e-10);
    }
}

/// Random valid trajectories of the tiny MDP (some stop short of the goal, like partial demos).
fn random_trajs(mdp: &Mdp, k: usize, seed: u64) -> Vec<Trajectory> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..k)
        .map(|_| {
            let mut t = Trajectory::at(rng.random_range(0..mdp.n_states as u32));
            for _ in 0..rng.random_range(0..6) {
                t.push(mdp, rng.random_range(0..N_ACTIONS));
            }
            t
        })
        .collect()
}

#[test]
fn reward_gradient_matches_finite_differences_of_the_log_likelihood() {
    for absorbing in [false, true] {
        let mdp = tiny_mdp(6, 21);
        let cfg = tight(0.9, absorbing);
        let trajs = random_trajs(&mdp, 5, 4);
        let stats = DemoStats::new(&mdp, &cfg, &trajs);
        let reward = vec![0.2, -0.4, 1.1, 0.0, -0.9, 0.6];
        let mut planner = SoftPlanner::new(&mdp, cfg);
        let plan = planner.plan(&mdp, &reward);
        let grad = reward_gradient(&planner, &mdp, &plan, &stats);
        let ll = |r: &[f64]| {
            log_likelihood(
                &mdp,
                &cfg,
                &soft_value_iteration(&mdp, r, &cfg).policy,
                &trajs,
            )
        };
        let h = 1e-5;
        for s in 0..mdp.n_states {
            let mut up = reward.clone();
            up[s] += h;
            let mut down = reward.clone();
            down[s] -= h;
            let fd = (ll(&up) - ll(&down)) / (2.0 * h);
            assert!(
                (fd - grad[s]).abs() < 1e-6,
                "absorbing {absorbing}, state {s}: fd {fd} vs analytic {}",
                grad[s]
            );
        }
    }
}

#[test]
fn soft_vi_is_stable_for_rewards_of_any_magnitude() {
    let mdp = tiny_mdp(6, 2);
    let cfg = PlannerConfig::default();
    for scale in [1e-8, 1.0, 1e3, 1e6, 1e12] {
        let reward: Vec<f64> = (0..6)
            .map(|i| scale * if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let plan = soft_value_iteration(&mdp, &reward, &cfg);
        assert!(
            plan.v.iter().all(|v| v.is_finite()),
            "scale {scale}: {:?}",
            plan.v
        );
        assert!(
            plan.policy.iter().all(|p| p.is_finite() && *p >= 0.0),
            "scale {scale}"
        );
    }
}

#[test]
fn gauss_seidel_visitation_equals_the_long_forward_pass() {
    for absorbing in [false, true] {
        let mdp = tiny_mdp(9, 13);
        let cfg = tight(0.9, absorbing);
        let reward: Vec<f64> = (0..9).map(|i| (i as f64 * 1.3).cos()).collect();
        let mut planner = SoftPlanner::new(&mdp, cfg);
        let plan = planner.plan(&mdp, &reward);
        // A signed initial mass, as demonstration windows give.
        let p0 = vec![0.6, 0.0, -0.2, 0.4, 0.0, 0.0, -0.3, 0.0, 0.5];
        let solved = planner.visitation(&mdp, &plan, &p0);
        let stepped = state_visitation(&mdp, &plan.policy, &cfg, &p0, 2000);
        for (a, b) in solved.iter().zip(&stepped) {
            assert!(
                (a - b).abs() < 1e-9,
                "absorbing {absorbing}: {solved:?} vs {stepped:?}"
            );
        }
    }
}

#[test]
fn linear_maxent_with_one_hot_features_learns_the_shortest_path_on_grid12() {
    use hiirl::irl::linear::{fit_linear, one_hot_features, LinearOptions};
    use hiirl::irl::rollout::rollout_greedy;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid12.ron");
    let world = hiirl::world::map_file::load_world(&path).unwrap();
    let mdp = &world.mdp;
    let demo = hiirl::world::paths::shortest_path(mdp, mdp.start, &mdp.goals).unwrap();
    assert_eq!(demo.len(), 24);
    let cfg = PlannerConfig::default();
    let fit = fit_linear(
        mdp,
        &cfg,
        &one_hot_features(mdp.n_states),
        &[demo],
        &LinearOptions::default(),
    );
    let ll = &fit.log_likelihood;
    assert!(
        ll[ll.len() - 1] > ll[0],
        "the likelihood did not improve: {} -> {}",
        ll[0],
        ll[ll.len() - 1]
    );
    let run = rollout_greedy(mdp, &fit.plan, mdp.start, 100);
    assert!(
        mdp.is_goal(run.last()),
        "the greedy policy did not reach the goal"
    );
    assert_eq!(run.len(), 24, "the greedy policy took {} steps", run.len());
}

/// Every map under `maps/`, by file name.
fn bundled_maps() -> Vec<String> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps");
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".ron"))
        .collect();
    names.sort();
    names
}

fn policy_gap(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn the_fast_solver_reaches_the_reference_policy_on_every_bundled_map() {
    // Both solved far below the default tolerance, cold and then warm from a nearby reward, as
    // training steps do: policy iteration's linear sweeps must not move the fixed point, so the
    // policies agree to 1e-6.
    let maps = bundled_maps();
    assert!(maps.len() >= 6, "{maps:?}");
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for name in &maps {
        let world = support::bundled(name);
        let mdp = &world.mdp;
        let cfg = PlannerConfig {
            vi_tol: 1e-10,
            solver: Solver::Reference,
            ..PlannerConfig::default()
        };
        let mut reference = SoftPlanner::new(mdp, cfg);
        let mut fast = SoftPlanner::new(mdp, cfg);
        fast.set_solver(Solver::Fast);
        assert_eq!(
            (reference.solver(), fast.solver()),
            (Solver::Reference, Solver::Fast)
        );
        let reward: Vec<f64> = (0..mdp.n_states)
            .map(|_| rng.random_range(-1.0..0.0))
            .collect();
        for step in 0..2 {
            let r: Vec<f64> = reward
                .iter()
                .map(|x| x * (1.0 + 0.05 * step as f64))
                .collect();
            let want = reference.plan(mdp, &r);
            let got = fast.plan(mdp, &r);
            assert!(want.converged && got.converged, "{name} step {step}");
            let gap = policy_gap(&got.policy, &want.policy);
            assert!(gap <= 1e-6, "{name} step {step}: policy off by {gap:e}");
            for row in got.policy.chunks(N_ACTIONS) {
                assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-12, "{name}");
            }
        }
    }
}

#[test]
fn the_fast_solver_passes_the_reference_checks_on_random_mdps() {
    // The soft Bellman equation (to the f32 exponentials' precision) and any reward magnitude.
    for seed in 0..20 {
        let mdp = tiny_mdp(9, seed);
        let cfg = tight(0.9, seed % 2 == 0);
        let reward: Vec<f64> = (0..9)
            .map(|i| (i as f64 * 0.7 + seed as f64).sin())
            .collect();
        let mut fast = SoftPlanner::new(&mdp, cfg);
        fast.set_solver(Solver::Fast);
        let plan = fast.plan(&mdp, &reward);
        assert!(plan.converged, "seed {seed}");
        let want = soft_value_iteration(&mdp, &reward, &cfg);
        assert!(
            policy_gap(&plan.policy, &want.policy) <= 1e-6,
            "seed {seed}"
        );
        for s in 0..reward.len() {
            if cfg.absorbing_goals && mdp.is_goal(s as u32) {
                continue;
            }
            assert!(
                bellman_residual(&mdp, &cfg, &plan, &reward, s) < 1e-6,
                "seed {seed} state {s}"
            );
        }
    }
    let mdp = tiny_mdp(6, 2);
    for scale in [1e-8, 1.0, 1e3, 1e6, 1e12] {
        let reward: Vec<f64> = (0..6)
            .map(|i| scale * if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let mut fast = SoftPlanner::new(&mdp, PlannerConfig::default());
        fast.set_solver(Solver::Fast);
        let plan = fast.plan(&mdp, &reward);
        assert!(plan.v.iter().all(|v| v.is_finite()), "scale {scale}");
        assert!(
            plan.policy.iter().all(|p| p.is_finite() && *p >= 0.0),
            "scale {scale}"
        );
    }
}

/// A reward in [-1, 0) per state from `seed`.
fn random_reward(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| rng.random_range(-1.0..0.0)).collect()
}

#[test]
fn the_fast_visitation_solve_matches_the_reference_on_every_bundled_map() {
    // The same policy and initial mass (the expert's path), both solved far below the default
    // tolerance: the accelerated solve must reach the reference's solution.
    for name in &bundled_maps() {
        let world = support::bundled(name);
        let mdp = &world.mdp;
        let cfg = PlannerConfig {
            vi_tol: 1e-8,
            svf_tol: 1e-13,
            solver: Solver::Reference,
            ..PlannerConfig::default()
        };
        let mut reference = SoftPlanner::new(mdp, cfg);
        let mut fast = SoftPlanner::new(mdp, cfg);
        fast.set_solver(Solver::Fast);
        let reward = random_reward(mdp.n_states, 7);
        let plan = reference.plan(mdp, &reward);
        fast.plan(mdp, &reward);
        let demo = hiirl::world::paths::shortest_path(mdp, mdp.start, &mdp.goals).unwrap();
        let stats = DemoStats::new(mdp, &cfg, [&demo]);
        let want = reference.visitation(mdp, &plan, &stats.p0);
        let got = fast.visitation(mdp, &plan, &stats.p0);
        let scale = want.iter().map(|x| x.abs()).sum::<f64>();
        let gap = policy_gap(&got, &want);
        assert!(gap <= 1e-9 * scale, "{name}: off by {gap:e} of {scale}");
    }
}

#[test]
fn the_fast_solver_needs_a_fraction_of_the_exponential_sweeps_on_parking() {
    // The lever of issue 13: cold and warm (reward changed 1%), its sweeps with exponentials
    // must be at most a quarter of the reference's at the default tolerance.
    let world = support::bundled("parking.ron");
    let mdp = &world.mdp;
    let cfg = PlannerConfig {
        solver: Solver::Reference,
        ..PlannerConfig::default()
    };
    let mut reference = SoftPlanner::new(mdp, cfg);
    let mut fast = SoftPlanner::new(mdp, cfg);
    fast.set_solver(Solver::Fast);
    let reward = random_reward(mdp.n_states, 3);
    for step in 0..2 {
        let k = 1.0 + 0.01 * step as f64;
        let r: Vec<f64> = reward.iter().map(|x| x * k).collect();
        let want = reference.plan(mdp, &r);
        let got = fast.plan(mdp, &r);
        assert!(want.converged && got.converged, "step {step}");
        assert_eq!(reference.backup_sweeps(), want.sweeps, "step {step}");
        assert!(
            4 * fast.backup_sweeps() <= want.sweeps,
            "step {step}: {} sweeps with exponentials against the reference's {}",
            fast.backup_sweeps(),
            want.sweeps
        );
    }
}

#[test]
fn a_fast_planner_resumed_from_its_warm_start_plans_as_the_uninterrupted_one() {
    // Saved sessions resume from the warm start alone: the fast solver keeps no other state.
    let world = support::bundled("grid16.ron");
    let mdp = &world.mdp;
    let cfg = PlannerConfig {
        solver: Solver::Fast,
        ..PlannerConfig::default()
    };
    let mut first = SoftPlanner::new(mdp, cfg);
    assert_eq!(first.solver(), Solver::Fast);
    let reward = random_reward(mdp.n_states, 11);
    first.plan(mdp, &reward);
    let mut resumed = SoftPlanner::new(mdp, cfg);
    resumed.set_warm_start(first.warm_start()).unwrap();
    let r: Vec<f64> = reward.iter().map(|x| x * 1.02).collect();
    assert_eq!(first.plan(mdp, &r), resumed.plan(mdp, &r));
}

#[test]
fn the_fast_solver_stops_at_max_sweeps_with_finite_values() {
    let world = support::bundled("grid32.ron");
    let mdp = &world.mdp;
    for max_sweeps in [1, 2, 3, 7] {
        let cfg = PlannerConfig {
            max_sweeps,
            solver: Solver::Fast,
            ..PlannerConfig::default()
        };
        let mut fast = SoftPlanner::new(mdp, cfg);
        let plan = fast.plan(mdp, &random_reward(mdp.n_states, 5));
        assert!(!plan.converged, "{max_sweeps}");
        assert_eq!(plan.sweeps, max_sweeps);
        assert!(plan.v.iter().all(|v| v.is_finite()), "{max_sweeps}");
        let d = fast.visitation(mdp, &plan, &vec![1.0 / mdp.n_states as f64; mdp.n_states]);
        assert!(d.iter().all(|x| x.is_finite()), "{max_sweeps}");
    }
}
