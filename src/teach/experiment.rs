//! Many runs at once (`hiirl experiment`): the command line's overrides of a map's settings,
//! the map x method x seed plan, and a queue that worker threads drain in parallel.

use super::driver::{Run, RunSummary};
use super::imperfect::TeacherKind;
use super::protocol::{Ask, AttemptStarts, Method, ProtocolConfig, ProtocolVariant, SubgoalSource};
#[cfg(feature = "cli")]
use super::protocol::{ROUNDS, VOLUNTEER};
use super::settings::run_settings;
#[cfg(feature = "cli")]
use super::settings::{float_flag, ranged, subgoals_flag};
use crate::choice::Choice;
use crate::irl::irlff::TrainConfig;
use crate::irl::net::NetKind;
use crate::irl::optimal::Act;
use crate::irl::Solver;
#[cfg(feature = "cli")]
use crate::world::limits;
use crate::world::World;
use serde::{Deserialize, Serialize};
use std::sync::Mutex;

run_settings! {
    /// The command line's overrides of a map's settings, each range-checked by its flag: the
    /// one list of the run settings. `replay` and `experiment` flatten it into their flags, a
    /// shard records it, and the merged command and the saved configs derive from it, so a new
    /// setting is one field here (its `#[arg]` and its line in [`Overrides::configs`]).
    #[derive(Debug, Default, Clone, Copy, PartialEq, Serialize, Deserialize)]
    #[cfg_attr(feature = "cli", derive(clap::Args))]
    #[serde(deny_unknown_fields)]
    pub struct Overrides {
        /// Interaction rounds per run, the protocol's T (default 10; 0 is refused).
        #[cfg_attr(feature = "cli", arg(long, value_parser = ranged::<usize>(*ROUNDS.start(), *ROUNDS.end())))]
        pub rounds: Option<usize>,
        /// Extra steps beyond the shortest path before the agent counts as struggling.
        #[cfg_attr(feature = "cli", arg(long, value_parser = ranged::<u32>(0, limits::MAX_STEP_THR as usize)))]
        pub step_thr: Option<u32>,
        /// Training iterations per round.
        #[cfg_attr(feature = "cli", arg(long, value_parser = ranged::<usize>(limits::MIN_ITERS, limits::MAX_ITERS)))]
        pub iters: Option<usize>,
        /// Initial IRLFF lambda (theta_f = feature difference / lambda).
        #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true, value_parser = |s: &str| float_flag(s, limits::check_lambda)))]
        pub lambda: Option<f64>,
        /// IRLFF lambda's floor.
        #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true, value_parser = |s: &str| float_flag(s, |v| limits::check_lambda_min(v, f64::MAX))))]
        pub lambda_min: Option<f64>,
        /// Adam learning rate of the reward net.
        #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true, value_parser = |s: &str| float_flag(s, limits::check_lr)))]
        pub lr: Option<f64>,
        /// Where each round's attempts start: `draw` (random training starts, the paper's) or
        /// `all` (every training start each round).
        #[cfg_attr(feature = "cli", arg(long, value_enum))]
        pub attempt_starts: Option<AttemptStarts>,
        /// Where HI-IRL's subgoals come from: `map` (the map's stars, the default), `random` (as
        /// `wr` draws them), `suggested` (the agent's shared bottlenecks), `suggested-start`,
        /// `suggested-changes`, or a simulated imperfect person: `every:K` (every K-th state of
        /// the first demonstration) or `jitter:R` (each map star moved off the demonstration,
        /// within R cells, or R px of summed corners on parking); `wr` always draws random ones,
        /// `maxent` and `wos` use none.
        #[cfg_attr(feature = "cli", arg(long, value_parser = subgoals_flag))]
        pub subgoals: Option<SubgoalSource>,
        /// The soft value iteration's arithmetic: `fast` (the default) or `reference` (bit for bit
        /// the runs and figures made before `fast` became the default).
        #[cfg_attr(feature = "cli", arg(long, value_enum))]
        pub solver: Option<Solver>,
        /// The protocol's variant: `robust` (the default: per-start chains, the whole task
        /// first, rounds without new demonstrations keep the reward), `fitted`, `per-start`,
        /// `whole-first`, or `paper` (Algorithm 1 exactly as written).
        #[cfg_attr(feature = "cli", arg(long, value_enum))]
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub protocol: Option<ProtocolVariant>,
        /// How the agent acts on its learned reward, in its attempts and the test: `optimal`
        /// (the optimal policy of the learned reward, the default) or `soft` (the soft policy's
        /// most probable action, the default under `--protocol paper`).
        #[cfg_attr(feature = "cli", arg(long, value_enum))]
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub act: Option<Act>,
        /// What the agent asks for: `ambiguous` (the default: its struggles and, when every
        /// attempt passed, a demonstration from where rewards that explain the demonstrations
        /// would drive different routes; at most 4) or `struggles` (only the pieces it
        /// struggled on, the default under `--protocol paper`).
        #[cfg_attr(feature = "cli", arg(long, value_enum))]
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub ask: Option<Ask>,
        /// A simulated person who presses `m`: after a round that asked nothing while the test
        /// figure is more than 5% above the oracle's, it demonstrates the whole task from the
        /// state (never a test start) where the agent's route costs most above the best; at
        /// most N times a session (default 0: never). Counted like every demonstration.
        #[cfg_attr(feature = "cli", arg(long, value_name = "N", value_parser = ranged::<usize>(*VOLUNTEER.start(), *VOLUNTEER.end())))]
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub volunteer: Option<usize>,
    }
}

impl Overrides {
    /// The protocol these overrides run (`robust` unless `--protocol` says).
    pub fn protocol_or_default(&self) -> ProtocolVariant {
        self.protocol.unwrap_or(ProtocolConfig::default().protocol)
    }

    /// `net`, else the protocol's own for `worlds` ([`ProtocolVariant::default_net`]):
    /// `tabular` when every world is a table world, the protocol's default net otherwise.
    pub fn net_or_default(&self, net: Option<NetKind>, worlds: &[World]) -> NetKind {
        let protocol = self.protocol_or_default();
        net.unwrap_or(
            match worlds.iter().all(|w| w.layout.is_table()) && !worlds.is_empty() {
                true => NetKind::Tabular,
                false => protocol.default_net(),
            },
        )
    }

    /// How the agent acts: `--act`, else the protocol's default ([`ProtocolVariant::default_act`]).
    pub fn act_or_default(&self) -> Act {
        self.act.unwrap_or(self.protocol_or_default().default_act())
    }

    /// What the agent asks for: `--ask`, else the protocol's default
    /// ([`ProtocolVariant::default_ask`]).
    pub fn ask_or_default(&self) -> Ask {
        self.ask.unwrap_or(self.protocol_or_default().default_ask())
    }

    /// The flags that give these settings (the set ones, in the list's order), as
    /// `experiment` takes them: `["--rounds 3", "--subgoals suggested"]`.
    pub fn flags(&self) -> Vec<String> {
        self.values()
            .into_iter()
            .filter_map(|(id, v)| Some(format!("--{} {}", flag_of(id), v?)))
            .collect()
    }

    /// The learner choices these overrides leave to the defaults, as flags giving what the runs
    /// use (`["--act optimal", "--ask ambiguous"]`; none when `--act` and `--ask` are set): a
    /// recorded command that names them reruns as it ran after the defaults change.
    pub fn defaulted_flags(&self) -> Vec<String> {
        let act = self
            .act
            .is_none()
            .then(|| format!("--act {}", self.act_or_default().choice_name()));
        let ask = self
            .ask
            .is_none()
            .then(|| format!("--ask {}", self.ask_or_default().choice_name()));
        act.into_iter().chain(ask).collect()
    }
}

/// The long flag of a setting's field: its name with `-` for `_`, as clap's `#[arg(long)]`
/// makes it (a test holds the two to each other).
pub fn flag_of(id: &str) -> String {
    id.replace('_', "-")
}

/// The map's settings with the flags over them are out of range.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("the settings for map `{map}` (its own and the flags): {why}")]
pub struct SettingsError {
    /// The map's name.
    pub map: String,
    /// Which setting, and its range.
    pub why: String,
}

impl Overrides {
    /// The protocol and training settings for `world` and `net` with these overrides, refused
    /// (before any run starts) if the result is out of range. The net's own learning rate
    /// applies unless the map or `--lr` sets one; `--lambda` alone lowers the default floor to
    /// it (annealing then stays at lambda), while a floor the flag or the map sets is kept and
    /// refused if above lambda.
    pub fn configs(
        &self,
        world: &World,
        net: NetKind,
    ) -> Result<(ProtocolConfig, TrainConfig), SettingsError> {
        let mut pcfg = ProtocolConfig::for_world(world);
        pcfg.rounds = self.rounds.unwrap_or(pcfg.rounds);
        pcfg.step_thr = self.step_thr.unwrap_or(pcfg.step_thr);
        pcfg.attempt_starts = self.attempt_starts.unwrap_or(pcfg.attempt_starts);
        pcfg.subgoals = self.subgoals.unwrap_or(pcfg.subgoals);
        pcfg.protocol = self.protocol.unwrap_or(pcfg.protocol);
        pcfg.ask = self.ask_or_default();
        pcfg.volunteer = self.volunteer.unwrap_or(pcfg.volunteer);
        let mut tcfg = TrainConfig::for_world_net(world, net);
        tcfg.iters = self.iters.unwrap_or(tcfg.iters);
        tcfg.lambda = self.lambda.unwrap_or(tcfg.lambda);
        tcfg.lambda_min = match (self.lambda_min, world.settings.lambda_min, self.lambda) {
            (Some(floor), _, _) => floor,
            (None, Some(floor), _) => floor,
            (None, None, Some(lambda)) => tcfg.lambda_min.min(lambda),
            (None, None, None) => tcfg.lambda_min,
        };
        tcfg.lr = self.lr.unwrap_or(tcfg.lr);
        tcfg.planner.solver = self.solver.unwrap_or(tcfg.planner.solver);
        tcfg.act = self.act_or_default();
        pcfg.validate()
            .and_then(|()| tcfg.validate())
            .map_err(|why| SettingsError {
                map: world.name.clone(),
                why,
            })?;
        Ok((pcfg, tcfg))
    }
}

/// One run of an experiment: which world (an index into the experiment's worlds), method and
/// seed, with its settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Job {
    /// Index of the world.
    pub world: usize,
    /// The method.
    pub method: Method,
    /// The seed.
    pub seed: u64,
    /// The protocol's settings.
    pub protocol: ProtocolConfig,
    /// The training settings.
    pub train: TrainConfig,
    /// The automated teacher (`expert` from [`plan`]; one per experiment).
    pub teacher: TeacherKind,
}

/// Every world x method x seed `1..=seeds`, in that order; each world's settings checked first.
pub fn plan(
    worlds: &[World],
    methods: &[Method],
    net: NetKind,
    seeds: u64,
    over: Overrides,
) -> Result<Vec<Job>, SettingsError> {
    let mut jobs = Vec::new();
    for (w, world) in worlds.iter().enumerate() {
        let (protocol, train) = over.configs(world, net)?;
        for &method in methods {
            for seed in 1..=seeds {
                jobs.push(Job {
                    world: w,
                    method,
                    seed,
                    protocol,
                    train,
                    teacher: TeacherKind::Expert,
                });
            }
        }
    }
    Ok(jobs)
}

/// What an experiment's runs gave.
#[derive(Debug, Clone, Default)]
pub struct Finished {
    /// Each summary with the index of its world (two maps may share a name), sorted by world,
    /// method (in the paper's order) and seed.
    pub runs: Vec<(usize, RunSummary)>,
    /// The runs that failed, as `map method seed N: why`.
    pub failed: Vec<String>,
}

/// Run `jobs` on `threads` worker threads, each with its job's automated teacher; `on_each` sees every run
/// as it ends (its summary, or `None` when it failed), e.g. to move a progress bar.
pub fn run_all(
    worlds: &[World],
    jobs: Vec<Job>,
    threads: usize,
    on_each: &(dyn Fn(Option<&RunSummary>) + Sync),
) -> Finished {
    let queue = Mutex::new(jobs.into_iter());
    let done = Mutex::new(Finished::default());
    // Each run's candle kernels get their share of the cores, not all of them each.
    let per_run = crate::threads::choose(crate::threads::Use::Experiment { jobs: threads });
    std::thread::scope(|scope| {
        for _ in 0..threads.max(1) {
            // A poisoned lock means another worker panicked: the scope re-raises that panic.
            // (The queue's guard is dropped inside `and_then`, before the run.)
            scope.spawn(|| {
                crate::threads::run_on(per_run, "hiirl-run", || {
                    while let Some(job) = queue.lock().ok().and_then(|mut q| q.next()) {
                        let world = &worlds[job.world];
                        let outcome =
                            Run::new(world, job.method, job.protocol, job.train, job.seed)
                                .and_then(|mut run| {
                                    run = run.with_teacher(job.teacher);
                                    run.run_own(world, None, &mut |_| {})?;
                                    Ok(run.summary(world))
                                });
                        on_each(outcome.as_ref().ok());
                        let Ok(mut done) = done.lock() else { break };
                        match outcome {
                            Ok(s) => done.runs.push((job.world, s)),
                            Err(e) => done.failed.push(format!(
                                "{} {} seed {}: {e}",
                                world.name,
                                job.method.name(),
                                job.seed
                            )),
                        }
                    }
                })
            });
        }
    });
    let mut done = done.into_inner().unwrap_or_else(|p| p.into_inner());
    paper_order(&mut done.runs);
    done
}

/// Sort runs (each with its world's index) as results.json lists them: by world, method in the
/// paper's order, and seed.
pub fn paper_order(runs: &mut [(usize, RunSummary)]) {
    runs.sort_by_key(|(w, r)| (*w, Method::ALL.iter().position(|&m| m == r.method), r.seed));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::map_file::load_world;
    use std::path::Path;

    fn grid12() -> World {
        load_world(&Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid12.ron")).unwrap()
    }

    #[test]
    fn overrides_win_over_the_map_and_bad_values_name_the_map() {
        let world = grid12();
        let over = Overrides {
            rounds: Some(3),
            iters: Some(7),
            lr: Some(0.5),
            ..Overrides::default()
        };
        let (p, t) = over.configs(&world, NetKind::StateCnn).unwrap();
        assert_eq!(
            (p.rounds, t.iters, t.lr, t.net),
            (3, 7, 0.5, NetKind::StateCnn)
        );
        let (p0, t0) = Overrides::default()
            .configs(&world, NetKind::MapFcn)
            .unwrap();
        // New runs ask where the reward is ambiguous and act optimally (robust's defaults);
        // `--protocol paper` keeps Algorithm 1's struggles and the soft policy.
        let robust = ProtocolConfig::for_world(&world);
        assert_eq!(
            p0,
            ProtocolConfig {
                ask: Ask::Ambiguous,
                ..robust
            }
        );
        assert_eq!(
            (t0.lambda, t0.act),
            (TrainConfig::for_world(&world).lambda, Act::Optimal)
        );
        let paper = Overrides {
            protocol: Some(ProtocolVariant::Paper),
            ..Overrides::default()
        };
        let (pp, tp) = paper
            .configs(
                &world,
                paper.net_or_default(None, std::slice::from_ref(&world)),
            )
            .unwrap();
        assert_eq!(
            (pp.ask, tp.act, tp.net),
            (Ask::Struggles, Act::Soft, NetKind::MapFcn)
        );
        assert_eq!(
            Overrides::default().net_or_default(None, &[]),
            NetKind::ClassFcn
        );
        // lambda_min above lambda passes clap's per-flag checks but not the pair's.
        let bad = Overrides {
            lambda: Some(1.0),
            lambda_min: Some(2.0),
            ..Overrides::default()
        };
        let err = bad.configs(&world, NetKind::MapFcn).unwrap_err();
        assert!(err.to_string().contains("map `grid12`"), "{err}");
    }

    #[test]
    fn lambda_alone_lowers_the_default_floor_but_an_explicit_floor_is_kept() {
        let world = grid12();
        assert_eq!(world.settings.lambda_min, None, "grid12 sets no floor");
        let default_floor = TrainConfig::for_world(&world).lambda_min;
        let alone = Overrides {
            lambda: Some(default_floor / 10.0),
            ..Overrides::default()
        };
        let (_, t) = alone.configs(&world, NetKind::MapFcn).unwrap();
        assert_eq!(
            (t.lambda, t.lambda_min),
            (default_floor / 10.0, default_floor / 10.0)
        );
        // A lambda above the default floor leaves the floor where it was.
        let high = Overrides {
            lambda: Some(default_floor * 3.0),
            ..Overrides::default()
        };
        let (_, t) = high.configs(&world, NetKind::MapFcn).unwrap();
        assert_eq!(t.lambda_min, default_floor);
        // An explicit floor above lambda is still refused, naming lambda_min.
        let both = Overrides {
            lambda_min: Some(default_floor),
            ..alone
        };
        let err = both.configs(&world, NetKind::MapFcn).unwrap_err();
        assert!(err.to_string().contains("lambda_min"), "{err}");
        // A floor the map sets is the map's: --lambda below it is refused.
        let mut strict = grid12();
        strict.settings.lambda_min = Some(default_floor);
        assert!(alone.configs(&strict, NetKind::MapFcn).is_err());
    }

    #[test]
    fn the_net_trains_at_its_own_rate_unless_the_map_or_the_flag_says_otherwise() {
        let world = grid12();
        assert_eq!(world.settings.lr, None, "grid12 sets no lr");
        let (_, t) = Overrides::default()
            .configs(&world, NetKind::Tabular)
            .unwrap();
        assert_eq!(
            (t.net, t.lr),
            (NetKind::Tabular, NetKind::Tabular.default_lr())
        );
        let (_, t) = Overrides::default()
            .configs(&world, NetKind::MapFcn)
            .unwrap();
        assert_eq!(t.lr, NetKind::MapFcn.default_lr());
        let flag = Overrides {
            lr: Some(0.2),
            ..Overrides::default()
        };
        assert_eq!(flag.configs(&world, NetKind::Tabular).unwrap().1.lr, 0.2);
        let mut set = grid12();
        set.settings.lr = Some(0.003);
        let (_, t) = Overrides::default()
            .configs(&set, NetKind::Tabular)
            .unwrap();
        assert_eq!(t.lr, 0.003);
    }

    #[test]
    fn a_plan_has_every_world_method_and_seed_once() {
        let worlds = [grid12(), grid12()];
        let jobs = plan(
            &worlds,
            &[Method::Wos, Method::HiIrl],
            NetKind::MapFcn,
            3,
            Overrides::default(),
        )
        .unwrap();
        assert_eq!(jobs.len(), 2 * 2 * 3);
        let mut keys: Vec<_> = jobs
            .iter()
            .map(|j| (j.world, j.method.name(), j.seed))
            .collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), jobs.len());
    }

    #[test]
    fn run_all_reports_every_run_once_in_the_papers_order() {
        let worlds = [grid12()];
        let over = Overrides {
            rounds: Some(1),
            iters: Some(1),
            ..Overrides::default()
        };
        // Wr before MaxEnt in the plan: the result is sorted into the paper's order anyway.
        let jobs = plan(
            &worlds,
            &[Method::Wr, Method::MaxEnt],
            NetKind::MapFcn,
            2,
            over,
        )
        .unwrap();
        let seen = Mutex::new(0);
        let done = run_all(&worlds, jobs, 2, &|s| {
            assert!(s.is_some());
            *seen.lock().unwrap() += 1;
        });
        assert!(done.failed.is_empty(), "{:?}", done.failed);
        assert_eq!(*seen.lock().unwrap(), 4);
        let order: Vec<_> = done.runs.iter().map(|(_, r)| (r.method, r.seed)).collect();
        assert_eq!(
            order,
            [
                (Method::MaxEnt, 1),
                (Method::MaxEnt, 2),
                (Method::Wr, 1),
                (Method::Wr, 2)
            ]
        );
        // results.json names the method and net as a person types them, and reads back.
        let (_, first) = &done.runs[0];
        let json = serde_json::to_value(first).unwrap();
        assert_eq!(
            (&json["method"], &json["net"]),
            (&"maxent".into(), &"map-fcn".into())
        );
        let back: RunSummary = serde_json::from_value(json).unwrap();
        assert_eq!(&back, first);
    }

    /// clap's names of `T`'s values are [`Choice`](crate::choice::Choice)'s, in its order.
    #[cfg(feature = "cli")]
    fn clap_agrees<T: clap::ValueEnum + crate::choice::Choice + std::fmt::Debug>() {
        let clap: Vec<String> = T::value_variants()
            .iter()
            .map(|v| v.to_possible_value().unwrap().get_name().to_string())
            .collect();
        let ours: Vec<String> = T::ALL.iter().map(|c| c.choice_name().into()).collect();
        assert_eq!(clap, ours);
        assert_eq!(T::value_variants(), T::ALL);
    }

    #[test]
    #[cfg(feature = "cli")]
    fn the_cli_names_of_every_choice_and_flag_are_their_names() {
        clap_agrees::<Method>();
        clap_agrees::<NetKind>();
        clap_agrees::<Ask>();
        clap_agrees::<Act>();
        clap_agrees::<AttemptStarts>();
        clap_agrees::<ProtocolVariant>();
        clap_agrees::<Solver>();
        let names = super::super::settings::flag_names::<Overrides>();
        assert_eq!(names.len(), Overrides::default().values().len());
        for (id, long) in names {
            assert_eq!(flag_of(&id), long);
        }
    }
}
