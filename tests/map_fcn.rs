//! The fast map-fcn forward (channels-last gather + matmul) against its reference form
//! (candle's `conv2d` layers): same rewards, FC1 features and parameter gradients on the maps.

use crate::support::{self, Computed};
use candle_core::{Device, Tensor};
use hiirl::irl::net::map_fcn::MapFcn;
use hiirl::irl::net::{to_f64, NetOutput, NetShape, RewardNet};
use hiirl::world::World;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The net for `w` with its initial weights from `seed`, then (if `perturb`) every weight moved
/// by seeded noise, so no layer sits at a special point such as `beta = 0` or a zero bias.
fn net(w: &World, seed: u64, perturb: bool) -> MapFcn {
    let net = MapFcn::new(w, NetShape::default(), &Device::Cpu).unwrap();
    net.params().init(seed).unwrap();
    if perturb {
        support::perturb_weights(net.params(), seed);
    }
    net
}

/// What `out` gives for `sum_s r(s) a(s) + sum_{s,j} fc1(s, j) b(s, j)` with seeded `a`, `b`.
fn computed(net: &MapFcn, out: NetOutput, seed: u64) -> Computed {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let mut vector = |t: &Tensor| {
        let v: Vec<f32> = (0..t.elem_count())
            .map(|_| rng.random_range(-1f32..1.0))
            .collect();
        Tensor::from_vec(v, t.dims(), t.device()).unwrap()
    };
    let (a, b) = (vector(&out.reward), vector(&out.fc1));
    let loss = ((&out.reward * &a).unwrap().sum_all().unwrap()
        + (&out.fc1 * &b).unwrap().sum_all().unwrap())
    .unwrap();
    support::computed(net.params(), &out, &loss)
}

fn max_abs(a: &[f64]) -> f64 {
    a.iter().fold(0f64, |m, x| m.max(x.abs()))
}

/// Largest difference of `got` from `want` over `scale`.
fn err(got: &[f64], want: &[f64], scale: f64) -> f64 {
    assert_eq!(got.len(), want.len());
    got.iter()
        .zip(want)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / scale
}

/// The conv biases feed batch norm, which removes any constant: their exact gradient is zero
/// and both forms compute only f32 rounding noise for them, so they are measured against the
/// net's largest gradient instead of their own.
fn is_conv_bias(name: &str) -> bool {
    name.ends_with(".conv.b")
}

/// The fast form equals the reference on `name` to `1e-5` of the largest magnitude: reward,
/// FC1, and each parameter's gradient (over its own largest entry; conv biases see above).
fn assert_matches(name: &str, seed: u64, perturb: bool) {
    let w = support::bundled(name);
    let net = net(&w, seed, perturb);
    let fast = net.forward().unwrap();
    let reference = net.forward_reference().unwrap();
    assert_eq!(fast.reward.dims(), reference.reward.dims());
    assert_eq!(fast.fc1.dims(), reference.fc1.dims());
    assert_eq!(fast.reward.dims(), &[w.mdp.n_states]);
    let fast = computed(&net, fast, seed);
    let reference = computed(&net, reference, seed);
    let reward = err(&fast.reward, &reference.reward, max_abs(&reference.reward));
    let fc1 = err(&fast.fc1, &reference.fc1, max_abs(&reference.fc1));
    let largest = reference
        .grads
        .iter()
        .fold(0f64, |m, g| m.max(max_abs(&g.1)));
    let mut worst = (0f64, String::new());
    for ((n, g), (m, want)) in fast.grads.iter().zip(&reference.grads) {
        assert_eq!(n, m);
        let scale = if is_conv_bias(n) {
            largest
        } else {
            max_abs(want)
        };
        assert!(scale > 0.0, "{name}: {n} has a zero reference gradient");
        let e = err(g, want, scale);
        if e > worst.0 {
            worst = (e, n.clone());
        }
    }
    eprintln!(
        "{name} seed {seed} perturbed {perturb}: reward {reward:.1e}, fc1 {fc1:.1e}, worst \
         gradient {:.1e} ({})",
        worst.0, worst.1
    );
    assert!(reward <= 1e-5, "{name}: reward off by {reward:.1e}");
    assert!(fc1 <= 1e-5, "{name}: fc1 off by {fc1:.1e}");
    assert!(
        worst.0 <= 1e-5,
        "{name}: gradient of {} off by {:.1e}",
        worst.1,
        worst.0
    );
}

/// The maps both forms are compared on: every bundled map.
const MAPS: [&str; 6] = [
    "grid12.ron",
    "grid16.ron",
    "grid32.ron",
    "terrain16.ron",
    "terrain32.ron",
    "parking.ron",
];

#[test]
fn fast_forward_matches_the_reference_with_initial_weights() {
    for name in MAPS {
        assert_matches(name, 7, false);
    }
}

#[test]
fn fast_forward_matches_the_reference_with_perturbed_weights() {
    for name in MAPS {
        assert_matches(name, 11, true);
    }
}

/// Timing harness for profiling (`perf record` on the test binary): 200 forward + backward
/// passes of the used form on `HIIRL_PROFILE_MAP` (default grid32.ron).
#[test]
#[ignore]
fn profile_fast_forward_and_backward() {
    let name = std::env::var("HIIRL_PROFILE_MAP").unwrap_or_else(|_| "grid32.ron".into());
    let w = support::bundled(&name);
    let net = net(&w, 1, false);
    let n = w.mdp.n_states;
    let g = Tensor::from_vec(vec![0.5f32; n], n, &Device::Cpu).unwrap();
    let start = std::time::Instant::now();
    for _ in 0..200 {
        let out = net.forward().unwrap();
        let grads = (&out.reward * &g)
            .unwrap()
            .sum_all()
            .unwrap()
            .backward()
            .unwrap();
        assert!(grads
            .get(net.params().varmap().all_vars()[0].as_tensor())
            .is_some());
    }
    eprintln!(
        "{name}: {:.0} us per pass",
        start.elapsed().as_secs_f64() * 1e6 / 200.0
    );
}

#[test]
fn saved_weights_load_into_a_fresh_net_with_the_reference_reward() {
    // A session saves the weights (safetensors by variable name): the fast form of a fresh net
    // that loads them gives the reference form's reward of the net that saved them.
    use hiirl::irl::net::{load_weights, save_weights};
    let dir = tempfile::tempdir().unwrap();
    for name in ["grid16.ron", "parking.ron"] {
        let w = support::bundled(name);
        let saved = net(&w, 3, true);
        let path = dir.path().join(format!("{name}.safetensors"));
        save_weights(&saved, &path).unwrap();
        let mut fresh = net(&w, 4, false);
        let before = to_f64(&fresh.forward().unwrap().reward).unwrap();
        load_weights(&mut fresh, &path).unwrap();
        let got = to_f64(&fresh.forward().unwrap().reward).unwrap();
        let want = to_f64(&saved.forward_reference().unwrap().reward).unwrap();
        let scale = max_abs(&want);
        assert!(
            err(&before, &want, scale) > 1e-2,
            "{name}: seeds 3 and 4 gave one reward"
        );
        let e = err(&got, &want, scale);
        assert!(e <= 1e-5, "{name}: loaded reward off by {e:.1e}");
    }
}
