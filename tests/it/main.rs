//! The integration tests, in one binary (one link instead of many).

mod analysis;
mod architecture;
mod cli;
mod common;
mod config;
mod continuum;
mod driver;
mod everyday;
mod front;
mod fuzzed;
mod lattice;
mod plain_continuum;
mod reliability;
mod serve;
mod surface;
mod sweep;
mod sweep_examples;
mod theory;
mod validate;
