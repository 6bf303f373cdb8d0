//! strata-core: the models of Cizeau, Makse & Stanley, "Mechanisms of granular spontaneous
//! stratification and segregation in two-dimensional silos", Phys. Rev. E 59, 4408 (1999).
//!
//! - [`lattice`]: the cellular automaton of section II;
//! - [`config`]: run files, parsed and then validated into typed run descriptions;
//! - [`npy`]: the NumPy writer for pile exports.
//!
//! Nothing here draws, prints or parses command lines; the `strata` binary does that.

pub mod config;
pub mod flow;
pub mod lattice;
pub mod npy;
