//! The windowed per-state CNN against its reference form (every state's full image as a batch):
//! same rewards, FC1 features and parameter gradients on every bundled map.

use crate::support::{self, Computed};
use candle_core::{DType, Device, Tensor};
use hiirl::irl::net::state_cnn::StateCnn;
use hiirl::irl::net::{NetOutput, NetShape, RewardNet};
use hiirl::world::map_file::parse_world;
use hiirl::world::World;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Largest difference between `got` and `want`, over the scale `max(1, max |want|)`.
fn rel_err(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len());
    let scale = want.iter().fold(1f64, |m, x| m.max(x.abs()));
    got.iter()
        .zip(want)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / scale
}

/// A net for `w` whose every weight (batch-norm scales and shifts included) is moved off its
/// initial value by seeded noise, so no layer sits at a special point such as `beta = 0`.
fn perturbed_net(w: &World, seed: u64) -> StateCnn {
    let net = StateCnn::new(w, NetShape::default(), &Device::Cpu).unwrap();
    net.params().init(seed).unwrap();
    support::perturb_weights(net.params(), seed);
    net
}

/// What `out` gives for the loss `sum_s r(s) g(s)`, the form IRLFF differentiates.
fn computed(net: &StateCnn, out: NetOutput, g: &[f64]) -> Computed {
    let g = Tensor::new(g, &Device::Cpu)
        .unwrap()
        .to_dtype(out.reward.dtype())
        .unwrap();
    let loss = (&out.reward * &g).unwrap().sum_all().unwrap();
    support::computed(net.params(), &out, &loss)
}

/// The largest differences of `a` from `b`: reward and FC1 each over `max(1, max |b|)`, the
/// gradients over the net's largest gradient in `b`, those of the conv biases apart. The conv
/// biases feed batch norm, which removes any constant, so their exact gradient is zero and
/// every form computes only f32 rounding noise for them; they are checked against zero.
fn errors(a: &Computed, b: &Computed) -> [f64; 4] {
    let scale = grad_scale(b);
    let mut grad = [0f64; 2];
    for (x, y) in a.grads.iter().zip(&b.grads) {
        assert_eq!(x.0, y.0);
        let e = max_abs_diff(&x.1, &y.1) / scale;
        let slot = usize::from(is_conv_bias(&x.0));
        grad[slot] = grad[slot].max(e);
    }
    [
        rel_err(&a.reward, &b.reward),
        rel_err(&a.fc1, &b.fc1),
        grad[0],
        grad[1],
    ]
}

fn is_conv_bias(name: &str) -> bool {
    name.ends_with(".conv.b")
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max)
}

/// The largest gradient of the net, at least 1.
fn grad_scale(c: &Computed) -> f64 {
    c.grads
        .iter()
        .flat_map(|g| g.1.iter())
        .fold(1f64, |m, x| m.max(x.abs()))
}

/// The largest conv-bias gradient over the net's largest gradient.
fn conv_bias_size(c: &Computed) -> f64 {
    let zero = |g: &Vec<f64>| max_abs_diff(g, &vec![0.0; g.len()]);
    c.grads
        .iter()
        .filter(|g| is_conv_bias(&g.0))
        .map(|g| zero(&g.1))
        .fold(0.0, f64::max)
        / grad_scale(c)
}

/// The windowed form, the f32 reference and the f64 reference on `w` with perturbed weights.
fn three_forms(w: &World, seed: u64) -> [Computed; 3] {
    let net = perturbed_net(w, seed);
    let n = w.mdp.n_states;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x9e37);
    let g: Vec<f64> = (0..n).map(|_| rng.random_range(-1f64..1.0)).collect();
    let fast = net.forward().unwrap();
    assert_eq!(fast.reward.dims(), &[n]);
    let fast = computed(&net, fast, &g);
    let f32_ref = computed(&net, net.forward_reference(w, DType::F32).unwrap(), &g);
    let f64_ref = computed(&net, net.forward_reference(w, DType::F64).unwrap(), &g);
    assert_eq!(fast.fc1.len(), f32_ref.fc1.len());
    for (name, grad) in &f64_ref.grads {
        assert!(grad.iter().any(|x| *x != 0.0), "{name}: zero gradient");
    }
    [fast, f32_ref, f64_ref]
}

/// The windowed form equals the reference: rewards and FC1 to 1e-5 of the f32 reference (the
/// implementation as it was) and of the exact (f64) values; gradients to 1e-5 of the exact
/// values. The f32 reference's own gradients are up to 1e-2 off the exact ones on grid32 (sums
/// over n x 1024 positions in f32), so no f32 form can match them to 1e-5: the test prints that.
fn assert_matches(w: &World, seed: u64) {
    assert_matches_within(w, seed, false);
}

/// [`assert_matches`], the f32 reference's own distance from the exact values added to the
/// 1e-5 allowed from it if `reference_slack` (on the bundled lot the f32 reference's reward is
/// itself 1.2e-5 off the exact one, so nothing can be within 1e-5 of both).
fn assert_matches_within(w: &World, seed: u64, reference_slack: bool) {
    let [fast, f32_ref, f64_ref] = three_forms(w, seed);
    let vs_f32 = errors(&fast, &f32_ref);
    let vs_f64 = errors(&fast, &f64_ref);
    let ref_vs_f64 = errors(&f32_ref, &f64_ref);
    let show = |e: [f64; 4]| {
        format!(
            "reward {:.1e}, fc1 {:.1e}, gradients {:.1e}, conv biases {:.1e}",
            e[0], e[1], e[2], e[3]
        )
    };
    eprintln!(
        "{}: windowed vs f32 reference: {}\n  windowed vs f64: {}\n  f32 reference vs f64: {}",
        w.name,
        show(vs_f32),
        show(vs_f64),
        show(ref_vs_f64)
    );
    let name = &w.name;
    let slack = |i: usize| if reference_slack { ref_vs_f64[i] } else { 0.0 };
    assert!(
        vs_f32[0] <= 1e-5 + slack(0),
        "{name}: reward off the reference by {:e}",
        vs_f32[0]
    );
    assert!(
        vs_f32[1] <= 1e-5 + slack(1),
        "{name}: fc1 off the reference by {:e}",
        vs_f32[1]
    );
    assert!(
        vs_f64[0] <= 1e-5,
        "{name}: reward off the exact by {:e}",
        vs_f64[0]
    );
    assert!(
        vs_f64[1] <= 1e-5,
        "{name}: fc1 off the exact by {:e}",
        vs_f64[1]
    );
    assert!(
        vs_f64[2] <= 1e-5,
        "{name}: a gradient off the exact by {:e}",
        vs_f64[2]
    );
    // The conv biases' exact gradient is zero; the f32 forms give rounding noise.
    let exact = conv_bias_size(&f64_ref);
    assert!(
        exact <= 1e-9,
        "{name}: exact conv-bias gradient {exact:e}, not zero"
    );
    let noise = conv_bias_size(&fast);
    assert!(
        noise <= 1e-4,
        "{name}: windowed conv-bias gradient {noise:e}"
    );
}

#[test]
fn windowed_equals_reference_on_the_bundled_grids() {
    for name in [
        "grid12.ron",
        "grid16.ron",
        "grid32.ron",
        "terrain16.ron",
        "terrain32.ron",
    ] {
        assert_matches(&support::bundled(name), 5);
    }
}

/// A 64x64 lot (the car 20x12 px, step 4) with walls along the edges and a parked car: the
/// bundled 5,255-state lot costs minutes in the reference form, this one a second.
fn small_lot() -> World {
    let mut rows = vec![vec![b'.'; 64]; 64];
    for (y, row) in rows.iter_mut().enumerate() {
        for (x, px) in row.iter_mut().enumerate() {
            if y < 2 || x < 2 || y >= 62 {
                *px = b'#';
            } else if (50..60).contains(&x) && (4..16).contains(&y) {
                *px = b'C';
            } else if x == 30 && y > 40 {
                *px = b'y';
            }
        }
    }
    let raster: Vec<String> = rows
        .iter()
        .map(|r| format!("\"{}\"", String::from_utf8_lossy(r)))
        .collect();
    let src = format!(
        "(version: 1, name: \"lot\", world: Parking(car: (length: 20, width: 12), step: 4, \
         start: (x: 8, y: 8, heading: 0), target: (x: 40, y: 44, heading: 0), tolerance: 4, \
         raster: [{}]), test_starts: [Pose(x: 12, y: 8, heading: 0)])",
        raster.join(", ")
    );
    parse_world(&src, "lot").unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn windowed_equals_reference_on_a_parking_lot() {
    let w = small_lot();
    assert!(w.mdp.n_states > 200, "{} states", w.mdp.n_states);
    assert_matches(&w, 9);
}

/// The bundled lot itself (5,255 states): its reference form holds every state's 32x32 image
/// through the conv blocks in f32 and in f64 (12 GB resident, 3 minutes in the test profile),
/// so it runs on request: `cargo test --test tests state_cnn:: -- --ignored`. Measured: the
/// windowed form is within 9.1e-7 (reward) and 2.8e-6 (gradients) of the exact values, the f32
/// reference 1.2e-5 and 1.1e-2 from them.
#[test]
#[ignore = "slow: the bundled parking lot in the reference form, 12 GB; run with --ignored"]
fn windowed_equals_reference_on_the_bundled_parking_lot() {
    let w = support::bundled("parking.ron");
    assert_eq!(w.mdp.n_states, 5255);
    assert_matches_within(&w, 11, true);
}
