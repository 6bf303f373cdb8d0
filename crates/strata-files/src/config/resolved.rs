//! The resolved configuration: every key of a run with its value, defaults written out, as
//! `config.toml` and `summary.json` hold it and `strata check` prints it.

use super::*;

/// The resolved configuration as `config.toml` and `summary.json` hold it: every key of the
/// run file, defaults filled in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Resolved {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lattice: Option<ResolvedLattice>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub continuum: Option<ContinuumSpec>,
    pub stop: ResolvedStop,
    pub output: OutputOptions,
}

/// The `[lattice]` table, resolved: its keys as a run file writes them, `N1 .. NK` and
/// `s11 .. sKK` among them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ResolvedLattice {
    pub columns: usize,
    pub regime: Regime,
    pub species: usize,
    pub epsilon: u32,
    pub substrate: u32,
    pub boundary: Boundary,
    pub pouring: Pouring,
    pub seed: u64,
    pub slope_noise: u32,
    /// `N1 .. NK` and `s11 .. sKK`, by name.
    #[serde(flatten)]
    pub counts: std::collections::BTreeMap<String, u32>,
}

impl ResolvedLattice {
    pub(super) fn of(spec: &LatticeSpec) -> Self {
        let k = spec.pour.len();
        let mut counts = std::collections::BTreeMap::new();
        for (a, &n) in spec.pour.iter().enumerate() {
            counts.insert(lk::POUR[a].to_string(), n);
        }
        for (a, row) in spec.slopes.iter().enumerate() {
            for (b, &s) in row.iter().enumerate() {
                counts.insert(lk::SLOPES[a][b].to_string(), s);
            }
        }
        ResolvedLattice {
            columns: spec.columns,
            regime: spec.regime,
            species: k,
            epsilon: spec.epsilon,
            substrate: spec.substrate,
            boundary: spec.boundary,
            pouring: spec.pouring,
            seed: spec.seed,
            slope_noise: spec.slope_noise,
            counts,
        }
    }

    /// Grains poured per step, `N1 + ... + NK` (0 where a count is missing).
    pub fn flux(&self) -> u64 {
        lk::POUR[..self.species.min(lk::POUR.len())]
            .iter()
            .filter_map(|name| self.counts.get(*name))
            .map(|&n| u64::from(n))
            .sum()
    }
}

/// The `[stop]` table, resolved: the lattice's limits or the continuum's time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ResolvedStop {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_height: Option<u32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<f64>,
}
