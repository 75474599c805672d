//! HI-IRL against MaxEnt IRL on a bundled map through the library API: the automated expert
//! teaches both, and each prints its demonstration steps to the oracle and its final test cost.
//!
//! `cargo run --release --example hiirl_vs_maxent [MAP]` (default `maps/terrain16.ron`).

use hiirl::irl::irlff::TrainConfig;
use hiirl::irl::net::NetKind;
use hiirl::teach::driver::Run;
use hiirl::teach::{AutoExpert, Method, ProtocolConfig};
use hiirl::world::map_file::load_world;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or("maps/terrain16.ron".into());
    let world = load_world(std::path::Path::new(&path))?;
    // A tabular reward, so the example runs in seconds; NetKind::MapFcn is the default net.
    let tcfg = TrainConfig::for_world_net(&world, NetKind::Tabular);
    let pcfg = ProtocolConfig::for_world(&world);
    for method in [Method::HiIrl, Method::MaxEnt] {
        let mut run = Run::new(&world, method, pcfg, tcfg, 1)?;
        run.run(&world, &mut AutoExpert, None, &mut |_| {})?;
        let s = run.summary(&world);
        let (_, last) = s.cost_curve.last().copied().unwrap_or_default();
        let to_oracle = s
            .demo_steps_to_oracle
            .map_or("never".to_string(), |n| n.to_string());
        println!(
            "{:<7} demonstration steps to the oracle: {to_oracle:>5}; final test cost {last:.1} \
             (oracle {:.1}); {} partial demonstrations",
            method.name(),
            s.oracle_cost,
            s.requests
        );
    }
    Ok(())
}
