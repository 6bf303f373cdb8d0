//! What both models share: the two species, the flow regime, the right-hand boundary, and
//! the error of a run description that cannot be built.

use serde::{Deserialize, Serialize};

/// Index of the small species (species 1 of the paper) in per-species arrays.
pub const SMALL: usize = 0;
/// Index of the large species (species 2 of the paper).
pub const LARGE: usize = 1;

/// How rolling grains meet the surface (paper sections II and IV.B).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Regime {
    /// Every rolling grain touches the surface.
    Thin,
    /// Percolation: small rolling grains sink to the bottom of the flow and screen the
    /// large ones from the surface. In the lattice, a packet's large grains are screened
    /// when it held at least `epsilon` small grains at the start of the step (`r1 >=
    /// epsilon`; `epsilon = 0` screens always); in the continuum model, where the rolling
    /// thickness of small grains exceeds `epsilon` (`R1 > epsilon`). The paper's
    /// main case, and the default.
    #[default]
    Thick,
}

/// What stands at the downhill end of the system.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Boundary {
    /// A silo wall: every rolling grain that reaches it is captured there (the default).
    #[default]
    Wall,
    /// A free edge: rolling grains that pass the last column leave as outflow.
    Open,
}

/// Why a run description cannot be built: the key of the `[lattice]`, `[continuum]` or
/// `[stop]` table at fault, and what is wrong with it.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("`{key}` {message}")]
pub struct InvalidParams {
    pub key: &'static str,
    pub message: String,
}

/// A model state read back (from a checkpoint) that does not fit its own parameters: what
/// does not fit.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the saved model state does not fit its parameters: {0}")]
pub struct InvalidState(pub String);

/// `Err(InvalidState)` naming `what` unless `ok`.
pub(crate) fn require(ok: bool, what: &str) -> Result<(), InvalidState> {
    if ok {
        Ok(())
    } else {
        Err(InvalidState(what.to_string()))
    }
}

impl InvalidParams {
    pub fn new(key: &'static str, message: impl Into<String>) -> Self {
        InvalidParams {
            key,
            message: message.into(),
        }
    }
}
