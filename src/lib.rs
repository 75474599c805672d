//! hiirl: Human-Interactive Inverse Reinforcement Learning (Pan et al., AAMAS 2018) as a library.
//!
//! The layers, each importing only those above it in this list (ARCHITECTURE.md has the map;
//! `tests/house.rs` holds the order):
//! - [`cpu`] says which machine and build made a figure, and [`threads`] sizes candle's thread
//!   pools per use (leaves, importing nothing of the crate);
//! - [`world`] loads maps into tabular MDPs (through one way in, `world::map_file::MapSource`)
//!   and holds the automated expert's shortest paths;
//! - [`irl`] learns rewards from demonstrations (soft value iteration, visitation frequencies,
//!   linear and deep MaxEnt IRL, IRL from failure);
//! - [`teach`] is Algorithm 1 (HI-IRL and its baselines) as a state machine, its teachers, and
//!   runs of it to the end, alone or many at once;
//! - [`report`] draws figures and summaries; [`store`] saves and loads whole sessions;
//! - [`tui`] is the teaching terminal UI and the map editor;
//! - [`bench`](mod@bench) times the passes (a TUI frame among them).
//!
//! A run of HI-IRL with the automated expert on a bundled map:
//!
//! ```
//! use hiirl::irl::{irlff::TrainConfig, net::NetKind};
//! use hiirl::teach::{driver::Run, AutoExpert, Method, ProtocolConfig};
//!
//! let world = hiirl::world::map_file::load_world("maps/grid12.ron".as_ref())?;
//! let tcfg = TrainConfig::for_world_net(&world, NetKind::Tabular);
//! let mut run = Run::new(&world, Method::HiIrl, ProtocolConfig::for_world(&world), tcfg, 1)?;
//! run.run(&world, &mut AutoExpert, Some(2), &mut |_| {})?;
//! assert_eq!(run.protocol.curve().len(), 2);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod bench;
pub mod cpu;
pub mod irl;
pub mod report;
pub mod store;
pub mod teach;
pub mod threads;
pub mod tui;
pub mod world;
