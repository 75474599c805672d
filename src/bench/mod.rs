//! Speed measurements behind `hiirl bench`: the tabular passes and full training steps per map,
//! and a teaching round's wall time, the person's wait (`round`).

use crate::irl::irlff::{TrainConfig, TrainError, Trainer};
use crate::irl::net::{NetError, NetKind};
use crate::irl::soft_vi::{SoftPlanner, Solver};
use crate::irl::{state_visitation, DemoStats, PlannerConfig};
use crate::teach::Method;
use crate::tui::event::{Event, WorkerMsg};
use crate::world::{paths, World};
use serde::Serialize;
use std::sync::Arc;
use std::time::{Duration, Instant};

mod round;
pub use round::bench_round;

/// One measured figure.
#[derive(Debug, Clone, Serialize)]
pub struct BenchLine {
    /// The map's name.
    pub map: String,
    /// What was measured.
    pub what: String,
    /// Median time of one repetition, in microseconds.
    pub median_us: f64,
    /// Repetitions measured.
    pub reps: usize,
    /// Extra facts (sweeps, split between net and tabular work).
    pub note: String,
    /// Threads of the rayon pool it ran on (candle's kernels split into at most these).
    pub threads: usize,
}

impl BenchLine {
    /// A line for `world`: the median time of `reps` repetitions, measured on the current rayon
    /// pool (whose thread count it records).
    pub fn new(
        world: &World,
        what: impl Into<String>,
        median: Duration,
        reps: usize,
        note: String,
    ) -> Self {
        BenchLine {
            map: world.name.clone(),
            what: what.into(),
            median_us: us(median),
            reps,
            note,
            threads: rayon::current_num_threads(),
        }
    }
}

/// Median of `f`'s wall time over repetitions filling about `budget` (at least 5).
fn median_time(budget: Duration, mut f: impl FnMut()) -> (Duration, usize) {
    f(); // warm-up
    let mut times = Vec::new();
    let start = Instant::now();
    while times.len() < 5 || (start.elapsed() < budget && times.len() < 10_000) {
        let t = Instant::now();
        f();
        times.push(t.elapsed());
    }
    times.sort();
    (times[times.len() / 2], times.len())
}

fn us(d: Duration) -> f64 {
    d.as_secs_f64() * 1e6
}

/// The expert's path from the start to the goal; an error, not a panic, where it finds none.
fn expert_demo(world: &World) -> Result<crate::world::Trajectory, TrainError> {
    let mdp = &world.mdp;
    paths::shortest_path(mdp, mdp.start, &mdp.goals).ok_or_else(|| {
        TrainError::NoPath(format!(
            "map `{}`: the expert finds no path from the start to the goal",
            world.name
        ))
    })
}

/// The agent's subgoal suggestion (the bottleneck rule) after the expert's first
/// demonstration from the start: what `--subgoals suggested` adds to a run, once.
pub fn bench_suggest(world: &World, budget: Duration) -> Result<BenchLine, TrainError> {
    let demo = expert_demo(world)?;
    let demos = [demo];
    let mut found = 0;
    let (t, reps) = median_time(budget, || {
        found =
            crate::teach::suggest_subgoals(world, &demos, crate::teach::SuggestRule::Bottleneck)
                .len();
    });
    Ok(BenchLine::new(
        world,
        "suggest subgoals (bottleneck rule)",
        t,
        reps,
        format!(
            "{found} suggested along a {}-step demonstration",
            demos[0].len()
        ),
    ))
}

/// The tabular passes on `world`: cold soft VI, a warm soft VI after a small reward change,
/// and one visitation pass, for the reward after a short training on one expert demonstration.
pub fn bench_tabular(
    world: &World,
    cfg: &TrainConfig,
    budget: Duration,
) -> Result<Vec<BenchLine>, TrainError> {
    let demo = expert_demo(world)?;
    let mut trainer = Trainer::new(world, TrainConfig { iters: 10, ..*cfg }, 1)?;
    trainer.train_round(&world.mdp, std::slice::from_ref(&demo), &[], None, |_| {})?;
    let reward = trainer.reward().to_vec();
    // The first lines time the reference solver, the next the fast one on the same rewards.
    let mut bench = SolveBench {
        world,
        reward: &reward,
        pcfg: PlannerConfig {
            solver: Solver::Reference,
            ..cfg.planner
        },
        budget,
        flip: false,
        lines: Vec::new(),
    };
    let (mut planner, cold_reference, warm) = bench.reference();
    let mut fast = bench.fast(&mut planner, cold_reference, warm);
    bench.visitation(&mut planner, &mut fast, &demo);
    Ok(bench.lines)
}

/// [`bench_tabular`]'s soft VI and visitation timings on one reward, and the lines so far.
struct SolveBench<'a> {
    world: &'a World,
    reward: &'a [f64],
    /// The planner settings with the reference solver.
    pcfg: PlannerConfig,
    budget: Duration,
    /// Which of the two alternating rewards the next warm plan gets (carried from the
    /// reference's warm timing into the fast solver's).
    flip: bool,
    lines: Vec<BenchLine>,
}

impl SolveBench<'_> {
    /// The reward or the reward 1% larger, in turn, as consecutive training steps change it.
    fn next_reward(&mut self) -> Vec<f64> {
        self.flip = !self.flip;
        let k = if self.flip { 1.01 } else { 1.0 };
        self.reward.iter().map(|x| x * k).collect()
    }

    /// The reference solver's cold and warm plans; gives the warm planner and both times.
    fn reference(&mut self) -> (SoftPlanner, Duration, Duration) {
        let (world, pcfg) = (self.world, self.pcfg);
        let mdp = &world.mdp;
        let reward = self.reward;
        let mut sweeps = 0;
        let (cold, reps) = median_time(self.budget, || {
            let mut p = SoftPlanner::new(mdp, pcfg);
            sweeps = p.plan(mdp, reward).sweeps;
        });
        self.lines.push(BenchLine::new(
            world,
            "soft VI, cold start, reference solver",
            cold,
            reps,
            format!(
                "{sweeps} sweeps, {:.1} us/sweep",
                us(cold) / sweeps.max(1) as f64
            ),
        ));
        let mut planner = SoftPlanner::new(mdp, pcfg);
        planner.plan(mdp, reward);
        let (warm, reps) = median_time(self.budget, || {
            // Alternate between two rewards 1% apart, as consecutive training steps do.
            let r = self.next_reward();
            sweeps = planner.plan(mdp, &r).sweeps;
        });
        self.lines.push(BenchLine::new(
            world,
            "soft VI, warm start (reward changed 1%), reference solver",
            warm,
            reps,
            format!("{sweeps} sweeps"),
        ));
        (planner, cold, warm)
    }

    /// The fast solver (the default) on the same rewards, and how far its policy is from the
    /// reference `planner`'s; gives the warm fast planner.
    fn fast(
        &mut self,
        planner: &mut SoftPlanner,
        cold_reference: Duration,
        warm: Duration,
    ) -> SoftPlanner {
        let (world, pcfg) = (self.world, self.pcfg);
        let mdp = &world.mdp;
        let reward = self.reward;
        let (mut sweeps, mut backups) = (0, 0);
        let (cold, reps) = median_time(self.budget, || {
            let mut p = SoftPlanner::new(mdp, pcfg);
            p.set_solver(Solver::Fast);
            sweeps = p.plan(mdp, reward).sweeps;
            backups = p.backup_sweeps();
        });
        self.lines.push(BenchLine::new(
            world,
            "soft VI, cold start, fast solver",
            cold,
            reps,
            format!(
                "{sweeps} sweeps ({backups} with exponentials), {:.1} us/sweep; {:.1}x the reference",
                us(cold) / sweeps.max(1) as f64,
                us(cold_reference) / us(cold).max(1e-9)
            ),
        ));
        let mut fast = SoftPlanner::new(mdp, pcfg);
        fast.set_solver(Solver::Fast);
        fast.plan(mdp, reward);
        let (warm_fast, reps) = median_time(self.budget, || {
            let r = self.next_reward();
            sweeps = fast.plan(mdp, &r).sweeps;
            backups = fast.backup_sweeps();
        });
        let gap = fast
            .plan(mdp, reward)
            .policy
            .iter()
            .zip(&planner.plan(mdp, reward).policy)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        self.lines.push(BenchLine::new(
            world,
            "soft VI, warm start, fast solver",
            warm_fast,
            reps,
            format!(
                "{sweeps} sweeps ({backups} with exponentials); {:.1}x the reference; policy within {gap:.1e} of its",
                us(warm) / us(warm_fast).max(1e-9)
            ),
        ));
        fast
    }

    /// The visitation of the reference plan: the step-by-step pass, the reference's solve and
    /// the fast solver's (from the same sweep order), and how far the last is from the second.
    fn visitation(
        &mut self,
        planner: &mut SoftPlanner,
        fast: &mut SoftPlanner,
        demo: &crate::world::Trajectory,
    ) {
        let (world, pcfg) = (self.world, self.pcfg);
        let mdp = &world.mdp;
        let plan = planner.plan(mdp, self.reward);
        let stats = DemoStats::new(mdp, &pcfg, [demo]);
        let (svf, reps) = median_time(self.budget, || {
            std::hint::black_box(state_visitation(
                mdp,
                &plan.policy,
                &pcfg,
                &stats.p0,
                pcfg.svf_horizon(),
            ));
        });
        self.lines.push(BenchLine::new(
            world,
            "visitation, step-by-step forward pass",
            svf,
            reps,
            format!("horizon cap {}", pcfg.svf_horizon()),
        ));
        let (solve, reps) = median_time(self.budget, || {
            std::hint::black_box(planner.visitation(mdp, &plan, &stats.p0));
        });
        self.lines.push(BenchLine::new(
            world,
            "visitation, Gauss-Seidel solve, reference solver",
            solve,
            reps,
            format!(
                "{:.1}x faster than the forward pass",
                us(svf) / us(solve).max(1e-9)
            ),
        ));
        fast.plan(mdp, self.reward);
        let d = planner.visitation(mdp, &plan, &stats.p0);
        let (solve_fast, reps) = median_time(self.budget, || {
            std::hint::black_box(fast.visitation(mdp, &plan, &stats.p0));
        });
        let gap = fast
            .visitation(mdp, &plan, &stats.p0)
            .iter()
            .zip(&d)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        self.lines.push(BenchLine::new(
            world,
            "visitation, accelerated solve, fast solver",
            solve_fast,
            reps,
            format!(
                "{:.1}x the Gauss-Seidel solve; within {:.1e} of it (tolerance {:.1e} a sweep)",
                us(solve) / us(solve_fast).max(1e-9),
                gap,
                pcfg.svf_tol * stats.p0.iter().map(|x| x.abs()).sum::<f64>()
            ),
        ));
    }
}

/// The training-step line's name: the net, and the solver when it is not the default.
fn step_label(net: NetKind, solver: Solver) -> String {
    if solver.is_reference() {
        format!("IRLFF training step, {}, reference solver", net.name())
    } else {
        format!("IRLFF training step, {}", net.name())
    }
}

/// Full IRLFF training steps on `world` with `net` (any [`NetKind`], `tabular` included): one
/// expert demonstration and one failure (the start's first few greedy steps), median per step
/// and the net / tabular split. The learning rate is the map's, else the net's own
/// ([`NetKind::default_lr`]); the other settings come from `cfg`.
pub fn bench_train_step(
    world: &World,
    net: NetKind,
    cfg: &TrainConfig,
    steps: usize,
) -> Result<BenchLine, TrainError> {
    let mdp = &world.mdp;
    let demo = expert_demo(world)?;
    let mut failure = crate::world::Trajectory::at(mdp.start);
    for _ in 0..demo.len().min(10) {
        failure.push(mdp, 0);
    }
    let cfg = TrainConfig {
        net,
        iters: steps,
        lr: world.settings.lr.unwrap_or(net.default_lr()),
        ..*cfg
    };
    let t0 = Instant::now();
    let mut trainer = Trainer::new(world, cfg, 1)?;
    let build = t0.elapsed();
    let mut totals = Vec::new();
    let (mut net_t, mut tab_t) = (Duration::ZERO, Duration::ZERO);
    let mut sweeps = 0usize;
    let mut last = Instant::now();
    trainer.train_round(&world.mdp, &[demo], &[failure], None, |r| {
        totals.push(last.elapsed());
        last = Instant::now();
        net_t += r.net_time;
        tab_t += r.tabular_time;
        sweeps += r.sweeps;
    })?;
    // The first step pays for a cold value iteration: leave it out of the median.
    let mut steady: Vec<Duration> = totals.iter().skip(1).copied().collect();
    steady.sort();
    let median = steady.get(steady.len() / 2).copied().unwrap_or_default();
    let share = us(net_t) / (us(net_t) + us(tab_t)).max(1e-9);
    Ok(BenchLine::new(world, step_label(net, cfg.planner.solver), median, steady.len(), format!(
            "net {:.0}% ({:.0} us/step) / tabular {:.0}% of the time; {:.1} VI sweeps/step; build {:.0} ms",
            100.0 * share,
            us(net_t) / totals.len().max(1) as f64,
            100.0 * (1.0 - share),
            sweeps as f64 / totals.len().max(1) as f64,
            build.as_secs_f64() * 1e3
        )))
}

/// Process CPU time so far (user + system), the measure that a busy machine disturbs least.
#[cfg(unix)]
fn cpu_time() -> Duration {
    // SAFETY: getrusage only writes the struct it is given, which is zero-initialised here.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: a valid pointer to a rusage for the calling process.
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut usage) } != 0 {
        return Duration::ZERO;
    }
    let tv = |t: libc::timeval| Duration::new(t.tv_sec as u64, t.tv_usec as u32 * 1000);
    tv(usage.ru_utime) + tv(usage.ru_stime)
}

#[cfg(not(unix))]
fn cpu_time() -> Duration {
    Duration::ZERO
}

/// The state-cnn's net work in one training step (the forward over every state, then the
/// backward of `sum_s r(s) g(s)`), in its windowed form and in the reference form
/// ([`StateCnn::forward_reference`](crate::irl::net::state_cnn::StateCnn::forward_reference)), alternated `reps` times: one line per form (median wall
/// time, median CPU time in the note), the windowed one with the speed-up and its largest
/// reward difference from the reference over the reference's scale (as tests/state_cnn.rs).
pub fn bench_state_cnn_forms(world: &World, reps: usize) -> Result<Vec<BenchLine>, NetError> {
    use crate::irl::net::state_cnn::StateCnn;
    use crate::irl::net::{to_f64, NetOutput, NetShape, RewardNet};
    let device = candle_core::Device::Cpu;
    let net = StateCnn::new(world, NetShape::default(), &device)?;
    net.params().init(1)?;
    let n = world.mdp.n_states;
    let g: Vec<f32> = (0..n).map(|s| (s % 7) as f32 / 7.0 - 0.5).collect();
    let g = candle_core::Tensor::from_vec(g, n, &device)?;
    let step = |out: &NetOutput| -> Result<(), NetError> {
        (&out.reward * &g)?.sum_all()?.backward()?;
        Ok(())
    };
    let mut times = [Vec::new(), Vec::new()];
    let mut diff = 0f64;
    for _ in 0..reps.max(1) {
        for (form, t) in times.iter_mut().enumerate() {
            let (wall, cpu) = (Instant::now(), cpu_time());
            let out = if form == 0 {
                net.forward_reference(world, candle_core::DType::F32)?
            } else {
                net.forward()?
            };
            step(&out)?;
            t.push((wall.elapsed(), cpu_time().saturating_sub(cpu)));
            if form == 1 && diff == 0.0 {
                let want = to_f64(
                    &net.forward_reference(world, candle_core::DType::F32)?
                        .reward,
                )?;
                let got = to_f64(&out.reward)?;
                let scale = want.iter().fold(1f64, |m, x| m.max(x.abs()));
                diff = got
                    .iter()
                    .zip(&want)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
                    / scale;
            }
        }
    }
    let median = |v: &[(Duration, Duration)]| {
        let mut wall: Vec<Duration> = v.iter().map(|x| x.0).collect();
        let mut cpu: Vec<Duration> = v.iter().map(|x| x.1).collect();
        wall.sort();
        cpu.sort();
        (wall[wall.len() / 2], cpu[cpu.len() / 2])
    };
    let (ref_wall, ref_cpu) = median(&times[0]);
    let (win_wall, win_cpu) = median(&times[1]);
    Ok(vec![
        BenchLine::new(world, "state-cnn net fwd+bwd, reference form", ref_wall, times[0].len(), format!("cpu {:.0} us", us(ref_cpu))),
        BenchLine::new(world, "state-cnn net fwd+bwd, windowed (used)", win_wall, times[1].len(), format!(
                "cpu {:.0} us; {:.1}x wall, {:.1}x cpu faster; max |reward - reference| / max(1, |reference|) {diff:.1e}",
                us(win_cpu),
                us(ref_wall) / us(win_wall).max(1e-9),
                us(ref_cpu) / us(win_cpu).max(1e-9)
            )),
    ])
}

/// The map-fcn's net work in one training step, split into forward, backward (of
/// `sum_s r(s) g(s)`) and the Adam step, for the used (gather + matmul) form and the reference
/// ([`MapFcn::forward_reference`](crate::irl::net::map_fcn::MapFcn::forward_reference), candle's `conv2d`), alternated `reps` times: one line per
/// form, median of the whole in `median_us`, the parts' medians and CPU time in the note.
pub fn bench_map_fcn_forms(world: &World, reps: usize) -> Result<Vec<BenchLine>, NetError> {
    use crate::irl::net::map_fcn::MapFcn;
    use crate::irl::net::{NetShape, RewardNet};
    use candle_nn::{AdamW, Optimizer, ParamsAdamW};
    let device = candle_core::Device::Cpu;
    let net = MapFcn::new(world, NetShape::default(), &device)?;
    net.params().init(1)?;
    let n = world.mdp.n_states;
    let g: Vec<f32> = (0..n).map(|s| (s % 7) as f32 / 7.0 - 0.5).collect();
    let g = candle_core::Tensor::from_vec(g, n, &device)?;
    let mut opt = AdamW::new(
        net.params().varmap().all_vars(),
        ParamsAdamW {
            lr: 1e-4,
            weight_decay: 0.0,
            ..Default::default()
        },
    )?;
    // Per form: [forward, backward, optimiser, cpu of all three].
    let mut times: [Vec<[Duration; 4]>; 2] = [Vec::new(), Vec::new()];
    for rep in 0..=reps.max(1) {
        for (form, t) in times.iter_mut().enumerate() {
            let (start, cpu) = (Instant::now(), cpu_time());
            let out = if form == 0 {
                net.forward_reference()?
            } else {
                net.forward()?
            };
            let fwd = start.elapsed();
            let grads = (&out.reward * &g)?.sum_all()?.backward()?;
            let bwd = start.elapsed() - fwd;
            opt.step(&grads)?;
            let step = start.elapsed() - fwd - bwd;
            if rep > 0 {
                // The first repetition warms the allocator and caches.
                t.push([fwd, bwd, step, cpu_time().saturating_sub(cpu)]);
            }
        }
    }
    let median = |v: &[[Duration; 4]], i: usize| {
        let mut x: Vec<Duration> = v.iter().map(|a| a[i]).collect();
        x.sort();
        x[x.len() / 2]
    };
    let total = |v: &[[Duration; 4]]| {
        let mut x: Vec<Duration> = v.iter().map(|a| a[0] + a[1] + a[2]).collect();
        x.sort();
        x[x.len() / 2]
    };
    let line = |form: usize, what: &str, extra: String| {
        let v = &times[form];
        BenchLine::new(
            world,
            what,
            total(v),
            v.len(),
            format!(
                "forward {:.0} / backward {:.0} / Adam {:.0} us; cpu {:.0} us{extra}",
                us(median(v, 0)),
                us(median(v, 1)),
                us(median(v, 2)),
                us(median(v, 3))
            ),
        )
    };
    let speedup = us(total(&times[0])) / us(total(&times[1])).max(1e-9);
    Ok(vec![
        line(0, "map-fcn net fwd+bwd+Adam, reference form", String::new()),
        line(
            1,
            "map-fcn net fwd+bwd+Adam, gather+matmul (used)",
            format!("; {speedup:.1}x faster"),
        ),
    ])
}

/// Median time to draw one full frame of `world` at `w` x `h` with the heatmap on (a TestBackend,
/// so it measures the App's rendering, not the terminal's).
pub fn render_frame(world: &World, w: u16, h: u16) -> Duration {
    const N: usize = 31;
    let world = Arc::new(world.clone());
    let mut app = crate::tui::app::App::new(Arc::clone(&world), Method::HiIrl, 1, false);
    let reward: Vec<f64> = (0..world.mdp.n_states).map(|s| (s % 97) as f64).collect();
    app.set_reward(reward);
    app.set_heatmap(true);
    let _ = app.update(Event::Resize(w, h));
    let _ = app.update(Event::Worker(WorkerMsg::Progress {
        round: 0,
        iter: 1,
        iters: 60,
        nll: 1.0,
        lambda: 1000.0,
    }));
    let mut term = ratatui::Terminal::new(ratatui::backend::TestBackend::new(w, h))
        .unwrap_or_else(|e| match e {});
    let mut times = Vec::with_capacity(N);
    for _ in 0..N {
        let t = Instant::now();
        let _ = term.draw(|f| f.render_widget(&app, f.area()));
        times.push(t.elapsed());
    }
    times.sort_unstable();
    times[N / 2]
}
