//! The integration tests, one binary: each module is one area of the product.

mod support;

mod cli;
mod editor;
mod effort;
mod experiment;
mod house;
mod irl_tabular;
mod library;
mod map_fcn;
mod maps;
mod parking;
mod protocol;
mod reward_net;
mod sessions;
mod shard_fuzz;
mod state_cnn;
mod suggest;
mod tui;
mod tui_person;
mod tui_screens;
mod tui_themes;
