//! The teaching method and the protocol's settings: what Algorithm 1 is asked to do.

use crate::choice::{choices, Choice};
use crate::irl::net::NetKind;
use crate::irl::optimal::Act;
use crate::world::World;
use serde::{Deserialize, Serialize};

/// The teaching method (`--method`: the `value` names are the CLI names of [`Method::name`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Method {
    /// Deep MaxEnt IRL on k full demonstrations from random starts, k = 1, 2, ...; no interaction.
    #[cfg_attr(feature = "cli", value(name = "maxent"))]
    MaxEnt,
    /// HI-IRL: the map's critical subgoals, partial demonstrations where the agent struggles.
    #[cfg_attr(feature = "cli", value(name = "hiirl"))]
    HiIrl,
    /// HI-IRLwos: no subgoals; a full demonstration whenever the agent struggles.
    Wos,
    /// HI-IRLwr: as many subgoals as the map's, drawn at random from the first demonstration.
    Wr,
}

choices!(Method { MaxEnt => "maxent", HiIrl => "hiirl", Wos => "wos", Wr => "wr" });
choices!(AttemptStarts { Draw => "draw", All => "all" });
choices!(Ask { Struggles => "struggles", Ambiguous => "ambiguous" });
choices!(ProtocolVariant {
    Paper => "paper",
    PerStart => "per-start",
    WholeFirst => "whole-first",
    Fitted => "fitted",
    Robust => "robust",
});

impl Method {
    /// Every method, in the paper's order.
    pub const ALL: [Method; 4] = [Method::MaxEnt, Method::HiIrl, Method::Wos, Method::Wr];

    /// CLI name: `maxent`, `hiirl`, `wos`, `wr`.
    pub fn name(self) -> &'static str {
        self.choice_name()
    }

    /// The paper's label.
    pub fn label(self) -> &'static str {
        match self {
            Method::MaxEnt => "MaxEntIRL",
            Method::HiIrl => "HI-IRL",
            Method::Wos => "HI-IRLwos",
            Method::Wr => "HI-IRLwr",
        }
    }
}

/// Where a round's attempts (Algorithm 1's Step 2) start.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum AttemptStarts {
    /// `attempts` training starts drawn at random from the seed each round (the paper's).
    #[default]
    Draw,
    /// Every training start, in the map's order, each round: a struggle anywhere the agent
    /// will be tested near is found in the round it appears, not when its start is drawn.
    All,
}

/// What, besides its struggles, the agent asks for (`--ask`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Ask {
    /// Only the pieces it struggled on (Algorithm 1).
    #[default]
    Struggles,
    /// Also, in a round whose attempts all passed, a demonstration from the state where rewards
    /// that explain the demonstrations equally well would drive different routes, to where
    /// they meet again (at most [`AMBIGUITY_REQUESTS`] in a session; see docs/protocol.md).
    Ambiguous,
}

impl Ask {
    /// Whether this is [`Ask::Struggles`] (absent from saves when so).
    pub fn is_struggles(&self) -> bool {
        *self == Ask::Struggles
    }
}

/// The most requests `--ask ambiguous` adds to a session (4: measured on generated worlds of
/// seeds 1-30 with class-fcn, docs/results/suite: each a partial demonstration to where the
/// plausible routes meet again, 100% of HI-IRL's runs within 5% of the oracle at 103
/// demonstration steps a run; 2 gave 95.6% at 78, 4 whole-task ones 99.4% at 139).
pub const AMBIGUITY_REQUESTS: usize = 4;

/// Where HI-IRL's subgoals come from (`--subgoals`; `wr` always draws random ones, `maxent`
/// and `wos` use none). Written by its [`SubgoalSource::name`] on the command line and in
/// results.json, by its variant in saves.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum SubgoalSource {
    /// The map's stars (the person's, or the automated expert's: the map file's), as asked.
    #[default]
    Map,
    /// As many states as the map has stars, drawn from the first demonstration (what `wr` does).
    Random,
    /// The agent's suggestion from the demonstrations: the shared-bottleneck rule.
    Suggested,
    /// The agent's suggestion by the bottlenecks of the demonstration's start alone.
    SuggestedStart,
    /// The agent's suggestion by the change-point rule (terrain changes and turns).
    SuggestedChanges,
    /// A simulated person who stars every K-th state of the first demonstration (`every:K`).
    Every(u32),
    /// A simulated person who misplaces each map star: moved to a random state within R of it
    /// (grid cells, Manhattan; on the parking lot R px of summed corner differences) that is
    /// not on the first demonstration (`jitter:R`, drawn from the run's seed).
    Jitter(u32),
}

/// The allowed forms of `--subgoals`, for messages and help texts.
pub const SUBGOAL_FORMS: &str =
    "map, random, suggested, suggested-start, suggested-changes, every:K (K >= 1) or jitter:R (R >= 1)";

/// A `--subgoals` value that does not parse.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown star source `{0}`: use {SUBGOAL_FORMS}")]
pub struct SubgoalParseError(String);

impl SubgoalSource {
    /// Whether this is the map's stars (the default, written nowhere so old files stay as they were).
    pub fn is_map(&self) -> bool {
        *self == SubgoalSource::Map
    }

    /// The CLI name: `map`, `random`, `suggested`, `suggested-start`, `suggested-changes`,
    /// `every:K`, `jitter:R`; [`SubgoalSource::parse`] reads it back.
    pub fn name(self) -> String {
        match self {
            SubgoalSource::Map => "map".into(),
            SubgoalSource::Random => "random".into(),
            SubgoalSource::Suggested => "suggested".into(),
            SubgoalSource::SuggestedStart => "suggested-start".into(),
            SubgoalSource::SuggestedChanges => "suggested-changes".into(),
            SubgoalSource::Every(k) => format!("every:{k}"),
            SubgoalSource::Jitter(r) => format!("jitter:{r}"),
        }
    }

    /// Parse a CLI name (see [`SUBGOAL_FORMS`]).
    pub fn parse(s: &str) -> Result<Self, SubgoalParseError> {
        let fail = || SubgoalParseError(s.to_string());
        let count = |v: &str| v.parse::<u32>().ok().filter(|&n| n >= 1).ok_or_else(fail);
        Ok(match s.trim().split_once(':') {
            Some(("every", k)) => SubgoalSource::Every(count(k)?),
            Some(("jitter", r)) => SubgoalSource::Jitter(count(r)?),
            Some(_) => return Err(fail()),
            None => match s.trim() {
                "map" => SubgoalSource::Map,
                "random" => SubgoalSource::Random,
                "suggested" => SubgoalSource::Suggested,
                "suggested-start" => SubgoalSource::SuggestedStart,
                "suggested-changes" => SubgoalSource::SuggestedChanges,
                _ => return Err(fail()),
            },
        })
    }

    /// The suggestion rule, for the suggested sources.
    pub fn rule(self) -> Option<super::suggest::SuggestRule> {
        match self {
            SubgoalSource::Suggested => Some(super::suggest::SuggestRule::Bottleneck),
            SubgoalSource::SuggestedStart => Some(super::suggest::SuggestRule::StartBottleneck),
            SubgoalSource::SuggestedChanges => Some(super::suggest::SuggestRule::Changes),
            _ => None,
        }
    }
}

impl std::fmt::Display for SubgoalSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

/// Which form of Algorithm 1's Step 2 (what counts as a struggle) and of its rounds a run uses
/// (`--protocol`). A save or results.json without it was made with [`ProtocolVariant::Paper`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum ProtocolVariant {
    /// Algorithm 1 as written: every star chained, in order, for every start; every subtask
    /// judged; every round retrains (what every run before `--protocol` existed did).
    #[default]
    Paper,
    /// A start's chain holds only the stars on a near-optimal route from it to the goal (cost
    /// via the star within `cost_thr` of the best, or `step_thr` steps on a unit-cost map),
    /// in the route's order.
    PerStart,
    /// The whole task first: an attempt that reaches the goal within its whole-task budget is no
    /// struggle; a failed whole task is split at its first failed subtask (one request).
    WholeFirst,
    /// `per-start` and `whole-first` together.
    Fitted,
    /// `fitted`, and a round without new demonstrations (hence without new failures) keeps the
    /// reward and the policy as they are instead of retraining on the same data. The default
    /// for new runs.
    Robust,
}

impl ProtocolVariant {
    /// Whether this is [`ProtocolVariant::Paper`] (which saves and results leave out).
    pub fn is_paper(&self) -> bool {
        *self == ProtocolVariant::Paper
    }

    /// The CLI name.
    pub fn name(self) -> &'static str {
        self.choice_name()
    }

    /// Whether a start's chain keeps only the stars on its near-optimal routes.
    pub fn per_start_chains(self) -> bool {
        matches!(
            self,
            ProtocolVariant::PerStart | ProtocolVariant::Fitted | ProtocolVariant::Robust
        )
    }

    /// Whether an attempt is judged on the whole task first.
    pub fn whole_task_first(self) -> bool {
        matches!(
            self,
            ProtocolVariant::WholeFirst | ProtocolVariant::Fitted | ProtocolVariant::Robust
        )
    }

    /// Whether a round without new demonstrations keeps the reward as it is.
    pub fn steady_rounds(self) -> bool {
        self == ProtocolVariant::Robust
    }

    /// Whether, after a round that trained on a new answer, the agent re-attempts every start
    /// whose whole task it passed before and asks where it now fails (a round that made it
    /// worse is answered, not left standing).
    pub fn recheck_passed(self) -> bool {
        self == ProtocolVariant::Robust
    }

    /// The reward net a run of this protocol uses unless told: the paper's `map-fcn` for
    /// `paper` (its committed figures reproduce), `class-fcn` for the others (docs/results/suite:
    /// the runs that end as experts on generated worlds went from about 62% to 95%).
    pub fn default_net(self) -> NetKind {
        match self {
            ProtocolVariant::Paper => NetKind::MapFcn,
            _ => NetKind::ClassFcn,
        }
    }

    /// What the agent asks for unless told: its struggles only under `paper` (Algorithm 1),
    /// also where the reward is ambiguous under the others.
    pub fn default_ask(self) -> Ask {
        match self {
            ProtocolVariant::Paper => Ask::Struggles,
            _ => Ask::Ambiguous,
        }
    }

    /// How the agent acts on its reward unless told: the soft policy under `paper`, the
    /// reward's optimal policy under the others.
    pub fn default_act(self) -> Act {
        match self {
            ProtocolVariant::Paper => Act::Soft,
            _ => Act::Optimal,
        }
    }
}

/// Settings of the protocol (the reward learning has its own, `TrainConfig`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProtocolConfig {
    /// Full demonstrations in Step 1 (the paper: 1 or 2).
    pub initial_demos: usize,
    /// Extra steps beyond `step_min` before the agent counts as struggling.
    pub step_thr: u32,
    /// Extra cost beyond the optimal cost before an attempt counts as struggling (judged only
    /// on maps with terrain costs; on a unit-cost map the step budget already bounds the cost).
    pub cost_thr: f64,
    /// Interaction rounds T after the initial training (for `maxent`: extra demonstrations).
    pub rounds: usize,
    /// Attempts (episodes from random training starts) per round.
    pub attempts: usize,
    /// Where a round's attempts start: `attempts` random training starts (the paper), or
    /// every training start in turn (the `all` variant; see docs/protocol.md).
    pub attempt_starts: AttemptStarts,
    /// Stop early once a round's attempts complete every subtask (not for `maxent`).
    pub stop_when_solved: bool,
    /// Where HI-IRL's subgoals come from (absent from saves when the map's, so saves made
    /// before it existed read and write back byte-identical).
    #[serde(skip_serializing_if = "SubgoalSource::is_map")]
    pub subgoals: SubgoalSource,
    /// The protocol's variant: [`ProtocolVariant::Robust`] for new runs; absent from saves when
    /// `paper`, and read as `paper` where absent, so a save made before it existed resumes as
    /// it ran.
    #[serde(default, skip_serializing_if = "ProtocolVariant::is_paper")]
    pub protocol: ProtocolVariant,
    /// What the agent asks for besides its struggles (absent from saves when only those).
    #[serde(skip_serializing_if = "Ask::is_struggles")]
    pub ask: Ask,
    /// The most demonstrations a simulated person volunteers in a session, as a person presses
    /// `m` ([`crate::teach::volunteer`]; `replay` and `experiment` only; 0, the default, none;
    /// absent from saves when 0).
    #[serde(skip_serializing_if = "is_zero")]
    pub volunteer: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// Allowed `--volunteer` budgets.
pub const VOLUNTEER: std::ops::RangeInclusive<usize> = 0..=100;

impl Default for ProtocolConfig {
    fn default() -> Self {
        ProtocolConfig {
            initial_demos: 1,
            step_thr: 4,
            cost_thr: crate::world::limits::DEFAULT_COST_THR,
            rounds: 10,
            attempts: 1,
            attempt_starts: AttemptStarts::Draw,
            stop_when_solved: false,
            subgoals: SubgoalSource::Map,
            protocol: ProtocolVariant::Robust,
            ask: Ask::Struggles,
            volunteer: 0,
        }
    }
}

impl ProtocolConfig {
    /// The defaults for `world`: its map file's `settings.step_thr`, else 4 on grids and 10 on
    /// the parking lot, whose subtasks are longer (up to 60 steps).
    pub fn for_world(world: &World) -> Self {
        let default_thr = match world.layout {
            crate::world::Geometry::Grid(_) | crate::world::Geometry::Table(_) => 4,
            crate::world::Geometry::Parking(_) => 10,
        };
        ProtocolConfig {
            step_thr: world.settings.step_thr.unwrap_or(default_thr),
            cost_thr: world
                .settings
                .cost_thr
                .unwrap_or(crate::world::limits::DEFAULT_COST_THR),
            ..ProtocolConfig::default()
        }
    }
}

/// Allowed interaction rounds T: at least one (0 would be a run that asks nothing), at most 1000.
pub const ROUNDS: std::ops::RangeInclusive<usize> = 1..=1000;
/// Allowed initial full demonstrations and attempts per round.
pub const PER_ROUND: std::ops::RangeInclusive<usize> = 1..=100;

impl ProtocolConfig {
    /// Check every setting (`step_thr` through [`crate::world::limits`]); the sentence names the
    /// first one out of range.
    pub fn validate(&self) -> Result<(), String> {
        use crate::irl::irlff::limits::count;
        crate::world::limits::check_step_thr(self.step_thr)?;
        crate::world::limits::check_cost_thr(self.cost_thr)?;
        count("rounds", self.rounds, ROUNDS)?;
        count("initial_demos", self.initial_demos, PER_ROUND)?;
        count("attempts", self.attempts, PER_ROUND)?;
        count("volunteer", self.volunteer, VOLUNTEER)?;
        Ok(())
    }
}
