//! strata-core: the models of Cizeau, Makse & Stanley, "Mechanisms of granular spontaneous
//! stratification and segregation in two-dimensional silos", Phys. Rev. E 59, 4408 (1999).
//!
//! - [`lattice`]: the cellular automaton of section II;
//! - [`continuum`]: the surface-flow equations of sections III and IV;
//! - [`flow`]: what both share (species, regime, boundary, the error of a bad run
//!   description);
//! - [`analysis`]: layers, wavelength, segregation, the kink and a verdict, for both models;
//! - [`segregation`]: the segregation front of a continuum silo, and whether it settles;
//! - [`model`]: what a run driver needs of either model (the [`model::Model`] trait);
//! - [`theory`]: the analytical results of section V (steady state, kink, wavelength).
//!
//! Nothing here reads or writes files, draws, prints or parses command lines: run files,
//! sweep files, `summary.json` and `.npy` arrays are the `strata-files` crate's business,
//! runs, pictures and progress `strata-app`'s, the command line the `strata` binary's
//! (docs/architecture.md).

use std::ops::ControlFlow;

pub mod analysis;
pub mod continuum;
pub mod flow;
pub mod lattice;
pub mod model;
pub mod segregation;
pub mod theory;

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

/// Reading back numbers that may be NaN (a quantity with no value, such as the wavelength
/// of a pile without layers): a format without NaN stores it as a value left out (JSON's
/// `null`), which serde hands over as `None`, read here as NaN. No format is named: the
/// core says what a missing measure means, `strata-files` which format writes it.
pub mod nan_as_null {
    use serde::{Deserialize, Deserializer};

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }

    /// Numbers that may be NaN, if any (the thickness of each species' layers).
    pub mod some_list {
        use serde::{Deserialize, Deserializer};

        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<f64>>, D::Error> {
            let values = Option::<Vec<Option<f64>>>::deserialize(d)?;
            Ok(values.map(|v| v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect()))
        }
    }

    /// A number that may be NaN, if any.
    pub mod some {
        use serde::{Deserialize, Deserializer};

        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
            // A NaN was written as null: present but without a value.
            Ok(Some(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN)))
        }
    }

    /// Ten numbers, one per tenth of the slope, any of which may be NaN.
    pub mod tenths {
        use serde::{Deserialize, Deserializer, Serialize, Serializer};

        pub fn serialize<S: Serializer>(values: &[f64; 10], s: S) -> Result<S::Ok, S::Error> {
            values.serialize(s)
        }

        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 10], D::Error> {
            let values = <[Option<f64>; 10]>::deserialize(d)?;
            Ok(values.map(|v| v.unwrap_or(f64::NAN)))
        }
    }
}
