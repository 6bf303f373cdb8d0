//! strata-app, the application: what the `strata` command and the Python module
//! (`python/`) share. Runs through one driver, kept in memory or written to their output
//! folders (`run`, `output`), `strata resume`, sweeps, the validation report, `analyze`
//! and `theory`, pictures and plots, progress, and the cancel token with the signals that
//! set it (`interrupt`).
//! The models are `strata-core`'s, the files `strata-files`'s; the command line itself is
//! the binary's (`src/main.rs`, `src/cli.rs`).

pub mod analyze;
pub mod interrupt;
pub mod output;
pub mod plots;
pub mod progress;
pub mod render;
pub mod run;
pub mod serve;
pub mod sweep;
pub mod theory;
pub mod validate;
