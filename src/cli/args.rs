//! The arguments more than one command shares, and the value parsers behind the range checks.

use clap::Args;
use hiirl::irl::net::NetKind;
use hiirl::irl::Solver;
use hiirl::teach::imperfect::TeacherKind;
use hiirl::teach::protocol::{AttemptStarts, ProtocolVariant, SubgoalSource};
use hiirl::teach::Method;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

/// The protocol's variants that `replay` and `experiment` both take: where attempts start, where
/// HI-IRL's stars come from, and the soft value iteration's arithmetic.
#[derive(Debug, Clone, Copy, Args)]
pub struct Variants {
    /// Where each round's attempts start: `draw` (random training starts, the paper's) or
    /// `all` (every training start each round).
    #[arg(long, value_enum)]
    pub attempt_starts: Option<AttemptStarts>,
    /// Where HI-IRL's subgoals come from: `map` (the map's stars, the default), `random` (as
    /// `wr` draws them), `suggested` (the agent's shared bottlenecks), `suggested-start`,
    /// `suggested-changes`, or a simulated imperfect person: `every:K` (every K-th state of the
    /// first demonstration) or `jitter:R` (each map star moved off the demonstration, within R
    /// cells, or R px of summed corners on parking); `wr` always draws random ones, `maxent`
    /// and `wos` use none.
    #[arg(long, value_parser = subgoals_flag)]
    pub subgoals: Option<SubgoalSource>,
    /// The protocol's variant: `robust` (the default: per-start chains, the whole task first,
    /// rounds without new demonstrations keep the better reward), `fitted`, `per-start`,
    /// `whole-first`, or `paper` (Algorithm 1 exactly as written).
    #[arg(long, value_enum)]
    pub protocol: Option<ProtocolVariant>,
    /// The soft value iteration's arithmetic: `fast` (the default) or `reference` (bit for bit
    /// the runs and figures made before `fast` became the default).
    #[arg(long, value_enum)]
    pub solver: Option<Solver>,
}

/// What a run is: the map, the method, the reward net and the seed (`teach` and `replay`).
#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// The map file.
    #[arg(long, default_value = hiirl::tui::DEFAULT_MAP)]
    pub map: PathBuf,
    /// The teaching method.
    #[arg(long, default_value = "hiirl")]
    pub method: Method,
    /// The reward net.
    #[arg(long, default_value = "map-fcn")]
    pub net: NetKind,
    /// The seed of every random choice.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The automated teacher (replay, and teach with --auto): expert, noisy:EPS (a random move
    /// with probability EPS) or boltzmann:BETA (moves weighed by exp(-BETA x cost-to-go)).
    #[arg(long, default_value = "expert", value_parser = teacher_flag)]
    pub teacher: TeacherKind,
}

/// Parse `--subgoals` with [`SubgoalSource::parse`]; its message names the allowed forms.
pub fn subgoals_flag(s: &str) -> Result<SubgoalSource, String> {
    SubgoalSource::parse(s).map_err(|e| e.to_string())
}

/// Parse `--teacher` with [`TeacherKind::parse`]; its message names the allowed forms.
pub fn teacher_flag(s: &str) -> Result<TeacherKind, String> {
    TeacherKind::parse(s).map_err(|e| e.to_string())
}

/// The maps `experiment` and `bench` use when none are given.
pub const ALL_MAPS: &str = "maps/grid12.ron,maps/grid16.ron,maps/grid32.ron,maps/parking.ron";

/// A clap parser of an integer flag in `lo..=hi`; clap's message gives the range.
pub fn ranged<T>(lo: usize, hi: usize) -> clap::builder::RangedU64ValueParser<T>
where
    T: TryFrom<u64> + Clone + Send + Sync + 'static,
    <T as TryFrom<u64>>::Error: std::fmt::Display,
{
    clap::builder::RangedU64ValueParser::<T>::new().range(lo as u64..=hi as u64)
}

/// Parse a float flag and check it with its `world::limits` check (the map's settings and the
/// saves use the same ones); the lambda_min <= lambda check comes once both are known.
pub fn float_flag(s: &str, check: impl Fn(f64) -> Result<(), String>) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    check(v)?;
    Ok(v)
}

/// The one progress bar style (on stderr; hidden when stderr is not a terminal): `len` steps
/// counted in `unit`s, with a message.
pub fn progress(len: u64, unit: &str) -> ProgressBar {
    let template =
        format!("{{spinner}} {{msg:40}} [{{bar:30}}] {{pos}}/{{len}} {unit}  {{elapsed_precise}}");
    let style = ProgressStyle::with_template(&template)
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    ProgressBar::new(len).with_style(style)
}
