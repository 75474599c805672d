//! The arguments more than one command shares, and the value parsers behind the range checks.

use clap::Args;
use hiirl::irl::net::NetKind;
use hiirl::teach::imperfect::TeacherKind;
use hiirl::teach::Method;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

/// What a run is: the map, the method, the reward net and the seed (`teach` and `replay`).
#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// The map file.
    #[arg(long, default_value = hiirl::world::map_file::DEFAULT_MAP)]
    pub map: PathBuf,
    /// The teaching method [default: hiirl].
    #[arg(long)]
    pub method: Option<Method>,
    /// The reward net (default: class-fcn; map-fcn under `--protocol paper`).
    #[arg(long)]
    pub net: Option<NetKind>,
    /// The seed of every random choice [default: 1].
    #[arg(long)]
    pub seed: Option<u64>,
    /// The automated teacher (replay, and teach with --auto): expert, noisy:EPS (a random move
    /// with probability EPS) or boltzmann:BETA (moves weighed by exp(-BETA x cost-to-go))
    /// [default: expert].
    #[arg(long, value_parser = teacher_flag)]
    pub teacher: Option<TeacherKind>,
}

/// The method, seed and teacher when their flags are absent (optional so that `replay
/// --session` can tell a flag given from its default).
impl RunArgs {
    /// `--method`, else `hiirl`.
    pub fn method(&self) -> Method {
        self.method.unwrap_or(Method::HiIrl)
    }

    /// `--seed`, else 1.
    pub fn seed(&self) -> u64 {
        self.seed.unwrap_or(1)
    }

    /// `--teacher`, else the expert.
    pub fn teacher(&self) -> TeacherKind {
        self.teacher.unwrap_or(TeacherKind::Expert)
    }
}

/// Parse `--teacher` with [`TeacherKind::parse`]; its message names the allowed forms.
pub fn teacher_flag(s: &str) -> Result<TeacherKind, String> {
    TeacherKind::parse(s).map_err(|e| e.to_string())
}

/// The maps `experiment` and `bench` use when none are given.
pub const ALL_MAPS: &str = "maps/grid12.ron,maps/grid16.ron,maps/grid32.ron,maps/parking.ron";

pub use hiirl::teach::settings::ranged;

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
