//! The person's wait in `teach`: the wall time of one teaching round, from Enter to the next
//! screen, measured as the TUI spends it (the training thread's round and plan, then the
//! protocol's evaluation, attempts and requests on the UI thread).

use super::{cpu_time, us, BenchLine};
use crate::irl::irlff::TrainConfig;
use crate::irl::net::NetKind;
use crate::teach::driver::{describe_need, Progress, Run, RunError};
use crate::teach::{Method, Need, ProtocolConfig, Teacher};
use crate::world::World;
use std::time::{Duration, Instant};

/// The first `rounds` teaching rounds of a fresh `teach` session on `world` with `net` (`None`:
/// the protocol's default net), the automated expert answering every request between them: the
/// median wall time of a round that trains (one after a new demonstration: what a person waits
/// for after Enter), with the slowest, the mean CPU time (what a loaded machine disturbs
/// least), the iterations and the net / tabular split in the note.
/// The settings are `teach`'s own (HI-IRL, seed 1, the map's settings, the default protocol).
pub fn bench_round(
    world: &World,
    net: Option<NetKind>,
    rounds: usize,
) -> Result<BenchLine, RunError> {
    let mut pcfg = ProtocolConfig::for_world(world);
    pcfg.ask = pcfg.protocol.default_ask();
    let net = net.unwrap_or(pcfg.protocol.default_net());
    let mut tcfg = TrainConfig::for_world_net(world, net);
    tcfg.act = pcfg.protocol.default_act();
    let mut run = Run::new(world, Method::HiIrl, pcfg, tcfg, 1)?;
    let mut teacher = run.take_teacher();
    let mut times = Vec::new();
    let mut cpu = Duration::ZERO;
    let (mut iters, mut net_t, mut tab_t) = (0usize, Duration::ZERO, Duration::ZERO);
    while times.len() < rounds.max(1) {
        match run.protocol.need() {
            Need::Done => break,
            Need::Train => {
                let steady = run.protocol.steady_round();
                let (t, c) = (Instant::now(), cpu_time());
                run.train(world, &mut |p| {
                    if let Progress::Iter { report, .. } = p {
                        iters += 1;
                        net_t += report.net_time;
                        tab_t += report.tabular_time;
                    }
                })?;
                if !steady {
                    times.push(t.elapsed());
                    cpu += cpu_time().saturating_sub(c);
                }
            }
            need => {
                let answer = teacher
                    .answer(world, &need)
                    .ok_or_else(|| RunError::Teacher(describe_need(world, &need)))?;
                run.protocol.answer(world, answer)?;
            }
        }
    }
    let n = times.len();
    let slowest = times.iter().max().copied().unwrap_or_default();
    times.sort();
    let median = times.get(n / 2).copied().unwrap_or_default();
    let train = us(net_t) + us(tab_t);
    let total: f64 = times.iter().map(|&t| us(t)).sum();
    Ok(BenchLine::new(
        world,
        format!("teaching round (the person's wait), {}", net.name()),
        median,
        n,
        format!(
            "slowest {:.2} s; cpu {:.2} s a round; {:.0} iterations a round; training steps {:.0}% of it (net {:.0}%, tabular {:.0}%), the plan, test and requests the rest",
            slowest.as_secs_f64(),
            cpu.as_secs_f64() / n.max(1) as f64,
            iters as f64 / n.max(1) as f64,
            100.0 * train / total.max(1e-9),
            100.0 * us(net_t) / total.max(1e-9),
            100.0 * us(tab_t) / total.max(1e-9),
        ),
    ))
}
