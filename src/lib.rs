//! hiirl: Human-Interactive Inverse Reinforcement Learning (Pan et al., AAMAS 2018) as a library.
//!
//! The layers, each importing only those above it in this list (ARCHITECTURE.md has the map;
//! `tests/house.rs` holds the order):
//! - [`choice`] reads and writes the named choices (`--net map-fcn`) without clap, [`cpu`] says
//!   which machine and build made a figure, and [`threads`] sizes candle's thread pools per use
//!   (leaves, importing nothing of the crate);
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
//! # A guide in five steps
//!
//! The names a researcher needs are re-exported here; everything else is reached through its
//! module.
//!
//! 1. **A world.** [`load_world`] reads any map hiirl reads (grids, terrain, the parking lot, or
//!    a plain table of next states, `Table(..)`); [`parse_world`] takes the text itself. A
//!    [`World`] is an [`Mdp`] (the next state of each state and action, the true entry costs,
//!    start and goals) and a [`Task`] beside it (the stars, test and training starts), with the
//!    picture they came from.
//! 2. **A reward learned from demonstrations.** A [`Trainer`] turns demonstrations (a
//!    [`Trajectory`] of state ids) and failures into a reward and a soft policy, one IRLFF
//!    round (Algorithm 2) at a time, over any [`Mdp`]; [`NetKind`] picks one of hiirl's reward
//!    models, or [`Trainer::new_with_net`] takes a [`RewardNet`] of your own.
//! 3. **The protocol.** [`Protocol`] is Algorithm 1 as a state machine: it says what it needs
//!    next ([`Need`]: a demonstration, the stars, a training round) and takes an [`Answer`].
//!    It reads a world as a [`Teachable`]: a [`World`], or an MDP and a task alone,
//!    `(&mdp, &task)`.
//! 4. **A teacher.** A [`Teacher`] answers the protocol's requests: the automated expert
//!    ([`AutoExpert`], shortest paths), a simulated imperfect person, or your own.
//! 5. **A whole run.** [`Run`] drives protocol, teacher and trainer to the end of a session and
//!    keeps the learning curve.
//!
//! A run of HI-IRL with the automated expert on a bundled map:
//!
//! ```
//! use hiirl::{load_world, AutoExpert, Method, NetKind, ProtocolConfig, Run, TrainConfig};
//!
//! let world = load_world("maps/grid12.ron".as_ref())?;
//! let tcfg = TrainConfig::for_world_net(&world, NetKind::Tabular);
//! let mut run = Run::new(&world, Method::HiIrl, ProtocolConfig::for_world(&world), tcfg, 1)?;
//! run.run(&world, &mut AutoExpert, Some(2), &mut |_| {})?;
//! assert_eq!(run.protocol.curve().len(), 2);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Features
//!
//! The learning core ([`world`], [`irl`], [`teach`], [`store`]) builds alone, with
//! `default-features = false`: no terminal, plotting or command-line crates. The default
//! features add `tui` (the teaching TUI and the map editor, and `bench`'s frame timing),
//! `report` (figures and summaries) and `cli` (clap's traits on the settings, for the binary).

#[cfg(feature = "tui")]
pub mod bench;
pub mod choice;
pub mod cpu;
pub mod irl;
#[cfg(feature = "report")]
pub mod report;
pub mod store;
pub mod teach;
pub mod threads;
#[cfg(feature = "tui")]
pub mod tui;
pub mod world;

pub use choice::Choice;
pub use irl::irlff::{TrainConfig, TrainError, Trainer};
pub use irl::net::{NetKind, RewardNet};
pub use irl::SoftPlan;
pub use teach::driver::Run;
pub use teach::{Answer, AutoExpert, Method, Need, Protocol, ProtocolConfig, Teacher};
pub use world::map_file::{load_world, parse_world, MapSource};
pub use world::{MapError, Mdp, StateId, Task, Teachable, Trajectory, World};
