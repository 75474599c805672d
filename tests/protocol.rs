//! The HI-IRL protocol: subtask dissection, struggle detection, requests, counting, methods.

use crate::support;
use candle_core::Device;
use hiirl::irl::irlff::{TrainConfig, Trainer};
use hiirl::irl::net::tabular::Tabular;
use hiirl::irl::SoftPlan;
use hiirl::teach::driver::Run;
use hiirl::teach::protocol::AnswerError;
use hiirl::teach::{
    Answer, AutoExpert, Giver, Method, Need, Protocol, ProtocolConfig, ProtocolVariant, Teacher,
};
use hiirl::world::{paths, Geometry, Teachable, World, N_ACTIONS};
use std::path::Path;

fn world(name: &str) -> World {
    support::bundled(name)
}

/// A deterministic policy: `choose(s)` with probability one.
fn plan_from(world: &World, choose: impl Fn(u32) -> usize) -> SoftPlan {
    SoftPlan::deterministic(&world.mdp, choose)
}

/// The policy that always stays put.
fn stuck(world: &World) -> SoftPlan {
    plan_from(world, |_| 0)
}

/// The policy that follows a shortest path to the goal (lowest action on ties).
fn expert_plan(world: &World) -> SoftPlan {
    let mdp = &world.mdp;
    let preds = paths::Predecessors::new(mdp);
    let dist = paths::distances_to(mdp, &preds, &mdp.goals);
    plan_from(world, |s| {
        (0..N_ACTIONS)
            .find(|&a| dist[mdp.step(s, a) as usize] + 1 == dist[s as usize])
            .unwrap_or(0)
    })
}

/// Answer with the automated expert until the protocol asks for training.
fn answer_until_train(world: &World, p: &mut Protocol) {
    loop {
        let need = p.need();
        if matches!(need, Need::Train | Need::Done) {
            return;
        }
        let a = AutoExpert.answer(world, &need).expect("the expert answers");
        p.answer(world, a).expect("the expert's answer is accepted");
    }
}

/// Algorithm 1 as the paper writes it (`--protocol paper`): what these tests pin.
fn cfg(rounds: usize) -> ProtocolConfig {
    ProtocolConfig {
        rounds,
        protocol: ProtocolVariant::Paper,
        ..ProtocolConfig::default()
    }
}

#[test]
fn a_stuck_agent_struggles_on_every_subtask_and_asks_for_each_piece() {
    let w = world("grid12.ron");
    let mut p = Protocol::new(&w, Method::HiIrl, cfg(3), 1);
    answer_until_train(&w, &mut p);
    assert_eq!(p.demos().len(), 1);
    assert_eq!(p.demo_steps(), 24);
    assert_eq!(p.subgoals(), &w.task.subgoals[..]);
    p.answer(&w, Answer::Trained(stuck(&w))).unwrap();
    // Step 2: every subtask failed; Step 3: one request per subtask, in order.
    let attempts = p.last_attempts().to_vec();
    assert_eq!(attempts.len(), w.task.subgoals.len() + 1);
    assert!(attempts.iter().all(|a| !a.ok));
    assert_eq!(p.failures().len(), w.task.subgoals.len() + 1);
    let mut froms = Vec::new();
    while let Need::PartialDemo(req) = p.need() {
        // The struggle lasted exactly step_min + step_thr steps.
        let targets = req.to.map_or(w.mdp.goals.clone(), |t| vec![t]);
        let step_min = paths::step_min(&w.mdp, req.from, &targets).unwrap();
        assert_eq!(req.attempt.len() as u32, step_min + p.config().step_thr);
        froms.push((req.from, req.to));
        let a = AutoExpert.answer(&w, &Need::PartialDemo(req)).unwrap();
        p.answer(&w, a).unwrap();
    }
    let start = attempts[0].traj.first();
    let mut want = vec![(start, Some(w.task.subgoals[0]))];
    for i in 0..w.task.subgoals.len() {
        want.push((w.task.subgoals[i], w.task.subgoals.get(i + 1).copied()));
    }
    assert_eq!(froms, want);
    assert_eq!(p.need(), Need::Train);
    // The partial demonstrations are shortest paths, so they add exactly step_min each.
    let added: usize = p.demos()[1..].iter().map(|d| d.traj.len()).sum();
    assert_eq!(p.demo_steps(), 24 + added);
    assert!(p.demos()[1..]
        .iter()
        .all(|d| d.request.is_some() && d.giver == Giver::Expert));
}

#[test]
fn a_capable_agent_asks_for_nothing() {
    let w = world("grid12.ron");
    for method in [Method::HiIrl, Method::Wos] {
        let mut p = Protocol::new(&w, method, cfg(2), 3);
        answer_until_train(&w, &mut p);
        p.answer(&w, Answer::Trained(expert_plan(&w))).unwrap();
        assert!(p.last_attempts().iter().all(|a| a.ok), "{method:?}");
        assert!(p.failures().is_empty());
        assert_eq!(
            p.need(),
            Need::Train,
            "{method:?}: no request, so train again"
        );
        let point = &p.curve()[0];
        assert_eq!(point.demo_steps, 24);
        assert_eq!(point.eval.reached, w.task.test_starts.len());
    }
}

#[test]
fn wos_asks_for_one_full_demonstration_from_the_start_it_failed() {
    let w = world("grid12.ron");
    let mut p = Protocol::new(&w, Method::Wos, cfg(2), 5);
    answer_until_train(&w, &mut p);
    assert!(p.subgoals().is_empty());
    p.answer(&w, Answer::Trained(stuck(&w))).unwrap();
    let Need::PartialDemo(req) = p.need() else {
        panic!("expected a request, got {:?}", p.need())
    };
    assert_eq!(req.to, None, "wos demonstrates the whole task");
    assert!(w.task.train_starts.contains(&req.from));
    let a = AutoExpert.answer(&w, &Need::PartialDemo(req)).unwrap();
    p.answer(&w, a).unwrap();
    assert_eq!(p.need(), Need::Train);
    assert!(w.mdp.is_goal(p.demos()[1].traj.last()));
}

#[test]
fn wr_draws_as_many_subgoals_as_the_map_from_the_first_demonstration() {
    let w = world("grid16.ron");
    let draw = |seed| {
        let mut p = Protocol::new(&w, Method::Wr, cfg(1), seed);
        answer_until_train(&w, &mut p);
        (p.subgoals().to_vec(), p.demos()[0].traj.clone())
    };
    let (a, demo) = draw(1);
    assert_eq!(a.len(), w.task.subgoals.len());
    let positions: Vec<usize> = a
        .iter()
        .map(|s| {
            demo.states
                .iter()
                .position(|t| t == s)
                .expect("drawn from the demonstration")
        })
        .collect();
    assert!(
        positions.windows(2).all(|p| p[0] < p[1]),
        "kept in the demonstration's order"
    );
    assert_eq!(draw(1).0, a, "same seed, same subgoals");
    assert!(
        (2..6).any(|s| draw(s).0 != a),
        "other seeds draw other subgoals"
    );
}

#[test]
fn maxent_adds_a_full_demonstration_per_round_and_never_collects_failures() {
    let w = world("grid12.ron");
    let mut p = Protocol::new(&w, Method::MaxEnt, cfg(3), 2);
    for k in 1..=4 {
        answer_until_train(&w, &mut p);
        assert_eq!(p.demos().len(), k);
        p.answer(&w, Answer::Trained(stuck(&w))).unwrap();
    }
    assert_eq!(p.need(), Need::Done);
    assert!(p.failures().is_empty());
    assert_eq!(p.curve().len(), 4);
    let steps: Vec<usize> = p.curve().iter().map(|c| c.demo_steps).collect();
    assert!(steps.windows(2).all(|s| s[0] < s[1]), "{steps:?}");
    // A stuck policy never reaches the goal: every test task costs the cap.
    let cap = hiirl::teach::eval::eval_cap(&w) as f64;
    assert!(p.curve().iter().all(|c| c.eval.mean_steps == cap));
}

#[test]
fn wrong_answers_are_refused_and_change_nothing() {
    let w = world("grid12.ron");
    let mut p = Protocol::new(&w, Method::HiIrl, cfg(1), 1);
    let err = p.answer(&w, Answer::Trained(stuck(&w))).unwrap_err();
    assert!(matches!(err, AnswerError::Unexpected { .. }), "{err}");
    // A demonstration from the wrong start.
    let other = w.task.train_starts[1];
    let bad = paths::shortest_path(&w.mdp, other, &w.mdp.goals).unwrap();
    let err = p.answer(&w, Answer::Demo(bad, Giver::Person)).unwrap_err();
    assert!(err.to_string().contains("starts at"), "{err}");
    // A demonstration that stops short of the goal.
    let mut short = paths::shortest_path(&w.mdp, w.mdp.start, &w.mdp.goals).unwrap();
    short.actions.pop();
    short.states.pop();
    let err = p
        .answer(&w, Answer::Demo(short, Giver::Person))
        .unwrap_err();
    assert!(err.to_string().contains("not at the goal"), "{err}");
    assert!(p.demos().is_empty());
    assert!(matches!(p.need(), Need::FullDemo { .. }));
}

#[test]
fn a_replay_of_hiirl_on_grid12_reaches_the_oracle() {
    let w = world("grid12.ron");
    let tcfg = hiirl::irl::irlff::TrainConfig {
        iters: 20,
        ..Default::default()
    };
    let mut run = Run::new(&w, Method::HiIrl, cfg(2), tcfg, 1).unwrap();
    run.run(&w, &mut AutoExpert, None, &mut |_| {}).unwrap();
    let s = run.summary(&w);
    assert_eq!(s.curve.len(), 3);
    assert!(s.demo_steps_to_oracle.is_some(), "{s:?}");
    assert!(s.curve[0].0 == 24);
}

#[test]
fn a_map_file_can_override_the_defaults() {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid12.ron"))
            .unwrap();
    let end = text.rfind(')').unwrap();
    let with = format!(
        "{}    settings: (step_thr: Some(9), gamma: Some(0.9), iters: Some(7)),\n)",
        &text[..end]
    );
    let w = hiirl::world::map_file::parse_world(&with, "grid12-settings.ron").unwrap();
    assert_eq!(ProtocolConfig::for_world(&w).step_thr, 9);
    let t = hiirl::irl::irlff::TrainConfig::for_world(&w);
    assert_eq!((t.planner.gamma, t.iters), (0.9, 7));
    let plain = world("grid12.ron");
    assert_eq!(ProtocolConfig::for_world(&plain).step_thr, 4);
    let typo = format!(
        "{}    settings: (step_threshold: Some(9)),\n)",
        &text[..end]
    );
    let err = hiirl::world::map_file::parse_world(&typo, "typo.ron")
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("typo.ron:") && err.contains("step_threshold"),
        "{err}"
    );
}

/// Every (from, targets) an automated teacher is asked for on `w`: full demonstrations from the
/// start and every training and test start, partial ones from the start to each subgoal and from
/// each subgoal to the goal.
fn teaching_needs(w: &World) -> Vec<Need> {
    use hiirl::teach::Request;
    let mdp = &w.mdp;
    let mut starts = vec![mdp.start];
    starts.extend(&w.task.train_starts);
    starts.extend(&w.task.test_starts);
    let mut needs: Vec<Need> = starts.iter().map(|&from| Need::FullDemo { from }).collect();
    let partial = |from, to| {
        Need::PartialDemo(Request {
            from,
            to,
            attempt: hiirl::world::Trajectory::at(from),
            round: 1,
            unsure: None,
        })
    };
    for &g in &w.task.subgoals {
        needs.push(partial(mdp.start, Some(g)));
        needs.push(partial(g, None));
    }
    needs
}

/// The demonstration a teacher gives for `need`, and the targets it must end at.
fn demo_for(w: &World, t: &mut dyn Teacher, need: &Need) -> (hiirl::world::Trajectory, Vec<u32>) {
    let targets = match need {
        Need::FullDemo { .. } => w.mdp.goals.clone(),
        Need::PartialDemo(r) => {
            r.to.map_or_else(|| w.mdp.goals.clone(), |s| w.mdp.region(s))
        }
        other => panic!("not a demonstration: {other:?}"),
    };
    match t.answer(w, need) {
        Some(Answer::Demo(d, Giver::Expert)) => (d, targets),
        other => panic!("{need:?}: {other:?}"),
    }
}

const MAPS: [&str; 6] = [
    "grid12.ron",
    "grid16.ron",
    "grid32.ron",
    "parking.ron",
    "terrain16.ron",
    "terrain32.ron",
];

#[test]
fn imperfect_demonstrations_are_valid_and_end_at_their_targets_on_every_map() {
    use hiirl::teach::imperfect::walk_cap;
    use hiirl::teach::TeacherKind;
    let kinds = [
        TeacherKind::Noisy { eps: 0.3 },
        TeacherKind::Noisy { eps: 1.0 },
        TeacherKind::Boltzmann { beta: 0.5 },
        TeacherKind::Boltzmann { beta: 3.0 },
    ];
    for name in MAPS {
        let w = world(name);
        let needs = teaching_needs(&w);
        for kind in kinds {
            let mut left = 0;
            for seed in 0..2 {
                let mut t = kind.build(seed);
                for need in &needs {
                    let (d, targets) = demo_for(&w, &mut t, need);
                    let (e, _) = demo_for(&w, &mut AutoExpert, need);
                    let tag = format!("{name} {kind} seed {seed} {need:?}");
                    assert!(d.is_consistent(&w.mdp), "{tag}: not an MDP path");
                    assert_eq!(d.first(), e.first(), "{tag}");
                    assert!(targets.contains(&d.last()), "{tag}: ends off target");
                    assert!(
                        d.states[..d.len()].iter().all(|s| !targets.contains(s)),
                        "{tag}: passes its target before the end"
                    );
                    assert!(
                        d.states[..d.len()].iter().all(|&s| !w.mdp.is_goal(s)),
                        "{tag}: passes a goal before the end"
                    );
                    assert!(
                        w.mdp.path_cost(&d.states) >= w.mdp.path_cost(&e.states),
                        "{tag}: cheaper than the expert"
                    );
                    assert!(
                        d.len() <= 2 * walk_cap(e.len()) + e.len(),
                        "{tag}: too long"
                    );
                    left += usize::from(d != e);
                }
                match t.answer(&w, &Need::Subgoals) {
                    Some(Answer::Subgoals(g)) => assert_eq!(g, w.task.subgoals, "{name} {kind}"),
                    other => panic!("{name} {kind}: subgoals answered with {other:?}"),
                }
            }
            assert!(left > 0, "{name} {kind}: never left the expert's path");
        }
    }
}

#[test]
fn eps_zero_and_a_huge_beta_are_the_expert() {
    use hiirl::teach::TeacherKind;
    for name in MAPS {
        let w = world(name);
        for kind in [
            TeacherKind::Expert,
            TeacherKind::Noisy { eps: 0.0 },
            TeacherKind::Boltzmann { beta: 1e9 },
        ] {
            let mut t = kind.build(7);
            for need in teaching_needs(&w) {
                assert_eq!(
                    demo_for(&w, &mut t, &need),
                    demo_for(&w, &mut AutoExpert, &need),
                    "{name} {kind} {need:?}"
                );
            }
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_imperfect_demonstrations() {
    use hiirl::teach::TeacherKind;
    let w = world("grid16.ron");
    let needs = teaching_needs(&w);
    for kind in [
        TeacherKind::Noisy { eps: 0.5 },
        TeacherKind::Boltzmann { beta: 1.0 },
    ] {
        let demos = |seed| {
            let mut t = kind.build(seed);
            needs
                .iter()
                .map(|n| demo_for(&w, &mut t, n).0)
                .collect::<Vec<_>>()
        };
        assert_eq!(demos(3), demos(3), "{kind}");
        assert_ne!(demos(3), demos(4), "{kind}: the seed changed nothing");
    }
}

#[test]
fn a_noisy_teacher_drives_a_tabular_hiirl_run_to_its_end() {
    use hiirl::irl::irlff::TrainConfig;
    use hiirl::irl::net::NetKind;
    use hiirl::teach::TeacherKind;
    let w = world("grid12.ron");
    let tcfg = TrainConfig {
        iters: 20,
        ..TrainConfig::for_world_net(&w, NetKind::Tabular)
    };
    let mut teacher = TeacherKind::parse("noisy:0.3").unwrap().build(1);
    let mut run = Run::new(&w, Method::HiIrl, cfg(3), tcfg, 1).unwrap();
    run.run(&w, &mut teacher, None, &mut |_| {}).unwrap();
    let s = run.summary(&w);
    assert_eq!(s.curve.len(), 4, "{s:?}");
    // The first, noisy, demonstration is at least the expert's 24 steps.
    assert!(s.curve[0].0 >= 24, "{s:?}");
}

#[test]
fn on_a_unit_cost_map_costs_equal_steps() {
    let w = world("grid12.ron");
    let eval = hiirl::teach::eval::oracle_cost(&w);
    let steps: Vec<f64> = hiirl::teach::eval::oracle_steps(&w)
        .into_iter()
        .map(|s| s as f64)
        .collect();
    assert_eq!(eval, steps);
    assert_eq!(
        hiirl::teach::eval::eval_cost_cap(&w),
        hiirl::teach::eval::eval_cap(&w) as f64
    );
    let tcfg = hiirl::irl::irlff::TrainConfig::for_world_net(&w, hiirl::irl::net::NetKind::Tabular);
    let mut run = Run::new(&w, Method::HiIrl, cfg(3), tcfg, 2).unwrap();
    run.run(&w, &mut AutoExpert, None, &mut |_| {}).unwrap();
    for p in run.protocol.curve() {
        let steps: Vec<f64> = p.eval.steps.iter().map(|&s| s as f64).collect();
        assert_eq!(p.eval.costs, steps, "round {}", p.round);
        assert_eq!(p.eval.mean_cost, p.eval.mean_steps, "round {}", p.round);
    }
    let s = run.summary(&w);
    assert_eq!(s.oracle_cost, s.oracle_steps);
    assert_eq!(s.cost_curve, s.curve);
    let by_steps = s
        .curve
        .iter()
        .find(|(_, t)| *t <= s.oracle_steps * 1.05)
        .map(|(d, _)| *d);
    assert_eq!(s.demo_steps_to_oracle, by_steps);
    // The policy that stays put costs the cap from every start.
    let mut p = Protocol::new(&w, Method::HiIrl, cfg(1), 1);
    answer_until_train(&w, &mut p);
    p.answer(&w, Answer::Trained(stuck(&w))).unwrap();
    let e = &p.curve()[0].eval;
    assert_eq!(e.mean_cost, hiirl::teach::eval::eval_cost_cap(&w));
    assert_eq!(e.reached, 0);
}

/// An evaluation saved before costs existed reads its steps as its costs.
#[test]
fn an_evaluation_without_costs_reads_its_steps_as_costs() {
    let e: hiirl::teach::eval::Evaluation =
        serde_json::from_str(r#"{"mean_steps": 5.5, "steps": [5, 6], "reached": 2}"#).unwrap();
    assert_eq!(e.costs, vec![5.0, 6.0]);
    assert_eq!(e.mean_cost, 5.5);
    // Sessions are RON: an old one reads the same, and a new one keeps its costs.
    let old: hiirl::teach::eval::Evaluation =
        ron::from_str("(mean_steps: 5.5, steps: [5, 6], reached: 2)").unwrap();
    assert_eq!(old, e);
    let new = hiirl::teach::eval::Evaluation {
        costs: vec![9.0, 20.0],
        mean_cost: 14.5,
        ..e
    };
    let back: hiirl::teach::eval::Evaluation =
        ron::from_str(&ron::to_string(&new).unwrap()).unwrap();
    assert_eq!(back, new);
}

/// The policy that follows a fewest-steps path (lowest action on ties), blind to the costs.
fn fewest_steps_plan(world: &World, targets: &[u32]) -> SoftPlan {
    let mdp = &world.mdp;
    let preds = paths::Predecessors::new(mdp);
    let dist = paths::distances_to(mdp, &preds, targets);
    plan_from(world, |s| {
        (0..N_ACTIONS)
            .find(|&a| dist[mdp.step(s, a) as usize] + 1 == dist[s as usize])
            .unwrap_or(0)
    })
}

#[test]
fn on_terrain_an_attempt_within_its_step_budget_struggles_on_cost() {
    let w = world("terrain16.ron");
    let j = w.task.subgoals[0];
    // Fewest steps to the wall gap J (through mud and river), then the serpentine to the goal.
    let to_j = fewest_steps_plan(&w, &[j]);
    let to_goal = expert_plan(&w);
    let dist_j = {
        let preds = paths::Predecessors::new(&w.mdp);
        paths::distances_to(&w.mdp, &preds, &[j])
    };
    let mixed = plan_from(&w, |s| {
        // Above the belt row 10 (cells J can reach without passing it) head for J.
        let (r, _) = match &w.layout {
            hiirl::world::Geometry::Grid(g) => g.cell_of(s),
            _ => unreachable!(),
        };
        if r < 10 && dist_j[s as usize] != paths::UNREACHED {
            to_j.greedy_action(s)
        } else {
            to_goal.greedy_action(s)
        }
    });
    let attempts = |cost_thr: f64| {
        let pcfg = ProtocolConfig {
            rounds: 1,
            attempts: 20,
            cost_thr,
            ..ProtocolConfig::for_world(&w)
        };
        let mut p = Protocol::new(&w, Method::HiIrl, pcfg, 3);
        answer_until_train(&w, &mut p);
        p.answer(&w, Answer::Trained(mixed.clone())).unwrap();
        p.last_attempts().to_vec()
    };
    let runs = attempts(3.0);
    let mut by_cost = 0;
    for hiirl::teach::Attempt { traj: run, ok } in &runs {
        let from = run.states[0];
        let reached = run.last() == j || w.mdp.is_goal(run.last());
        assert!(reached, "the blind policy reaches every subtask's end");
        let targets = if run.last() == j {
            vec![j]
        } else {
            w.mdp.goals.clone()
        };
        let expert = paths::shortest_path(&w.mdp, from, &targets).unwrap();
        assert!(run.len() <= expert.len() + 4, "within the step budget");
        let excess = w.mdp.path_cost(&run.states) - w.mdp.path_cost(&expert.states);
        assert_eq!(*ok, excess <= 3.0, "from {from}: excess cost {excess}");
        by_cost += usize::from(!*ok);
    }
    assert!(by_cost > 0, "some attempt struggled on cost alone");
    // With a cost threshold too large to matter, the same attempts all pass.
    assert!(attempts(1e6).iter().all(|a| a.ok));
}

#[test]
fn tabular_maxent_on_terrain16_needs_teaching_after_the_first_demonstration() {
    let w = world("terrain16.ron");
    let tcfg = hiirl::irl::irlff::TrainConfig::for_world_net(&w, hiirl::irl::net::NetKind::Tabular);
    let mut run = Run::new(&w, Method::MaxEnt, cfg(1), tcfg, 0).unwrap();
    run.run(&w, &mut AutoExpert, Some(1), &mut |_| {}).unwrap();
    let first = &run.protocol.curve()[0];
    assert_eq!(first.demo_steps, 45, "one demonstration from the start");
    let oracle = hiirl::teach::eval::oracle_cost_mean(&w);
    let ratio = first.eval.mean_cost / oracle;
    eprintln!(
        "terrain16 tabular maxent: first-demonstration test cost {:.2} / oracle {oracle:.2} = {ratio:.3}; costs {:?}",
        first.eval.mean_cost, first.eval.costs
    );
    assert!(ratio >= 1.2, "first-demonstration cost ratio {ratio}");
}

/// The costs are hidden from the learners: on the same demonstrations and failures, a world
/// whose costs are all 1 gives every net the same reward and plan as the terrain world.
#[test]
fn the_learners_never_see_the_costs() {
    use hiirl::irl::irlff::{TrainConfig, Trainer};
    use hiirl::irl::net::NetKind;
    let w = world("terrain16.ron");
    let mut blind = w.clone();
    blind.mdp.cost = vec![1.0; blind.mdp.n_states];
    assert_ne!(blind.mdp.cost, w.mdp.cost);
    let demo = paths::shortest_path(&w.mdp, w.mdp.start, &w.mdp.goals).unwrap();
    let failure = {
        let mut t = hiirl::world::Trajectory::at(w.task.train_starts[1]);
        for _ in 0..6 {
            t.push(&w.mdp, 2);
        }
        t
    };
    for net in [NetKind::Tabular, NetKind::MapFcn] {
        let cfg = TrainConfig {
            iters: 5,
            ..TrainConfig::for_world_net(&w, net)
        };
        let plans: Vec<SoftPlan> = [&w, &blind]
            .into_iter()
            .map(|world| {
                let mut t = Trainer::new(world, cfg, 4).unwrap();
                t.train_round(
                    &world.mdp,
                    std::slice::from_ref(&demo),
                    std::slice::from_ref(&failure),
                    None,
                    |_| {},
                )
                .unwrap();
                t.plan(&world.mdp)
            })
            .collect();
        assert_eq!(plans[0].policy, plans[1].policy, "{net:?}");
        assert_eq!(plans[0].v, plans[1].v, "{net:?}");
    }
}

/// On terrain16 with the tabular reward, HI-IRL given the expert's first demonstration and the
/// map's subgoal asks for help within three rounds, whatever the seed; and judged in steps the
/// first policy would already look optimal, which is why the oracle is judged on cost.
#[test]
fn tabular_hiirl_on_terrain16_asks_within_three_rounds() {
    let w = world("terrain16.ron");
    let tcfg = hiirl::irl::irlff::TrainConfig::for_world_net(&w, hiirl::irl::net::NetKind::Tabular);
    for seed in 0..3 {
        let mut run = Run::new(&w, Method::HiIrl, cfg(3), tcfg, seed).unwrap();
        run.run(&w, &mut AutoExpert, None, &mut |_| {}).unwrap();
        let s = run.summary(&w);
        assert!(s.requests >= 1, "seed {seed}: {s:?}");
        let (_, steps) = s.curve[0];
        let (_, cost) = s.cost_curve[0];
        assert!(steps <= s.oracle_steps * 1.05, "seed {seed}: steps {steps}");
        assert!(cost > s.oracle_cost * 1.05, "seed {seed}: cost {cost}");
    }
}

/// `--attempt-starts all`: a round's attempts start from every training start, in the map's
/// order; the default draws one at random (so the paper's runs are unchanged).
#[test]
fn attempts_from_all_training_starts_try_each_one_every_round() {
    use hiirl::teach::AttemptStarts;
    let w = world("terrain16.ron");
    let tcfg = hiirl::irl::irlff::TrainConfig::for_world_net(&w, hiirl::irl::net::NetKind::Tabular);
    let mut pcfg = cfg(1);
    pcfg.attempt_starts = AttemptStarts::All;
    let mut run = Run::new(&w, Method::HiIrl, pcfg, tcfg, 0).unwrap();
    // Train round 0; its attempts follow at once.
    run.run(&w, &mut AutoExpert, Some(1), &mut |_| {}).unwrap();
    let firsts: std::collections::BTreeSet<_> = run
        .protocol
        .last_attempts()
        .iter()
        .map(|a| a.traj.states[0])
        .collect();
    for s in &w.task.train_starts {
        assert!(firsts.contains(s), "no attempt from {}", w.state_label(*s));
    }
    let mut drawn = Run::new(&w, Method::HiIrl, cfg(1), tcfg, 0).unwrap();
    drawn
        .run(&w, &mut AutoExpert, Some(1), &mut |_| {})
        .unwrap();
    let drawn_firsts: std::collections::BTreeSet<_> = drawn
        .protocol
        .last_attempts()
        .iter()
        .map(|a| a.traj.states[0])
        .collect();
    assert!(drawn_firsts.len() < w.task.train_starts.len());
}

/// A 3x5 room whose subgoal (2, 3) lies beside the lowest-action shortest path from S to G (down
/// first, then right along row 3), with the given `subgoal_tolerance`.
fn room_with_tolerance(tolerance: u32) -> World {
    let rows = ["#######", "#S....#", "#.....#", "#....G#", "#######"];
    let cells: Vec<String> = rows.iter().map(|r| format!("{r:?}")).collect();
    let text = format!(
        "(version: 1, name: \"room\", world: Grid(cells: [{}]), subgoals: [Cell(2, 3)], \
         test_starts: [Cell(1, 5)], train_starts: [], \
         settings: (subgoal_tolerance: Some({tolerance})))",
        cells.join(", ")
    );
    hiirl::world::map_file::parse_world(&text, "room.ron").expect("the room loads")
}

#[test]
fn an_agent_passing_beside_a_subgoal_reaches_it_within_the_maps_tolerance() {
    for (tolerance, asks) in [(0, true), (1, false)] {
        let w = room_with_tolerance(tolerance);
        let mut p = Protocol::new(&w, Method::HiIrl, cfg(2), 1);
        answer_until_train(&w, &mut p);
        let plan = fewest_steps_plan(&w, &w.mdp.goals);
        p.answer(&w, Answer::Trained(plan)).unwrap();
        let attempts = p.last_attempts().to_vec();
        let first = &attempts[0].traj;
        assert!(
            !first.states.contains(&w.task.subgoals[0]),
            "the path passes beside the subgoal"
        );
        assert_eq!(
            matches!(p.need(), Need::PartialDemo(_)),
            asks,
            "tolerance {tolerance}: {attempts:?}"
        );
        if !asks {
            // Reached one cell short of the subgoal, the next subtask starts there.
            let grid = match &w.layout {
                hiirl::world::Geometry::Grid(g) => g,
                _ => unreachable!(),
            };
            assert_eq!(grid.cell_of(first.last()), (3, 2));
            assert_eq!(attempts[1].traj.first(), first.last());
            assert!(attempts.iter().all(|a| a.ok));
        }
    }
}

/// `grid12` with one star off every near-optimal route from the start: the state that the
/// longest detour passes through.
fn grid12_with_an_off_route_star() -> World {
    let mut w = world("grid12.ron");
    let mdp = &w.mdp;
    let preds = paths::Predecessors::new(mdp);
    let to_goal = paths::distances_to(mdp, &preds, &mdp.goals);
    let from = paths::distances_from(mdp, mdp.start);
    let far = (0..mdp.n_states as u32)
        .max_by_key(|&s| from[s as usize] + to_goal[s as usize])
        .unwrap();
    assert!(from[far as usize] + to_goal[far as usize] > to_goal[mdp.start as usize] + 4);
    w.task.subgoals = vec![far];
    w
}

fn with(variant: ProtocolVariant) -> ProtocolConfig {
    ProtocolConfig {
        protocol: variant,
        ..cfg(3)
    }
}

#[test]
fn an_off_route_star_asks_under_the_paper_but_not_in_a_per_start_chain() {
    let w = grid12_with_an_off_route_star();
    for (variant, asks) in [
        (ProtocolVariant::Paper, true),
        (ProtocolVariant::PerStart, false),
        (ProtocolVariant::WholeFirst, false),
        (ProtocolVariant::Robust, false),
    ] {
        let mut p = Protocol::new(&w, Method::HiIrl, with(variant), 1);
        answer_until_train(&w, &mut p);
        p.answer(&w, Answer::Trained(expert_plan(&w))).unwrap();
        assert_eq!(
            matches!(p.need(), Need::PartialDemo(_)),
            asks,
            "{variant:?}: {:?}",
            p.last_attempts()
        );
        assert!(p.last_attempts().last().unwrap().ok || asks);
    }
    // The per-start chain tries only the goal; the paper's the star first.
    let mut p = Protocol::new(&w, Method::HiIrl, with(ProtocolVariant::PerStart), 1);
    answer_until_train(&w, &mut p);
    p.answer(&w, Answer::Trained(expert_plan(&w))).unwrap();
    assert_eq!(p.last_targets(), &[None]);
}

#[test]
fn whole_task_first_asks_once_at_the_first_failed_subtask() {
    let w = world("grid12.ron");
    let mut p = Protocol::new(&w, Method::HiIrl, with(ProtocolVariant::Fitted), 1);
    answer_until_train(&w, &mut p);
    p.answer(&w, Answer::Trained(stuck(&w))).unwrap();
    // The paper asks for every piece; the whole task first asks for the first piece only.
    let Need::PartialDemo(r) = p.need() else {
        panic!("a stuck agent struggles")
    };
    assert_eq!((r.from, r.to), (w.mdp.start, Some(w.task.subgoals[0])));
    assert_eq!(p.failures().len(), 1);
    let a = AutoExpert.answer(&w, &p.need()).unwrap();
    p.answer(&w, a).unwrap();
    assert_eq!(p.need(), Need::Train, "one request only");
    // An agent that reaches the goal within the whole-task budget is no struggle at all.
    let mut q = Protocol::new(&w, Method::HiIrl, with(ProtocolVariant::WholeFirst), 1);
    answer_until_train(&w, &mut q);
    q.answer(&w, Answer::Trained(expert_plan(&w))).unwrap();
    assert_eq!(q.last_attempts().len(), 1);
    assert_eq!(q.last_targets(), &[None]);
    assert!(q.failures().is_empty());
}

#[test]
fn a_save_without_a_protocol_is_the_papers_and_new_runs_are_robust() {
    assert_eq!(ProtocolConfig::default().protocol, ProtocolVariant::Robust);
    let paper = ProtocolConfig {
        protocol: ProtocolVariant::Paper,
        ..ProtocolConfig::default()
    };
    let text = ron::to_string(&paper).unwrap();
    assert!(!text.contains("protocol"), "{text}");
    let back: ProtocolConfig = ron::from_str(&text).unwrap();
    assert_eq!(back.protocol, ProtocolVariant::Paper);
    let robust = ron::to_string(&ProtocolConfig::default()).unwrap();
    assert!(robust.contains("protocol:Robust"), "{robust}");
    let ps = ron::to_string(&with(ProtocolVariant::PerStart)).unwrap();
    assert_eq!(
        ron::from_str::<ProtocolConfig>(&ps).unwrap().protocol,
        ProtocolVariant::PerStart
    );
    let back: ProtocolConfig = ron::from_str(&robust).unwrap();
    assert_eq!(back.protocol, ProtocolVariant::Robust);
}

#[test]
fn simulated_imperfect_stars_come_from_the_first_demonstration() {
    use hiirl::teach::SubgoalSource;
    let w = world("grid16.ron");
    let run = |source, seed| {
        let c = ProtocolConfig {
            subgoals: source,
            ..cfg(2)
        };
        let mut p = Protocol::new(&w, Method::HiIrl, c, seed);
        answer_until_train(&w, &mut p);
        p
    };
    let p = run(SubgoalSource::Every(6), 1);
    let demo = &p.demos()[0].traj.states;
    let want: Vec<u32> = (1..demo.len() - 1)
        .filter(|i| i % 6 == 0)
        .map(|i| demo[i])
        .collect();
    assert!(!want.is_empty());
    assert_eq!(p.subgoals(), &want[..]);
    let j = run(SubgoalSource::Jitter(2), 1);
    assert_eq!(j.subgoals(), run(SubgoalSource::Jitter(2), 1).subgoals());
    let Geometry::Grid(g) = &w.layout else {
        panic!()
    };
    assert_eq!(j.subgoals().len(), w.task.subgoals.len());
    for (&s, &star) in j.subgoals().iter().zip(&w.task.subgoals) {
        assert!(
            !demo.contains(&s),
            "a jittered star is off the demonstration"
        );
        let ((r, c), (sr, sc)) = (g.cell_of(s), g.cell_of(star));
        assert!(r.abs_diff(sr) + c.abs_diff(sc) <= 2);
    }
    assert_eq!(
        SubgoalSource::parse("every:6").unwrap(),
        SubgoalSource::Every(6)
    );
    assert_eq!(SubgoalSource::Jitter(3).name(), "jitter:3");
    assert!(SubgoalSource::parse("every:0").is_err());
}

#[test]
fn a_robust_round_without_new_demonstrations_keeps_the_reward_as_it_was() {
    use hiirl::irl::irlff::TrainConfig;
    use hiirl::irl::net::NetKind;
    let w = world("grid16.ron");
    let tcfg = TrainConfig {
        iters: 5,
        ..TrainConfig::for_world_net(&w, NetKind::Tabular)
    };
    let pcfg = ProtocolConfig {
        rounds: 6,
        ..with(ProtocolVariant::Robust)
    };
    let mut run = Run::new(&w, Method::HiIrl, pcfg, tcfg, 2).unwrap();
    let (mut steady, mut trained) = (0, 0);
    while run.protocol.need() != Need::Done {
        if run.protocol.need() == Need::Train {
            let before = run.trainer.reward().to_vec();
            let quiet = run.protocol.steady_round();
            run.train(&w, &mut |_| {}).unwrap();
            if quiet {
                steady += 1;
                assert_eq!(
                    run.trainer.reward(),
                    &before[..],
                    "a steady round kept the reward"
                );
            } else {
                trained += 1;
                assert_ne!(
                    run.trainer.reward(),
                    &before[..],
                    "a round with news trains"
                );
            }
        } else {
            let a = AutoExpert.answer(&w, &run.protocol.need()).unwrap();
            run.protocol.answer(&w, a).unwrap();
        }
    }
    assert!(
        steady > 0 && trained > 0,
        "steady {steady}, trained {trained}"
    );
    for pair in run.protocol.curve().windows(2) {
        if pair[0].demo_steps == pair[1].demo_steps {
            assert_eq!(pair[0].eval.mean_cost, pair[1].eval.mean_cost);
        }
    }
}

/// `--ask ambiguous` adds requests only where every attempt passed, at most
/// `AMBIGUITY_REQUESTS` of them, never from a test start or a goal, each marked unsure; the
/// default asks none of them.
#[test]
fn asking_where_ambiguous_is_bounded_and_never_from_a_test_start() {
    use hiirl::irl::{irlff::TrainConfig, net::NetKind, optimal::Act};
    use hiirl::teach::{Ask, AMBIGUITY_REQUESTS};
    use hiirl::world::generate::{generate, Family};
    let mut asked_any = false;
    for seed in [13, 17, 21] {
        let text = generate(Family::Open, seed, 16, 16).unwrap();
        let world = hiirl::world::map_file::parse_world(&text, "open").unwrap();
        for ask in [Ask::Struggles, Ask::Ambiguous] {
            let pcfg = ProtocolConfig {
                ask,
                ..ProtocolConfig::for_world(&world)
            };
            let tcfg = TrainConfig {
                act: Act::Optimal,
                ..TrainConfig::for_world_net(&world, NetKind::Linear)
            };
            let mut run = Run::new(&world, Method::HiIrl, pcfg, tcfg, 1).unwrap();
            run.run(&world, &mut AutoExpert, None, &mut |_| {}).unwrap();
            let unsure: Vec<_> = (run.protocol.demos().iter())
                .filter_map(|d| d.request.as_ref().filter(|r| r.unsure.is_some()))
                .collect();
            if ask == Ask::Struggles {
                assert!(unsure.is_empty());
                continue;
            }
            assert!(
                unsure.len() <= AMBIGUITY_REQUESTS,
                "{} requests",
                unsure.len()
            );
            for r in &unsure {
                assert!(!world.task.test_starts.contains(&r.from));
                assert!(!world.mdp.is_goal[r.from as usize]);
                // The piece ends where the plausible routes meet again (never a goal, never
                // where it starts), or at the goal when they part to the end.
                assert!(r
                    .to
                    .is_none_or(|t| t != r.from && !world.mdp.is_goal[t as usize]));
            }
            asked_any |= !unsure.is_empty();
        }
    }
    assert!(
        asked_any,
        "open worlds 13, 17 and 21 are ambiguous somewhere"
    );
}

/// Under `robust`, after a round that trained on a new answer, every start whose whole task
/// passed before is attempted again, and a failure there becomes a request: a round that
/// made the agent worse where it could do is asked about, not left standing (`paper` does
/// not re-check: Algorithm 1 as written).
#[test]
fn after_a_new_answer_a_start_passed_before_is_attempted_again() {
    let w = world("grid16.ron");
    assert!(!ProtocolVariant::Paper.recheck_passed());
    let mut rechecked = 0;
    for seed in 1..=20 {
        let mut p = Protocol::new(&w, Method::HiIrl, with(ProtocolVariant::Robust), seed);
        answer_until_train(&w, &mut p);
        p.answer(&w, Answer::Trained(expert_plan(&w))).unwrap();
        let passed: Vec<u32> = p.last_attempts().iter().map(|a| a.traj.first()).collect();
        assert!(p.last_attempts().iter().all(|a| a.ok));
        // A demonstration nobody asked for: the next round trains on something new.
        assert!(p.takes_extra_demo());
        let from = w.task.train_starts[w.task.train_starts.len() - 1];
        let demo = paths::shortest_path(&w.mdp, from, &w.mdp.goals).unwrap();
        p.answer(&w, Answer::ExtraDemo(demo, hiirl::teach::Giver::Expert))
            .unwrap();
        answer_until_train(&w, &mut p);
        p.answer(&w, Answer::Trained(stuck(&w))).unwrap();
        let tried: Vec<u32> = p.last_attempts().iter().map(|a| a.traj.first()).collect();
        let drawn = tried[0];
        for s in passed.iter().filter(|&&s| s != drawn) {
            assert!(
                tried.contains(s),
                "seed {seed}: {s} passed before, not tried again"
            );
            assert!(
                !p.last_attempts().iter().any(|a| a.ok),
                "the stuck agent passes nothing"
            );
            let Need::PartialDemo(_) = p.need() else {
                panic!("seed {seed}: the failures are asked about")
            };
            rechecked += 1;
        }
    }
    assert!(rechecked > 0, "some seed drew another start in round 2");
}

/// With `--ask ambiguous`, after a round that trained on a new answer, whose attempts all pass
/// but from whose plan some state's greedy route no longer reaches the goal (it did the round
/// before), the agent attempts from that state (not a test start) and asks about it like any
/// struggle; stuck there already, or `--ask struggles`, it does not.
#[test]
fn an_agent_newly_stuck_off_its_attempts_attempts_from_there() {
    use hiirl::teach::Ask;
    let w = world("grid12.ron");
    let mdp = &w.mdp;
    let expert = expert_plan(&w);
    // A state no expert route passes through, off the test starts, the training starts and
    // the goal: the agent stays there and nowhere else.
    let through: Vec<u32> = (0..mdp.n_states as u32)
        .flat_map(|s| {
            hiirl::irl::rollout::rollout_greedy(mdp, &expert, s, 200).states[1..].to_vec()
        })
        .collect();
    let pocket = (0..mdp.n_states as u32)
        .find(|s| {
            !through.contains(s)
                && !mdp.is_goal[*s as usize]
                && !w.task.test_starts.contains(s)
                && !w.task.train_starts.contains(s)
                && *s != mdp.start
        })
        .expect("a leaf of the expert's routes");
    let plan = {
        let mut p = expert.clone();
        let row = pocket as usize * N_ACTIONS;
        p.policy[row..row + N_ACTIONS].copy_from_slice(&[1.0, 0.0, 0.0, 0.0, 0.0]);
        p
    };
    let counts = hiirl::irl::rollout::stuck_counts(mdp, &plan);
    assert_eq!(counts[pocket as usize], 1);
    assert_eq!(counts.iter().sum::<usize>(), 1, "only the pocket is stuck");
    assert!(hiirl::irl::rollout::stuck_counts(mdp, &expert)
        .iter()
        .all(|&c| c == 0));
    // Round 0 acts on `first`, round 1 (after an extra demonstration) on the pocket plan.
    let run = |ask: Ask, first: &SoftPlan| {
        let pcfg = ProtocolConfig {
            ask,
            protocol: ProtocolVariant::Robust,
            stop_when_solved: false,
            ..ProtocolConfig::for_world(&w)
        };
        let mut p = Protocol::new(&w, Method::HiIrl, pcfg, 1);
        answer_until_train(&w, &mut p);
        p.answer(&w, Answer::Trained(first.clone())).unwrap();
        assert_eq!(p.need(), Need::Train, "nothing asked in round 0");
        let extra = paths::shortest_path(mdp, w.task.train_starts[1], &mdp.goals).unwrap();
        p.answer(&w, Answer::ExtraDemo(extra, Giver::Expert))
            .unwrap();
        p.answer(&w, Answer::Trained(plan.clone())).unwrap();
        p
    };
    let p = run(Ask::Ambiguous, &expert);
    let Need::PartialDemo(r) = p.need() else {
        panic!("expected a request from the pocket, got {:?}", p.need())
    };
    assert_eq!(r.from, pocket);
    assert!(r.unsure.is_none(), "a struggle, not an unsure request");
    assert!(p.failures().iter().any(|f| f.first() == pocket));
    // Stuck there already in round 0: nothing new broke, nothing asked.
    assert_eq!(run(Ask::Ambiguous, &plan).need(), Need::Train);
    // Algorithm 1's asking does not look.
    assert_eq!(run(Ask::Struggles, &expert).need(), Need::Train);
}

/// HI-IRL driven by hand on `place` (a world, or an MDP and a task alone): the automated
/// expert answers, a per-state reward learns; each round's test costs, start by start.
fn hand_driven(place: &dyn Teachable, rounds: usize) -> Vec<Vec<f64>> {
    let mdp = place.mdp();
    let mut protocol = Protocol::new(place, Method::HiIrl, ProtocolConfig::default(), 5);
    let net = Tabular::new(mdp, &Device::Cpu).unwrap();
    let tcfg = TrainConfig {
        iters: 40,
        ..TrainConfig::default()
    };
    let mut trainer = Trainer::new_with_net(mdp, tcfg, Box::new(net)).unwrap();
    while protocol.curve().len() < rounds {
        match protocol.need() {
            Need::Done => break,
            Need::Train => {
                let (demos, failures) = (protocol.demo_trajs(), protocol.training_failures());
                trainer
                    .train_round(mdp, &demos, &failures, None, |_| {})
                    .unwrap();
                let plan = trainer.plan(mdp);
                protocol.answer(place, Answer::Trained(plan)).unwrap();
            }
            need => {
                let answer = AutoExpert.answer(place, &need).expect("the expert answers");
                protocol.answer(place, answer).unwrap();
            }
        }
    }
    protocol
        .curve()
        .iter()
        .map(|p| p.eval.costs.clone())
        .collect()
}

#[test]
fn the_protocol_runs_on_an_mdp_and_a_task_alone_as_on_their_world() {
    let w = world("grid16.ron");
    let (mdp, task) = (w.mdp.clone(), w.task.clone());
    assert_eq!(task.check(&mdp), Ok(()));
    let bare = hand_driven(&(&mdp, &task), 3);
    assert_eq!(bare.len(), 3, "three rounds on the bare MDP and task");
    assert_eq!(
        bare,
        hand_driven(&w, 3),
        "the world's picture changes nothing"
    );
    // The task alone decides what is tested: with one test start, one cost a round.
    let one = hiirl::world::Task {
        test_starts: task.test_starts[..1].to_vec(),
        ..task.clone()
    };
    let curve = hand_driven(&(&mdp, &one), 2);
    assert!(curve.iter().all(|costs| costs.len() == 1), "{curve:?}");
    assert_eq!(
        curve[0][0], bare[0][0],
        "the same first round, judged on its first start"
    );
}
