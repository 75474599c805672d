//! The library opened (issue 31): a table MDP of one's own through `info`, `replay` and
//! `experiment`, refused by the screens in a sentence; a reward model of one's own in the
//! trainer; the short list of names at the crate's root.

use hiirl::irl::net::{zero_f64_var, NetError, NetOutput, Params, RewardNet};
use hiirl::{
    load_world, AutoExpert, Mdp, Method, NetKind, ProtocolConfig, Run, TrainConfig, Trainer,
};

use crate::support::hiirl;

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn a_table_map_runs_through_info_replay_and_experiment() {
    let info = hiirl(&["info", "maps/chain.ron", "--json"]);
    assert!(info.status.success(), "{}", text(&info.stderr));
    let v: serde_json::Value = serde_json::from_slice(&info.stdout).expect("JSON");
    assert_eq!(
        (v["states"].as_u64(), v["optimal_steps"].as_u64()),
        (Some(11), Some(5))
    );

    let replay = hiirl(&["replay", "--map", "maps/chain.ron", "--seed", "2", "--json"]);
    assert!(replay.status.success(), "{}", text(&replay.stderr));
    let run: serde_json::Value = serde_json::from_slice(&replay.stdout).expect("JSON");
    // Without --net a table world learns the tabular reward, the one that reads no picture.
    assert_eq!(run["net"], "tabular");
    assert_eq!(run["cost_curve"].as_array().map(Vec::len), Some(11));

    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("chain");
    let exp = hiirl(&[
        "experiment",
        "--maps",
        "maps/chain.ron",
        "--methods",
        "hiirl,maxent",
        "--seeds",
        "1",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(exp.status.success(), "{}", text(&exp.stderr));
    let results: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("results.json")).unwrap()).unwrap();
    assert_eq!(results["runs"].as_array().map(Vec::len), Some(2));
}

#[test]
fn the_screens_and_the_picture_nets_refuse_a_table_map_in_a_sentence() {
    for args in [
        &["teach", "--map", "maps/chain.ron"][..],
        &["edit", "maps/chain.ron"][..],
    ] {
        let out = hiirl(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = text(&out.stderr);
        assert!(err.contains("maps/chain.ron: this is a table map"), "{err}");
        assert!(err.contains("cannot show it"), "{err}");
    }
    let out = hiirl(&["replay", "--map", "maps/chain.ron", "--net", "map-fcn"]);
    assert!(!out.status.success());
    let err = text(&out.stderr);
    assert!(
        err.contains("the `map-fcn` reward net reads the map's picture"),
        "{err}"
    );
}

/// A reward of one weight per state, written here as a researcher would write one.
struct PerState {
    params: Params,
    w: candle_core::Var,
    states: usize,
}

impl RewardNet for PerState {
    fn forward(&self) -> Result<NetOutput, NetError> {
        let reward = self.w.as_tensor().clone();
        let fc1 =
            candle_core::Tensor::zeros((self.states, 1), candle_core::DType::F64, reward.device())?;
        Ok(NetOutput {
            reward,
            fc1,
            penalty: None,
        })
    }
    fn params(&self) -> &Params {
        &self.params
    }
    fn fc1_width(&self) -> usize {
        1
    }
}

fn per_state(len: usize, states: usize) -> Box<dyn RewardNet> {
    let params = Params::new(&candle_core::Device::Cpu);
    let w = zero_f64_var(&params, "w", len).unwrap();
    Box::new(PerState { params, w, states })
}

#[test]
fn a_reward_model_of_ones_own_learns_what_the_tabular_one_learns() {
    let world = load_world("maps/chain.ron".as_ref()).unwrap();
    let mdp: &Mdp = &world.mdp;
    let mut cfg = TrainConfig::for_world_net(&world, NetKind::Tabular);
    cfg.iters = 40;
    let demo = hiirl::world::paths::shortest_path(mdp, mdp.start, &mdp.goals).unwrap();
    let mut own = Trainer::new_with_net(mdp, cfg, per_state(mdp.n_states, mdp.n_states)).unwrap();
    own.train_round(mdp, std::slice::from_ref(&demo), &[], None, |_| {})
        .unwrap();
    let mut tabular = Trainer::new(&world, cfg, 1).unwrap();
    tabular
        .train_round(mdp, std::slice::from_ref(&demo), &[], None, |_| {})
        .unwrap();
    // The same per-state arithmetic from the same zero start: the same reward.
    for (a, b) in own.reward().iter().zip(tabular.reward()) {
        assert!((a - b).abs() < 1e-9, "{a} against {b}");
    }
    // The greedy route of what it learned is the demonstration.
    let plan = own.plan(mdp);
    let route = hiirl::irl::rollout::rollout_greedy(mdp, &plan, mdp.start, 20);
    assert_eq!(route.states, demo.states);
}

#[test]
fn a_reward_model_that_does_not_fit_the_mdp_is_refused_before_training() {
    let world = load_world("maps/chain.ron".as_ref()).unwrap();
    let cfg = TrainConfig::for_world_net(&world, NetKind::Tabular);
    let err = Trainer::new_with_net(&world.mdp, cfg, per_state(4, 4))
        .err()
        .expect("refused");
    assert_eq!(
        err.to_string(),
        "the reward model gives 4 rewards and FC1 features of shape [4, 1], for an MDP of 11 states and an FC1 width of 1"
    );
}

#[test]
fn the_crate_root_names_a_whole_run() {
    let world = load_world("maps/chain.ron".as_ref()).unwrap();
    let tcfg = TrainConfig::for_world_net(&world, NetKind::Tabular);
    let pcfg = ProtocolConfig::for_world(&world);
    let mut run = Run::new(&world, Method::HiIrl, pcfg, tcfg, 1).unwrap();
    run.run(&world, &mut AutoExpert, Some(3), &mut |_| {})
        .unwrap();
    assert_eq!(run.protocol.curve().len(), 3);
}
