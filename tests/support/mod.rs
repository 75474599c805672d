//! Helpers shared by the integration tests: the bundled maps, the fuzz budget and perturbed
//! reward-net weights.

#![allow(dead_code)] // each test file uses only some of these

pub mod tui;

use hiirl::world::map_file::load_world;
use hiirl::world::World;
use std::path::Path;

/// The bundled maps' names (`maps/NAME.ron`).
pub const BUNDLED: [&str; 6] = [
    "grid12",
    "grid16",
    "grid32",
    "terrain16",
    "terrain32",
    "parking",
];

/// Run the `hiirl` binary with `args` from the repository root, and wait for it.
pub fn hiirl(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_hiirl"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run hiirl")
}

/// A bundled map by file name (`grid12.ron`), loaded from the repository's `maps/`.
pub fn bundled(name: &str) -> World {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("maps")
        .join(name);
    load_world(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Fuzz cases per property: 300 by default, more in CI (`HIIRL_FUZZ_CASES`).
pub fn fuzz_cases() -> u32 {
    std::env::var("HIIRL_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300)
}

/// Assert that a command exited 0, showing what it said on stderr otherwise.
pub fn assert_ok(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Assert that `text` (what a command printed, a screen, a status line) says `piece`, showing
/// the whole text otherwise.
#[track_caller]
pub fn assert_says(text: &str, piece: &str) {
    assert!(
        text.contains(piece),
        "expected {piece:?} in the text:\n{text}"
    );
}

/// Assert that `text` does not say `piece`, showing the whole text otherwise.
#[track_caller]
pub fn assert_not_says(text: &str, piece: &str) {
    assert!(
        !text.contains(piece),
        "did not expect {piece:?} in the text:\n{text}"
    );
}

/// Assert that `text` begins with `start`, showing the whole text otherwise.
#[track_caller]
pub fn assert_begins(text: &str, start: &str) {
    assert!(
        text.starts_with(start),
        "expected the text to begin with {start:?}:\n{text}"
    );
}

/// `hiirl experiment merge SHARDS --out OUT`, run from the repository root: what it did.
pub fn merge<P: AsRef<Path>>(shards: &[P], out: &Path) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_hiirl"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["experiment", "merge"])
        .args(shards.iter().map(AsRef::as_ref))
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// The `results.json` that `hiirl experiment` wrote into `dir`.
pub fn results_json(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("results.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// Move every weight of `params` (batch-norm scales and shifts included) off its value by
/// seeded noise in [-0.2, 0.2), so no layer sits at a special point such as `beta = 0`.
pub fn perturb_weights(params: &hiirl::irl::net::layers::Params, seed: u64) {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    for (_, var) in hiirl::irl::net::sorted_vars(params.varmap()) {
        let t = var.as_tensor();
        let noise: Vec<f32> = (0..t.elem_count())
            .map(|_| rng.random_range(-0.2f32..0.2))
            .collect();
        let noise = candle_core::Tensor::from_vec(noise, t.dims(), t.device()).unwrap();
        var.set(&(t + noise).unwrap()).unwrap();
    }
}

/// What one form of a reward net computed: rewards, FC1 features and every parameter's gradient
/// of a scalar loss, sorted by variable name.
pub struct Computed {
    pub reward: Vec<f64>,
    pub fc1: Vec<f64>,
    pub grads: Vec<(String, Vec<f64>)>,
}

/// [`Computed`] for `out` of the net whose variables are `params`, by back-propagating `loss`.
pub fn computed(
    params: &hiirl::irl::net::layers::Params,
    out: &hiirl::irl::net::NetOutput,
    loss: &candle_core::Tensor,
) -> Computed {
    use hiirl::irl::net::to_f64;
    let grads = loss.backward().unwrap();
    let grads = hiirl::irl::net::sorted_vars(params.varmap())
        .into_iter()
        .map(|(name, var)| {
            let grad = grads
                .get(var.as_tensor())
                .unwrap_or_else(|| panic!("no gradient for {name}"));
            (name, to_f64(grad).unwrap())
        })
        .collect();
    Computed {
        reward: to_f64(&out.reward).unwrap(),
        fc1: to_f64(&out.fc1).unwrap(),
        grads,
    }
}
