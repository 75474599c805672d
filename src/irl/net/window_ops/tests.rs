//! Each op against its definition written with plain candle ops (dense 0/1 placement
//! matrices), forward and every gradient through candle's autograd.
use super::conv::CHUNK_ROWS;
use super::*;
use candle_core::DType;
use candle_core::{Device, Tensor, Var};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

const H: usize = 5;
const W: usize = 6;
const K: usize = 3;
/// Windows overhanging every side, and one inside.
const ORIGINS: [(i64, i64); 5] = [(-1, -1), (3, 4), (0, 2), (2, -2), (1, 1)];
/// States 1 and 4 share delta window 1; window 3 of 4 is read by no state.
const SOURCE: [u32; 5] = [0, 1, 2, 0, 1];

fn random(rng: &mut ChaCha8Rng, dims: &[usize]) -> Var {
    let v: Vec<f32> = (0..dims.iter().product())
        .map(|_| rng.random_range(-1f32..1.0))
        .collect();
    Var::from_tensor(&Tensor::from_vec(v, dims, &Device::Cpu).unwrap()).unwrap()
}

fn windows(shared: bool) -> Arc<Windows> {
    let source = shared.then(|| (SOURCE.to_vec(), 4));
    Arc::new(Windows::new((H, W), K, &ORIGINS, source).unwrap())
}

/// `[rows, cols]` with a one at each `(row, col)`.
fn ones(rows: usize, cols: usize, at: &[(usize, usize)]) -> Tensor {
    let mut v = vec![0f32; rows * cols];
    for &(r, c) in at {
        v[r * cols + c] = 1.0;
    }
    Tensor::from_vec(v, (rows, cols), &Device::Cpu).unwrap()
}

/// Every window cell on the map: `(state, window cell q, map cell p, delta row)`.
fn cells(win: &Windows) -> Vec<(usize, usize, usize, usize)> {
    let mut out = Vec::new();
    for (s, &(r0, c0)) in ORIGINS.iter().enumerate() {
        for q in 0..K * K {
            let (y, x) = (r0 + (q / K) as i64, c0 + (q % K) as i64);
            if (0..H as i64).contains(&y) && (0..W as i64).contains(&x) {
                let p = (y * W as i64 + x) as usize;
                out.push((s, q, p, win.src(s) * K * K + q));
            }
        }
    }
    out
}

/// Each state's full activations `[n * h * w, c]`: the background plus its placed delta.
fn activations(win: &Windows, z: &Tensor, delta: &Tensor) -> Tensor {
    let n = ORIGINS.len();
    let at: Vec<_> = cells(win)
        .iter()
        .map(|&(s, _, p, d)| (s * H * W + p, d))
        .collect();
    let place = ones(n * H * W, delta.dim(0).unwrap(), &at);
    let bg = Tensor::cat(&vec![z; n], 0).unwrap();
    (bg + place.matmul(delta).unwrap()).unwrap()
}

fn dot(a: &Tensor, b: &Tensor) -> Tensor {
    (a * b).unwrap().sum_all().unwrap()
}

/// Largest difference of two tensors' values.
fn diff(a: &Tensor, b: &Tensor) -> f32 {
    let a = a.flatten_all().unwrap().to_vec1::<f32>().unwrap();
    let b = b.flatten_all().unwrap().to_vec1::<f32>().unwrap();
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

/// `got` and `want` (forward values) agree, and so do the gradients of `sum(out * y)` with
/// respect to each of `vars`, to `tol`.
fn agree(got: &Tensor, want: &Tensor, vars: &[&Var], rng: &mut ChaCha8Rng, tol: f32) {
    assert_eq!(got.dims(), want.dims());
    assert!(diff(got, want) <= tol, "forward off by {}", diff(got, want));
    let y = random(rng, got.dims());
    let g1 = dot(got, y.as_tensor()).backward().unwrap();
    let g2 = dot(want, y.as_tensor()).backward().unwrap();
    for (i, v) in vars.iter().enumerate() {
        let (a, b) = (
            g1.get(v.as_tensor()).unwrap(),
            g2.get(v.as_tensor()).unwrap(),
        );
        let scale = b
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap()
            .iter()
            .fold(1f32, |m, v| m.max(v.abs()));
        assert!(
            diff(a, b) <= tol * scale,
            "gradient {i} off by {}",
            diff(a, b)
        );
    }
}

#[test]
fn window_conv_is_the_strided_3x3_conv_inside_each_window_and_so_is_its_gradient() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for (stride, k_in) in [(1, 4), (2, 5), (2, 6)] {
        let op = WindowConv {
            m: 3,
            k_in,
            k_out: (k_in + 1) / stride + 1,
            stride,
        };
        let (cin, cout) = (2, 3);
        let x = random(&mut rng, &[op.m * k_in * k_in, cin]);
        let w = random(&mut rng, &[9 * cin, cout]);
        let got = op.apply(x.as_tensor(), w.as_tensor()).unwrap();
        // The definition: each (window, output cell, tap, channel) reads one input value.
        let ko = op.k_out * op.k_out;
        let mut at = Vec::new();
        for win in 0..op.m {
            for o in 0..ko {
                let (i, j) = (o / op.k_out, o % op.k_out);
                for t in 0..9 {
                    let (r, c) = (stride * i + t / 3, stride * j + t % 3);
                    if (2..k_in + 2).contains(&r) && (2..k_in + 2).contains(&c) {
                        let src = win * k_in * k_in + (r - 2) * k_in + (c - 2);
                        at.push(((win * ko + o) * 9 + t, src));
                    }
                }
            }
        }
        let read = ones(op.m * ko * 9, op.m * k_in * k_in, &at);
        let cols = read
            .matmul(x.as_tensor())
            .unwrap()
            .reshape((op.m * ko, 9 * cin))
            .unwrap();
        let want = cols.matmul(w.as_tensor()).unwrap();
        agree(&got, &want, &[&x, &w], &mut rng, 1e-5);
    }
    // Shapes that do not fit the plan are refused.
    let op = WindowConv {
        m: 2,
        k_in: 3,
        k_out: 5,
        stride: 1,
    };
    let x = Tensor::zeros((17, 2), DType::F32, &Device::Cpu).unwrap();
    let w = Tensor::zeros((18, 3), DType::F32, &Device::Cpu).unwrap();
    assert!(op.apply(&x, &w).is_err());
}

#[test]
fn window_moments_are_the_mean_and_variance_of_every_states_activations() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    // The nets' UNROLLED channels take the unrolled path, 3 the general one.
    for (shared, c) in [(false, 3), (true, 3), (true, UNROLLED)] {
        let win = windows(shared);
        let z = random(&mut rng, &[H * W, c]);
        let delta = random(&mut rng, &[win.sources * K * K, c]);
        let got = WindowMoments(win.clone())
            .apply(z.as_tensor(), delta.as_tensor())
            .unwrap();
        let x = activations(&win, z.as_tensor(), delta.as_tensor());
        let mean = x.mean_keepdim(0).unwrap();
        let var = x
            .broadcast_sub(&mean)
            .unwrap()
            .sqr()
            .unwrap()
            .mean_keepdim(0)
            .unwrap();
        let want = Tensor::cat(&[mean, var], 0).unwrap();
        agree(&got, &want, &[&z, &delta], &mut rng, 1e-5);
    }
}

#[test]
fn window_tail_is_each_states_change_of_relu_bn_inside_its_window() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    // The nets' UNROLLED channels take the unrolled path, 3 the general one.
    for (shared, c) in [(false, 3), (true, 3), (true, UNROLLED)] {
        let win = windows(shared);
        let n = ORIGINS.len();
        let z = random(&mut rng, &[H * W, c]);
        let delta = random(&mut rng, &[win.sources * K * K, c]);
        let bn = random(&mut rng, &[3, c]);
        let got = WindowTail(win.clone())
            .apply(z.as_tensor(), delta.as_tensor(), bn.as_tensor())
            .unwrap();
        // The definition: the background and each state's delta at its window cells (zero
        // off the map), through relu(scale (x - mean) + shift), the background's subtracted.
        let cs = cells(&win);
        let zc = ones(
            n * K * K,
            H * W,
            &cs.iter()
                .map(|&(s, q, p, _)| (s * K * K + q, p))
                .collect::<Vec<_>>(),
        );
        let dc = ones(
            n * K * K,
            delta.dim(0).unwrap(),
            &cs.iter()
                .map(|&(s, q, _, d)| (s * K * K + q, d))
                .collect::<Vec<_>>(),
        );
        let on_map = zc.sum_keepdim(1).unwrap();
        let zc = zc.matmul(z.as_tensor()).unwrap();
        let dc = dc.matmul(delta.as_tensor()).unwrap();
        let row = |i| bn.as_tensor().narrow(0, i, 1).unwrap();
        let act = |x: &Tensor| {
            x.broadcast_sub(&row(0))
                .unwrap()
                .broadcast_mul(&row(1))
                .unwrap()
                .broadcast_add(&row(2))
                .unwrap()
                .relu()
                .unwrap()
        };
        let want = (act(&(&zc + &dc).unwrap()) - act(&zc)).unwrap();
        let want = want.broadcast_mul(&on_map).unwrap();
        agree(&got, &want, &[&z, &delta, &bn], &mut rng, 1e-5);
        // Off the map the tail is zero: state 0's window starts at (-1, -1).
        let first = got.narrow(0, 0, 1).unwrap();
        assert_eq!(diff(&first, &first.zeros_like().unwrap()), 0.0);
    }
}

#[test]
fn window_tail_conv_is_the_tail_then_the_conv_and_so_is_its_gradient() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    // More states than one chunk holds, so the chunks' seams are crossed.
    let origins: Vec<(i64, i64)> = (0..1000).map(|s| (s % 5 - 1, s % 7 - 2)).collect();
    let source: Vec<u32> = (0..1000).map(|s| s % 3).collect();
    let tail = Arc::new(Windows::new((H, W), 4, &origins, Some((source, 3))).unwrap());
    for c in [3, UNROLLED] {
        let conv = WindowConv {
            m: 1000,
            k_in: 4,
            k_out: 3,
            stride: 2,
        };
        let fused = WindowTailConv {
            tail: tail.clone(),
            conv,
        };
        const { assert!(CHUNK_ROWS / 9 < 1000) };
        let z = random(&mut rng, &[H * W, c]);
        let delta = random(&mut rng, &[3 * 16, c]);
        let bn = random(&mut rng, &[3, c]);
        let w = random(&mut rng, &[9 * c, 5]);
        let map_bn = Tensor::cat(&[z.as_tensor(), bn.as_tensor()], 0).unwrap();
        let got = fused
            .apply(&map_bn, delta.as_tensor(), w.as_tensor())
            .unwrap();
        let tails = WindowTail(tail.clone())
            .apply(z.as_tensor(), delta.as_tensor(), bn.as_tensor())
            .unwrap();
        let want = conv.apply(&tails, w.as_tensor()).unwrap();
        agree(&got, &want, &[&z, &delta, &bn, &w], &mut rng, 1e-5);
    }
}

#[test]
fn window_fc_is_fc1_of_each_window_placed_on_the_full_map() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let win = windows(false);
    let (n, c, f) = (ORIGINS.len(), 3, 4);
    let x = random(&mut rng, &[n * K * K, c]);
    let weight = random(&mut rng, &[H * W * c, f]);
    let got = WindowFc(win.clone())
        .apply(x.as_tensor(), weight.as_tensor())
        .unwrap();
    let at: Vec<_> = cells(&win)
        .iter()
        .map(|&(s, q, p, _)| (s * H * W + p, s * K * K + q))
        .collect();
    let placed = ones(n * H * W, n * K * K, &at)
        .matmul(x.as_tensor())
        .unwrap()
        .reshape((n, H * W * c))
        .unwrap();
    let want = placed.matmul(weight.as_tensor()).unwrap();
    agree(&got, &want, &[&x, &weight], &mut rng, 1e-5);
}

#[test]
fn window_fc_flushes_subnormal_gradients_and_keeps_the_rest() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let win = windows(false);
    let (n, c, f) = (ORIGINS.len(), 3, 4);
    let x = random(&mut rng, &[n * K * K, c]);
    let weight = random(&mut rng, &[H * W * c, f]);
    let out = WindowFc(win.clone())
        .apply(x.as_tensor(), weight.as_tensor())
        .unwrap();
    // State 2's gradient is subnormal, the others' ordinary.
    let mut y: Vec<f32> = (0..n * f).map(|_| rng.random_range(-1f32..1.0)).collect();
    for v in &mut y[2 * f..3 * f] {
        *v *= 1e-39;
        assert!(v.is_subnormal() || *v == 0.0);
    }
    let y = Tensor::from_vec(y.clone(), (n, f), &Device::Cpu).unwrap();
    let grads = dot(&out, &y).backward().unwrap();
    let gx = grads.get(x.as_tensor()).unwrap().to_vec2::<f32>().unwrap();
    let kk = K * K;
    assert!(gx[2 * kk..3 * kk].iter().flatten().all(|&v| v == 0.0));
    // Every other state's gradient is the product with the weight at its place.
    let wt = weight.as_tensor().to_vec2::<f32>().unwrap();
    let yv = y.to_vec2::<f32>().unwrap();
    for &(s, q, p, _) in cells(&win).iter().filter(|cell| cell.0 != 2) {
        for ch in 0..c {
            let want: f32 = (0..f).map(|j| wt[p * c + ch][j] * yv[s][j]).sum();
            assert!(
                (gx[s * kk + q][ch] - want).abs() <= 1e-5,
                "state {s} cell {q}"
            );
        }
    }
}

#[test]
fn window_plans_that_do_not_fit_are_refused() {
    assert!(Windows::new((H, W), K, &ORIGINS, Some((vec![0; 4], 1))).is_none());
    assert!(Windows::new((H, W), K, &ORIGINS, Some((SOURCE.to_vec(), 2))).is_none());
    let win = windows(true);
    let z = Tensor::zeros((H * W, 3), DType::F32, &Device::Cpu).unwrap();
    let wrong = Tensor::zeros((5 * K * K, 3), DType::F32, &Device::Cpu).unwrap();
    assert!(WindowMoments(win.clone()).apply(&z, &wrong).is_err());
    let bn = Tensor::zeros((3, 3), DType::F32, &Device::Cpu).unwrap();
    assert!(WindowTail(win.clone()).apply(&z, &wrong, &bn).is_err());
    // No channels: refused rather than divided by.
    let z0 = Tensor::zeros((H * W, 0), DType::F32, &Device::Cpu).unwrap();
    let d0 = Tensor::zeros((4 * K * K, 0), DType::F32, &Device::Cpu).unwrap();
    assert!(WindowMoments(win.clone()).apply(&z0, &d0).is_err());
    let fc = Arc::new(Windows::new((H, W), K, &ORIGINS, None).unwrap());
    let x0 = Tensor::zeros((ORIGINS.len() * K * K, 0), DType::F32, &Device::Cpu).unwrap();
    let w0 = Tensor::zeros((0, 4), DType::F32, &Device::Cpu).unwrap();
    assert!(WindowFc(fc).apply(&x0, &w0).is_err());
}
