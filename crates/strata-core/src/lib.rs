//! strata-core: the models of Cizeau, Makse & Stanley, "Mechanisms of granular spontaneous
//! stratification and segregation in two-dimensional silos", Phys. Rev. E 59, 4408 (1999).
//!
//! - [`lattice`]: the cellular automaton of section II;
//! - [`continuum`]: the surface-flow equations of sections III and IV;
//! - [`analysis`]: layers, wavelength, segregation and a verdict, for both models;
//! - [`config`]: run files, parsed and then validated into typed run descriptions;
//! - [`npy`]: the NumPy writer for pile exports;
//! - [`theory`]: the analytical results of section V (steady state, kink, wavelength);
//! - [`sweep`]: parameter sweeps, expanded into validated runs.
//!
//! Nothing here draws, prints or parses command lines; the `strata` binary does that.

use std::ops::ControlFlow;

pub mod analysis;
pub mod config;
pub mod continuum;
pub mod flow;
pub mod lattice;
pub mod npy;
pub mod sweep;
pub mod theory;
mod toml_keys;

/// Something that looks at a model after every step: progress, frames, measurements.
pub trait Observer<Model> {
    /// Called after each step; `Break` ends the run.
    fn after_step(&mut self, model: &Model) -> ControlFlow<()>;
}

/// An observer that does nothing.
impl<Model> Observer<Model> for () {
    #[inline]
    fn after_step(&mut self, _: &Model) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}
