//! hiirl: Human-Interactive Inverse Reinforcement Learning (Pan et al., AAMAS 2018) as a library.
//!
//! `world` loads maps into tabular MDPs and holds the automated expert's shortest paths;
//! `irl` learns rewards from demonstrations (soft value iteration, visitation frequencies,
//! linear and deep MaxEnt IRL, IRL from failure); `threads` sizes candle's thread pools per use.

pub mod bench;
pub mod cpu;
pub mod irl;
pub mod report;
pub mod store;
pub mod teach;
pub mod threads;
pub mod tui;
pub mod world;
