//! What the paper measures on a pile, computed the same way for both models: the layers
//! crossed by vertical lines through the middle of the pile (their number and the layer-pair
//! thickness, the paper's `lambda`, measured vertically), the segregation profile along
//! the slope, and a verdict. A lattice pile of `K > 2` species is measured the same way,
//! its layer pairs becoming repeats of the sequence of `K` layers (triplets for three
//! species). Definitions: docs/analysis.md.

use serde::{Deserialize, Serialize};

use std::ops::ControlFlow;

use crate::continuum::deposit::{Deposit, Layer};
use crate::continuum::{Continuum, ContinuumParams, ContinuumStop};
use crate::lattice::{Cell, Lattice, LatticeParams, LatticeStop, Pile};
use crate::nan_as_null;
use crate::Observer;

/// Layers thinner than this fraction of the mean layer-pair thickness, or of the pile's
/// length scale if that is larger, are streaks, not layers: they are merged into the layers
/// around them.
pub const STREAK: f64 = 0.1;
/// Where the lines perpendicular to the layers start, as fractions of the pile's extent
/// from the pouring point.
pub const VERTICALS: [f64; 4] = [0.3, 0.4, 0.5, 0.6];
/// A tenth of the slope is layered when its verticals cross at least this many complete
/// layer pairs on average.
pub const BAND_PAIRS: f64 = 1.0;
/// A pile is stratified when its layered band covers at least this fraction of its
/// extent; a narrower band makes it banded.
pub const STRATIFIED_SPAN: f64 = 0.5;
/// A stratified or banded pile's run shows at least this many climbs of the kink.
pub const STRATIFIED_CLIMBS: usize = 1;
/// A pile without layers is segregated when its segregation index is at least this.
pub const SEGREGATED_INDEX: f64 = 0.5;
/// A layer is a run where one species is the majority beyond this dead band about
/// `phi1 = 1/2`: small-rich above `1/2 + MAJORITY_BAND`, large-rich below
/// `1/2 - MAJORITY_BAND`; a slice inside the band belongs to the run below it. A mixture
/// that never changes its majority species is modulated, not layered.
pub const MAJORITY_BAND: f64 = 0.1;

/// A vertical line through the static pile, bottom first: `(species, thickness)` runs,
/// species from 0 (the smallest). For two species, 0 is a small-rich run and 1 a
/// large-rich one.
pub type Vertical = Vec<(u8, f64)>;

/// The layers of one pile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Layering {
    /// Mean number of complete layer pairs (a small-rich layer and the large-rich layer on
    /// it, neither the first nor the last run of the vertical) per vertical. With `K`
    /// species, complete repeats: `K` consecutive layers, the first of species 1, holding
    /// every species once (triplets for three species).
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub layer_pairs: f64,
    /// Mean thickness of a layer pair (of a repeat), measured vertically (NaN without).
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub wavelength: f64,
    /// Standard deviation of the pair thicknesses.
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub wavelength_spread: f64,
    /// Mean thickness of the small-rich and of the large-rich layers of the pairs (of the
    /// smallest and of the largest species' layers of the repeats).
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub small_thickness: f64,
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub large_thickness: f64,
    /// Three or more species only: the order of the layers of the most common repeat,
    /// bottom first, as species numbers from 1 (`[1, 2, 3]`: small, medium, large); empty
    /// without repeats.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub order: Option<Vec<u8>>,
    /// Three or more species only: the fraction of the repeats whose layers are in that
    /// order.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan_as_null::some::deserialize"
    )]
    pub order_share: Option<f64>,
    /// Three or more species only: the mean thickness of each species' layer in the
    /// repeats, species 1 first.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan_as_null::some_list::deserialize"
    )]
    pub species_thickness: Option<Vec<f64>>,
}

/// How the species are spread along the slope.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Segregation {
    /// Fraction of small grains in each column of the static pile (NaN where empty).
    #[serde(skip)]
    pub phi1: Vec<f64>,
    /// Centres of mass of the small and of the large static grains (of the smallest and
    /// the largest species), in columns or units of length from the pouring point.
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub small_centre: f64,
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub large_centre: f64,
    /// 0 when every column holds the pile's mean composition, 1 when every column holds one
    /// species only: `sum_x w(x) |phi1(x) - mean| / (2 mean (1 - mean))`, `w` the column's
    /// share of the pile; with `K` species, `sum_x w(x) (1/2) sum_a |phi_a(x) - mean_a| /
    /// (1 - sum_a mean_a^2)`, which is the same for two.
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub index: f64,
    /// The width of the mixed region of the surface: the length along the slope of the
    /// columns from the first whose surface is large-rich (`phi1 < 0.5`) to the last whose
    /// surface is small-rich, and of those whose surface is a mixture (`0.1 < phi1 < 0.9`).
    /// About one cell for a cleanly segregated pile; most of the pile for a stratified one.
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub mixed_width: f64,
}

/// Slopes of the surface (cells per column, or tangents), to compare with the repose
/// slopes `s_ab` or angles `theta_ab` of the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Repose {
    /// Mean slope over the middle of the pile (10% to 90% of its extent).
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub mean: f64,
    /// Mean slope where the surface is small grains, and where it is large grains.
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub small_surface: f64,
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub large_surface: f64,
}

/// The verdict on a pile.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// Layer pairs over at least [`STRATIFIED_SPAN`] of the pile, laid by a climbing kink.
    Stratified,
    /// Layer pairs over a narrower band of the slope only (see [`Profile::layered_band`]),
    /// laid by a climbing kink; segregated or modulated elsewhere.
    Banded,
    /// No layers, and a segregation index of at least [`SEGREGATED_INDEX`].
    Segregated,
    Mixed,
}

impl Verdict {
    /// Whether the pile has layers laid by the kink, over all of it or over a band.
    pub fn is_layered(self) -> bool {
        matches!(self, Verdict::Stratified | Verdict::Banded)
    }

    /// The word `summary.json` uses.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Stratified => "stratified",
            Verdict::Banded => "banded",
            Verdict::Segregated => "segregated",
            Verdict::Mixed => "mixed",
        }
    }
}

/// A stretch of the slope, as fractions of `L` from the pouring point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Band {
    pub from: f64,
    pub to: f64,
}

/// The pile tenth by tenth along the slope (tenths of `L`, the first at the pouring point).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    /// The deposit's mean `phi1` in each tenth (NaN where it holds nothing).
    #[serde(with = "nan_as_null::tenths")]
    pub phi1_by_tenth: [f64; 10],
    /// Complete layer pairs per vertical in each tenth.
    #[serde(with = "nan_as_null::tenths")]
    pub pairs_by_tenth: [f64; 10],
    /// How much the composition swings along the verticals of each tenth: half the range
    /// from the 10th to the 90th percentile of `phi1`, at the resolution of the layering
    /// (0 for a uniform mixture; up to 1/2 for pure layers). Beside a layer count of 0 it
    /// says how strongly a mixture is modulated.
    #[serde(with = "nan_as_null::tenths")]
    pub modulation_by_tenth: [f64; 10],
    /// The longest stretch of consecutive tenths whose verticals cross at least
    /// [`BAND_PAIRS`] complete layer pairs on average (`None`: no layers).
    pub layered_band: Option<Band>,
}

/// Everything measured on a pile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Analysis {
    pub verdict: Verdict,
    #[serde(flatten)]
    pub layering: Layering,
    /// The same along lines perpendicular to the mean surface, from the surface at the
    /// verticals' positions into the pile: thicknesses perpendicular to the layers.
    pub perpendicular: Layering,
    #[serde(flatten)]
    pub profile: Profile,
    pub segregation: Segregation,
    pub repose: Repose,
    /// The fraction of `L` the pile extends over (1 in a silo).
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub extent: f64,
}

impl Analysis {
    /// The verdict once the kink of the pile's run is known (see [`verdict`]).
    pub fn confirm_with(&mut self, kink: &Kink) {
        self.verdict = verdict(
            &self.profile,
            self.extent,
            &self.segregation,
            Some(kink.climbs.len()),
        );
    }
}

/// The slopes of a surface of heights `h` (cells of width `dx`) and composition `surface`
/// (small-rich where `phi1 >= 0.5`).
pub fn repose(h: &[f64], surface: &[f64], dx: f64) -> Repose {
    let extent = extent(h.iter().copied());
    let (a, b) = (
        extent / 10,
        (extent * 9 / 10).min(h.len().saturating_sub(1)),
    );
    let slopes = |want: Option<bool>| {
        mean(
            (a..b)
                .filter(|&i| want.is_none_or(|w| (surface[i] >= 0.5) == w))
                .map(|i| (h[i] - h[i + 1]) / dx),
        )
    };
    Repose {
        mean: slopes(None),
        small_surface: slopes(Some(true)),
        large_surface: slopes(Some(false)),
    }
}

/// The streak threshold of some verticals through a pile of length scale `scale` (a grain
/// for the lattice; the inflow thickness `R^0` for the continuum model, below which eq.
/// (48, conser), `lambda = R^0 (v + v_up)/v_up`, allows no layer pair): [`STREAK`] times the
/// larger of `scale` and the mean pair thickness before streaks are removed.
pub fn streak_of(verticals: &[Vertical], scale: f64, species: usize) -> f64 {
    let first = repeats_of(verticals, 0.0, species);
    let pair = mean(first.iter().map(|r| r.iter().map(|l| l.1).sum()));
    STREAK * pair.max(scale).max(0.0)
}

/// Layer statistics of some verticals through a pile of `species` species, runs thinner
/// than `streak` removed.
pub fn layering(verticals: &[Vertical], streak: f64, species: usize) -> Layering {
    let repeats = repeats_of(verticals, streak, species);
    let thickness: Vec<f64> = repeats
        .iter()
        .map(|r| r.iter().map(|l| l.1).sum())
        .collect();
    let wavelength = mean(thickness.iter().copied());
    let spread = mean(thickness.iter().map(|t| (t - wavelength).powi(2))).sqrt();
    let of_species = |a: usize| {
        mean(
            repeats
                .iter()
                .flat_map(|r| r.iter().filter(|l| usize::from(l.0) == a).map(|l| l.1)),
        )
    };
    let (mut order, mut order_share, mut species_thickness) = (None, None, None);
    if species > 2 {
        // The most common order (the first seen of equals).
        let mut orders: Vec<(Vec<u8>, usize)> = Vec::new();
        for r in &repeats {
            let labels: Vec<u8> = r.iter().map(|l| l.0 + 1).collect();
            match orders.iter_mut().find(|(o, _)| *o == labels) {
                Some((_, n)) => *n += 1,
                None => orders.push((labels, 1)),
            }
        }
        let best = orders
            .iter()
            .fold(None, |best: Option<&(Vec<u8>, usize)>, o| {
                if best.is_none_or(|b| o.1 > b.1) {
                    Some(o)
                } else {
                    best
                }
            });
        order = Some(best.map(|b| b.0.clone()).unwrap_or_default());
        order_share = Some(best.map_or(f64::NAN, |b| b.1 as f64 / repeats.len() as f64));
        species_thickness = Some((0..species).map(of_species).collect());
    }
    Layering {
        layer_pairs: repeats.len() as f64 / verticals.len().max(1) as f64,
        wavelength,
        wavelength_spread: spread,
        small_thickness: of_species(0),
        large_thickness: of_species(species - 1),
        order,
        order_share,
        species_thickness,
    }
}

/// The complete repeats of verticals through a pile of `species` species, after removing
/// the streaks thinner than `streak`.
fn repeats_of(verticals: &[Vertical], streak: f64, species: usize) -> Vec<Vertical> {
    verticals
        .iter()
        .flat_map(|v| complete_repeats(&without_streaks(v, streak), species))
        .collect()
}

/// The complete repeats of one vertical's runs through a pile of `species` species: runs
/// of every species once, consecutive, the first of species 0, none of them the first or
/// the last run (cut by the floor and the surface). For two species, a small-rich run and
/// the large-rich run on it: a layer pair.
fn complete_repeats(runs: &[(u8, f64)], species: usize) -> Vec<Vertical> {
    if runs.len() < species + 2 {
        return Vec::new();
    }
    runs[1..runs.len() - 1]
        .windows(species)
        .filter(|w| {
            w[0].0 == 0
                && (0..species).all(|a| w.iter().filter(|l| usize::from(l.0) == a).count() == 1)
        })
        .map(<[(u8, f64)]>::to_vec)
        .collect()
}

/// The runs of a vertical, with the streaks removed: the thinnest run under `streak`
/// thickness goes, and so on until no run is that thin. A run between two runs of one
/// species joins them into one (with two species, always); between runs of two different
/// species it joins the thicker of them (the lower of equals); the first and the last run
/// join their only neighbour. A layer broken by thin dips stays one layer.
///
/// The runs are a linked list and the candidates a heap (thinnest first, the lowest of
/// equals first), so a mixed column of many thin runs costs `k log k`, not `k^2`.
fn without_streaks(vertical: &[(u8, f64)], streak: f64) -> Vertical {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let mut runs: Vertical = Vec::new();
    for &(species, thickness) in vertical {
        match runs.last_mut() {
            Some(last) if last.0 == species => last.1 += thickness,
            _ => runs.push((species, thickness)),
        }
    }
    let n = runs.len();
    let (mut prev, mut next): (Vec<usize>, Vec<usize>) = (
        (0..n).map(|i| i.wrapping_sub(1)).collect(),
        (1..=n).collect(),
    );
    let mut alive = vec![true; n];
    let mut left = n;
    // Thicknesses are positive: their bits order them as numbers do.
    let mut heap: BinaryHeap<Reverse<(u64, usize)>> = runs
        .iter()
        .enumerate()
        .filter(|(_, r)| r.1 < streak)
        .map(|(i, r)| Reverse((r.1.to_bits(), i)))
        .collect();
    while left > 1 {
        let Some(Reverse((bits, i))) = heap.pop() else {
            break;
        };
        if !alive[i] || runs[i].1.to_bits() != bits {
            continue;
        }
        let thickness = runs[i].1;
        alive[i] = false;
        left -= 1;
        let (p, q) = (prev[i], next[i]);
        let grown = if p >= n {
            // The first run: it joins the run above it.
            runs[q].1 += thickness;
            prev[q] = p;
            q
        } else if q >= n {
            // The last run: it joins the run below it.
            runs[p].1 += thickness;
            next[p] = q;
            p
        } else if runs[p].0 == runs[q].0 {
            // A run between two of one species: the three join into the one below.
            runs[p].1 += thickness + runs[q].1;
            alive[q] = false;
            left -= 1;
            let after = next[q];
            next[p] = after;
            if after < n {
                prev[after] = p;
            }
            p
        } else if runs[q].1 > runs[p].1 {
            // Between two species: it joins the thicker neighbour.
            runs[q].1 += thickness;
            prev[q] = p;
            next[p] = q;
            q
        } else {
            runs[p].1 += thickness;
            next[p] = q;
            prev[q] = p;
            p
        };
        if runs[grown].1 < streak {
            heap.push(Reverse((runs[grown].1.to_bits(), grown)));
        }
    }
    runs.into_iter()
        .zip(alive)
        .filter_map(|(run, alive)| alive.then_some(run))
        .collect()
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        sum / n as f64
    }
}

/// The segregation profile from the amounts of static grains of each species per column
/// (`amounts[a][i]`, the smallest species first) and the composition of each column's
/// surface (its fraction of the smallest species).
pub fn segregation(amounts: &[Vec<f64>], surface: &[f64], dx: f64) -> Segregation {
    let (small, large) = (&amounts[0], &amounts[amounts.len() - 1]);
    let columns = small.len();
    let column_total: Vec<f64> = (0..columns)
        .map(|i| amounts.iter().map(|a| a[i]).sum())
        .collect();
    let total: f64 = column_total.iter().sum();
    let centre = |amounts: &[f64]| {
        let sum: f64 = amounts.iter().sum();
        let moment: f64 = amounts
            .iter()
            .enumerate()
            .map(|(i, a)| (i as f64 + 0.5) * dx * a)
            .sum();
        moment / sum
    };
    let fraction = |a: &[f64], i: usize| {
        if column_total[i] > 0.0 {
            a[i] / column_total[i]
        } else {
            f64::NAN
        }
    };
    let phi1: Vec<f64> = (0..columns).map(|i| fraction(small, i)).collect();
    let means: Vec<f64> = amounts
        .iter()
        .map(|a| a.iter().sum::<f64>() / total)
        .collect();
    let spread: f64 = (0..columns)
        .filter(|&i| column_total[i] > 0.0)
        .map(|i| {
            let off: f64 = amounts
                .iter()
                .zip(&means)
                .map(|(a, m)| (fraction(a, i) - m).abs())
                .sum();
            column_total[i] / total * 0.5 * off
        })
        .sum();
    let diversity = 1.0 - means.iter().map(|m| m * m).sum::<f64>();
    let index = if diversity > 1e-12 {
        spread / diversity
    } else {
        0.0
    };
    let extent = extent(column_total.iter().copied());
    let surface = &surface[..extent.min(surface.len())];
    let first_large = surface.iter().position(|&p| p < 0.5);
    let last_small = surface.iter().rposition(|&p| p >= 0.5);
    let interleaved = match (first_large, last_small) {
        (Some(a), Some(b)) if b >= a => a..b + 1,
        _ => 0..0,
    };
    let mixed = (0..surface.len())
        .filter(|i| interleaved.contains(i) || (surface[*i] > 0.1 && surface[*i] < 0.9))
        .count();
    Segregation {
        phi1,
        small_centre: centre(small),
        large_centre: centre(large),
        index,
        mixed_width: mixed as f64 * dx,
    }
}

/// The verdict from the layered band and the segregation, and, where the run's front was
/// recorded, the number of climbs of its kink: stratified when the band covers at least
/// [`STRATIFIED_SPAN`] of the pile's extent (a fraction `extent` of `L`), banded when it
/// is narrower, laid by a kink that climbed at least [`STRATIFIED_CLIMBS`] times (section
/// II.B, Fig. 4: the layers of stratification are laid by the kink; without one, stripes
/// are the texture of a mixed region).
pub fn verdict(
    profile: &Profile,
    extent: f64,
    segregation: &Segregation,
    climbs: Option<usize>,
) -> Verdict {
    let laid_by_kink = climbs.is_none_or(|n| n >= STRATIFIED_CLIMBS);
    match profile.layered_band {
        Some(band) if laid_by_kink => {
            if band.to - band.from >= STRATIFIED_SPAN * extent - 1e-9 {
                Verdict::Stratified
            } else {
                Verdict::Banded
            }
        }
        _ if segregation.index >= SEGREGATED_INDEX => Verdict::Segregated,
        _ => Verdict::Mixed,
    }
}

/// The columns the perpendicular lines start above: fractions [`VERTICALS`] of the extent
/// of the pile (the columns holding more than the lowest column does, plus one).
fn vertical_columns(heights: impl Iterator<Item = f64> + Clone) -> Vec<usize> {
    let columns = heights.clone().count();
    let extent = extent(heights);
    VERTICALS
        .iter()
        .map(|f| (f * extent as f64) as usize)
        .filter(|&i| i < columns)
        .collect()
}

/// Whether a slice of composition `phi1` is small-rich, the slice below it having been
/// `below`: beyond the dead band of [`MAJORITY_BAND`] the majority species decides; inside
/// it the slice belongs to the run below it (the first slice of a column to its majority).
fn small_rich(phi1: f64, below: Option<bool>) -> bool {
    if phi1 > 0.5 + MAJORITY_BAND {
        true
    } else if phi1 < 0.5 - MAJORITY_BAND {
        false
    } else {
        below.unwrap_or(phi1 >= 0.5)
    }
}

/// The runs of a vertical of two species from the compositions `phi1` of its slices,
/// bottom first, each `thickness` thick: small-rich (0) and large-rich (1) runs.
fn vertical(slices: impl Iterator<Item = (f64, f64)>) -> Vertical {
    let mut below = None;
    runs(slices.map(|(phi1, thickness)| {
        let small = small_rich(phi1, below);
        below = Some(small);
        (u8::from(!small), thickness)
    }))
}

/// Slices `(species, thickness)`, bottom first, joined into runs of one species.
fn runs(slices: impl Iterator<Item = (u8, f64)>) -> Vertical {
    let mut runs: Vertical = Vec::new();
    for (species, thickness) in slices {
        match runs.last_mut() {
            Some(last) if last.0 == species => last.1 += thickness,
            _ => runs.push((species, thickness)),
        }
    }
    runs
}

/// The swing of the compositions of a vertical's slices (thickness-weighted): half the
/// range from the 10th to the 90th percentile, leaving out the first and the last slice
/// (cut by the floor and the surface); NaN with fewer than three slices.
fn modulation(slices: &[(f64, f64)]) -> f64 {
    if slices.len() < 3 {
        return f64::NAN;
    }
    let mut inner: Vec<(f64, f64)> = slices[1..slices.len() - 1].to_vec();
    inner.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = inner.iter().map(|s| s.1).sum();
    let at = |q: f64| {
        let mut seen = 0.0;
        for &(phi1, thickness) in &inner {
            seen += thickness;
            if seen >= q * total {
                return phi1;
            }
        }
        inner[inner.len() - 1].0
    };
    0.5 * (at(0.9) - at(0.1))
}

/// Which tenth of `L` column `i` of `columns` is in.
fn tenth(i: usize, columns: usize) -> usize {
    (i * 10 / columns.max(1)).min(9)
}

/// What the analysis reads of a pile, column by column: the slices of each column
/// (`(phi1, thickness)`, bottom first) and its vertical (its runs of one species, or of
/// one majority), the amounts of each species, the height and the surface's composition;
/// the width `dx` of a column and the streak rule's length scale `scale` (see
/// [`streak_of`]).
struct ColumnData {
    slices: Vec<Vec<(f64, f64)>>,
    verticals: Vec<Vertical>,
    /// `amounts[a][i]`: species `a` in column `i`.
    amounts: Vec<Vec<f64>>,
    h: Vec<f64>,
    /// The composition of each column's surface.
    surface: Vec<f64>,
    dx: f64,
    scale: f64,
}

/// Everything but the verdict's confirmation by the kink: the layers over the layered band
/// (over the whole pile when there is none, with no wavelength), those along the
/// `perpendicular` lines, the profile by tenths, the segregation and the slopes.
fn analyse(columns: ColumnData, perpendicular: Vec<Vertical>) -> Analysis {
    let n = columns.h.len();
    let k = columns.amounts.len();
    let reach = extent(columns.h.iter().copied()).max(1).min(n);
    let verticals = &columns.verticals[..reach];
    // The streak rule's pair thickness, from all the verticals.
    let streak = streak_of(verticals, columns.scale, k);
    let mut pairs_by_tenth = [f64::NAN; 10];
    let mut modulation_by_tenth = [f64::NAN; 10];
    let mut phi1_by_tenth = [f64::NAN; 10];
    for t in 0..10 {
        let here: Vec<usize> = (0..reach).filter(|&i| tenth(i, n) == t).collect();
        if !here.is_empty() {
            let count: usize = here
                .iter()
                .map(|&i| complete_repeats(&without_streaks(&verticals[i], streak), k).len())
                .sum();
            pairs_by_tenth[t] = count as f64 / here.len() as f64;
            modulation_by_tenth[t] = mean(
                here.iter()
                    .map(|&i| modulation(&columns.slices[i]))
                    .filter(|m| !m.is_nan()),
            );
        }
        let all: Vec<usize> = (0..n).filter(|&i| tenth(i, n) == t).collect();
        let small: f64 = all.iter().map(|&i| columns.amounts[0][i]).sum();
        let total: f64 = all
            .iter()
            .flat_map(|&i| columns.amounts.iter().map(move |a| a[i]))
            .sum();
        if total > 0.0 {
            phi1_by_tenth[t] = small / total;
        }
    }
    // The longest run of layered tenths.
    let mut layered_band = None;
    let mut best = 0;
    let mut start = None;
    let layered = pairs_by_tenth
        .iter()
        .map(|p| *p >= BAND_PAIRS)
        .chain([false]);
    for (t, layered) in layered.enumerate() {
        match (layered, start) {
            (true, None) => start = Some(t),
            (false, Some(a)) => {
                if t - a > best {
                    best = t - a;
                    layered_band = Some(Band {
                        from: a as f64 / 10.0,
                        to: t as f64 / 10.0,
                    });
                }
                start = None;
            }
            _ => {}
        }
    }
    let mut layering = match layered_band {
        Some(band) => {
            let inside: Vec<Vertical> = (0..reach)
                .filter(|&i| {
                    let x = tenth(i, n) as f64 / 10.0;
                    x >= band.from - 1e-9 && x < band.to - 1e-9
                })
                .map(|i| verticals[i].clone())
                .collect();
            self::layering(&inside, streak, k)
        }
        None => self::layering(verticals, streak, k),
    };
    if layered_band.is_none() {
        // No layers: whatever pairs a few verticals cross are no wavelength of the pile.
        layering.wavelength = f64::NAN;
        layering.wavelength_spread = f64::NAN;
    }
    let profile = Profile {
        phi1_by_tenth,
        pairs_by_tenth,
        modulation_by_tenth,
        layered_band,
    };
    let segregation = segregation(&columns.amounts, &columns.surface, columns.dx);
    let repose = repose(&columns.h, &columns.surface, columns.dx);
    let extent = reach as f64 / n as f64;
    Analysis {
        verdict: verdict(&profile, extent, &segregation, None),
        layering,
        perpendicular: self::layering(
            &perpendicular,
            streak_of(&perpendicular, columns.scale, k),
            k,
        ),
        profile,
        segregation,
        repose,
        extent,
    }
}

/// Why an array read back (`pile.npy`, `deposit.npy`, an array from Python) holds no pile
/// to measure: the analysis of nothing would read "mixed", as if that were a finding.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RasterError {
    #[error("the pile is empty: no grains")]
    NoGrains,
    /// Codes above `K + 1`; `at_most` where `K` was not given but read off the raster, as
    /// many species as a pile may hold.
    #[error(
        "{} outside the {species} species{} (0 empty, 1..K species, K+1 substrate)",
        codes(*.low, *.high),
        if *.at_most { " a pile may hold" } else { "" }
    )]
    Codes {
        low: u8,
        high: u8,
        species: usize,
        at_most: bool,
    },
    #[error("the deposit holds no finite value")]
    NoDeposit,
    /// Grains or deposit only above an empty bottom row, which reads as nothing.
    #[error(
        "nothing rests on row 0, the bottom: each column is read from row 0 up to its first \
         {until} (is the array upside down?)"
    )]
    Floating { until: &'static str },
}

/// "code 9 lies", "codes 7..9 lie".
fn codes(low: u8, high: u8) -> String {
    if low == high {
        format!("code {low} lies")
    } else {
        format!("codes {low}..{high} lie")
    }
}

/// A `pile.npy` raster (row-major `[rows, columns]`, row 0 the bottom) as the pile of a run
/// of `species` species, or with none given (a raster alone) of as many as its largest code
/// says ([`Pile::species_in`]); refused where it holds a code no cell has or no grain.
pub fn pile_of_raster(
    rows: usize,
    columns: usize,
    cells: &[u8],
    species: Option<usize>,
) -> Result<Pile, RasterError> {
    let k = species.unwrap_or_else(|| Pile::species_in(cells));
    let outside = cells.iter().copied().filter(|&c| usize::from(c) > k + 1);
    if let Some((low, high)) = outside.fold(None, |range: Option<(u8, u8)>, c| {
        Some(range.map_or((c, c), |(a, b)| (a.min(c), b.max(c))))
    }) {
        return Err(RasterError::Codes {
            low,
            high,
            species: k,
            at_most: species.is_none(),
        });
    }
    if !cells.iter().any(|&c| c >= 1 && usize::from(c) <= k) {
        return Err(RasterError::NoGrains);
    }
    let pile = Pile::from_raster(rows, columns, cells, k);
    if pile.census()[1..=k].iter().all(|&n| n == 0) {
        return Err(RasterError::Floating {
            until: "empty cell (0)",
        });
    }
    Ok(pile)
}

/// A `deposit.npy` raster (row-major `[rows, cells]`, row 0 the bottom, `phi1` in rows of
/// height `dz`, NaN above the deposit) as a deposit ([`Deposit::from_raster`]); refused
/// where nothing is deposited.
pub fn deposit_of_raster(
    rows: usize,
    cells: usize,
    phi1: &[f32],
    dz: f64,
    tolerance: f64,
) -> Result<Deposit, RasterError> {
    if !phi1.iter().any(|p| p.is_finite()) {
        return Err(RasterError::NoDeposit);
    }
    let deposit = Deposit::from_raster(rows, cells, phi1, dz, tolerance);
    if deposit.layer_count() == 0 {
        return Err(RasterError::Floating { until: "NaN" });
    }
    Ok(deposit)
}

/// The analysis of a lattice pile: its runs of each species (substrate left out).
pub fn lattice(pile: &Pile) -> Analysis {
    let (n, k) = (pile.columns(), pile.species());
    let grains = |i: usize| {
        pile.column_runs(i)
            .filter_map(|(cell, len)| cell.species().map(|a| (a as u8, f64::from(len))))
    };
    let slices: Vec<Vec<(f64, f64)>> = (0..n)
        .map(|i| {
            grains(i)
                .map(|(a, len)| (f64::from(u8::from(a == 0)), len))
                .collect()
        })
        .collect();
    let amounts: Vec<Vec<f64>> = (0..k)
        .map(|species| {
            (0..n)
                .map(|i| {
                    grains(i)
                        .filter(|&(a, _)| usize::from(a) == species)
                        .map(|(_, len)| len)
                        .sum()
                })
                .collect()
        })
        .collect();
    let h: Vec<f64> = pile.heights().iter().map(|&h| f64::from(h)).collect();
    let surface: Vec<f64> = (0..n)
        .map(|i| f64::from(u8::from(pile.top(i) == Cell::SMALL)))
        .collect();
    let repose = repose(&h, &surface, 1.0);
    let across = perpendiculars(&h, 1.0, &repose, 0.5, |x, z| {
        if x < 0.0 || z < 0.0 || x >= n as f64 {
            return None;
        }
        pile.cell(x as usize, z as u32).species().map(|a| a as u8)
    })
    .into_iter()
    .map(|line| runs(line.into_iter()))
    .collect();
    analyse(
        ColumnData {
            verticals: (0..n).map(|i| runs(grains(i))).collect(),
            slices,
            amounts,
            h,
            surface,
            dx: 1.0,
            scale: 1.0,
        },
        across,
    )
}

/// The analysis of a continuum deposit on cells of width `dx`, poured with an inflow of
/// thickness `flux` (`R1^0 + R2^0`): the record of each column is averaged over slices of
/// `STREAK * flux` before its layers are told apart ([`binned`]), so that they are told
/// apart at one resolution whatever the grid laid them down at; a slice is small-rich or
/// large-rich by its majority species ([`MAJORITY_BAND`]).
pub fn continuum(deposit: &Deposit, cells: usize, dx: f64, flux: f64) -> Analysis {
    let slices: Vec<Vec<(f64, f64)>> = (0..cells)
        .map(|i| {
            binned(deposit.layers(i), STREAK * flux)
                .into_iter()
                .map(|l| (l.phi1, l.thickness))
                .collect()
        })
        .collect();
    let amount = |i: usize, small: bool| -> f64 {
        deposit
            .layers(i)
            .map(|l| l.thickness * if small { l.phi1 } else { 1.0 - l.phi1 })
            .sum()
    };
    let h: Vec<f64> = (0..cells).map(|i| deposit.thickness(i)).collect();
    let surface: Vec<f64> = (0..cells)
        .map(|i| deposit.layers(i).last().map_or(f64::NAN, |l| l.phi1))
        .collect();
    let repose = repose(&h, &surface, dx);
    let across = perpendiculars(&h, dx, &repose, 0.5 * dx, |x, z| {
        let i = (x / dx).floor();
        if i < 0.0 || z < 0.0 || i >= cells as f64 {
            return None;
        }
        let mut base = 0.0;
        for layer in deposit.layers(i as usize) {
            if z < base + layer.thickness {
                return Some(layer.phi1);
            }
            base += layer.thickness;
        }
        None
    })
    .into_iter()
    .map(|line| vertical(line.into_iter()))
    .collect();
    analyse(
        ColumnData {
            verticals: slices.iter().map(|s| vertical(s.iter().copied())).collect(),
            slices,
            amounts: vec![
                (0..cells).map(|i| amount(i, true)).collect(),
                (0..cells).map(|i| amount(i, false)).collect(),
            ],
            h,
            surface,
            dx,
            scale: flux,
        },
        across,
    )
}

/// Lines from the surface into the pile, perpendicular to its mean slope `repose.mean`,
/// starting above the columns of [`VERTICALS`]; `sample(x, z)` gives what the pile holds
/// at `(x, z)` (its composition `phi1`, or a species; `None` outside the pile). Steps of
/// `step` along the line; each line is the slices `(sample, step)` it crosses.
fn perpendiculars<T>(
    h: &[f64],
    dx: f64,
    repose: &Repose,
    step: f64,
    sample: impl Fn(f64, f64) -> Option<T>,
) -> Vec<Vec<(T, f64)>> {
    let m = if repose.mean.is_finite() {
        repose.mean
    } else {
        0.0
    };
    let norm = (1.0 + m * m).sqrt();
    let (ux, uz) = (-m / norm, -1.0 / norm);
    vertical_columns(h.iter().copied())
        .into_iter()
        .map(|i| {
            let (x0, z0) = ((i as f64 + 0.5) * dx, h[i]);
            (1..)
                .map_while(|k| {
                    let t = k as f64 * step;
                    sample(x0 + t * ux, z0 + t * uz).map(|value| (value, step))
                })
                .collect()
        })
        .collect()
}

/// A column's record, bottom first, averaged over slices of thickness `bin` (the last one
/// thinner), so that layers are told apart at one resolution whatever the grid laid them
/// down at. Each slice carries the thickness-weighted mean composition of what it holds.
fn binned(layers: impl Iterator<Item = Layer>, bin: f64) -> Vec<Layer> {
    let mut slices = Vec::new();
    let (mut filled, mut small) = (0.0, 0.0);
    for mut layer in layers {
        while filled + layer.thickness >= bin && bin > 0.0 {
            let part = bin - filled;
            small += part * layer.phi1;
            slices.push(Layer {
                thickness: bin,
                phi1: small / bin,
            });
            layer.thickness -= part;
            (filled, small) = (0.0, 0.0);
        }
        filled += layer.thickness;
        small += layer.thickness * layer.phi1;
    }
    if filled > 0.0 {
        slices.push(Layer {
            thickness: filled,
            phi1: small / filled,
        });
    }
    slices
}

/// One climb of the kink: the downstream end of the rolling stream moving uphill.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Climb {
    /// Start and end, in steps (lattice) or time (continuum).
    pub start: f64,
    pub end: f64,
    /// Uphill speed, columns per step or length per time.
    pub speed: f64,
}

/// The kink dynamics read off the position of the downstream end of the rolling stream.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Kink {
    pub climbs: Vec<Climb>,
    /// `v_up`: the median speed of the steady climbs that agree (within [`AGREE`] of the
    /// median of the steady ones), if most do; NaN without climbs or where they disagree
    /// (`note` says so). The steady climbs are the later half (the earlier ones belong to
    /// the growth of the heap before the layering sets in).
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub kink_speed: f64,
    /// The standard deviation of the speeds of the agreeing climbs (NaN with fewer than
    /// two).
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub kink_speed_spread: f64,
    /// The steady climbs, and how many of them agree.
    pub steady: usize,
    pub agreeing: usize,
    /// Why there is no `kink_speed` though the kink climbed: its steady climbs disagree.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    /// Mean time between the starts of the steady climbs (NaN with fewer than two).
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub period: f64,
    /// The layer-pair thickness the paper's conservation law predicts from `v_up`:
    /// `lambda = R^0 (v + v_up) / v_up` (eq. (48, conser), `mu_fluid = mu_bulk`).
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub predicted_wavelength: f64,
}

/// Steady climbs agree when their speeds lie within this fraction of their median.
pub const AGREE: f64 = 0.25;

/// A climb must take the front up at least this fraction of the pile's extent.
pub const CLIMB: f64 = 0.2;
/// Samples on each side of the running mean the front is smoothed with: the continuum's
/// (its front is smooth), and the least a lattice's is (see [`lattice_run`]).
pub const SMOOTHING: usize = 5;

/// The kink from the front positions `front[k]` at times `times[k]`, on a pile of extent
/// `extent`, under an inflow `flux` (`N1 + N2`, or `R1^0 + R2^0`) rolling at speed `v`.
///
/// The front, smoothed over `2 smoothing + 1` samples, falls while the kink climbs and rises
/// at about `v` in the avalanche that follows: it is falling where it is lower
/// `2 smoothing` samples later. Each falling stretch that covers at least [`CLIMB`] of the
/// extent is a climb; its speed is the least-squares slope of the front over its middle
/// 60% (its ends mix with the avalanches).
pub fn kink(front: &dyn KinkSeries, extent: f64, (flux, v): (f64, f64), smoothing: usize) -> Kink {
    let n = front.samples();
    // The running mean over the samples i - smoothing ..= i + smoothing (fewer at the
    // ends), summed afresh at each sample (exact for a lattice's integer fronts, and no
    // array as long as the record: a lattice's holds a sample per step).
    let smooth = |i: usize| {
        let (a, b) = (i.saturating_sub(smoothing), (i + smoothing + 1).min(n));
        (a..b).map(|k| front.sample(k).1).sum::<f64>() / (b - a) as f64
    };
    let lag = 2 * smoothing;
    // The running means of the last `lag + 1` samples, `ring[k % (lag + 1)]`.
    let mut ring: Vec<f64> = (0..(lag + 1).min(n)).map(smooth).collect();
    let mut stretches = Vec::new();
    let mut start: Option<(usize, f64)> = None;
    for k in 0..n.saturating_sub(lag) {
        let (now, later) = (ring[k % (lag + 1)], ring[(k + lag) % (lag + 1)]);
        match (later < now, start) {
            (true, None) => start = Some((k, now)),
            (false, Some((a, at_a))) => {
                stretches.push((a, k + lag, at_a - later));
                start = None;
            }
            _ => {}
        }
        if k + lag + 1 < n {
            ring[k % (lag + 1)] = smooth(k + lag + 1);
        }
    }
    if let Some((a, at_a)) = start {
        stretches.push((a, n - 1, at_a - smooth(n - 1)));
    }
    let climbs: Vec<Climb> = stretches
        .into_iter()
        .filter(|&(_, _, fall)| fall >= CLIMB * extent)
        .filter_map(|(a, b, _)| {
            let cut = (b - a) / 5;
            let (a, b) = (a + cut, b - cut);
            let points: Vec<(f64, f64)> = (a..=b).map(|k| front.sample(k)).collect();
            let line = fit_line(&points)?;
            Some(Climb {
                start: points[0].0,
                end: points[points.len() - 1].0,
                speed: -line.slope,
            })
        })
        .collect();
    Kink::of(climbs, flux, v)
}

/// A least-squares line `y = slope x + intercept`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    pub slope: f64,
    pub intercept: f64,
    /// The coefficient of determination `R^2` (1 when every `y` is the same).
    pub r2: f64,
}

/// The least-squares line through `points` (None without two distinct `x`): the one fit
/// of the project (the kink's climbs, the validation's laws, the sweeps' plots).
pub fn fit_line(points: &[(f64, f64)]) -> Option<Line> {
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let syy: f64 = points.iter().map(|p| (p.1 - my).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    if points.len() < 2 || sxx.is_nan() || sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    Some(Line {
        slope,
        intercept: my - slope * mx,
        r2: if syy > 0.0 {
            sxy * sxy / (sxx * syy)
        } else {
            1.0
        },
    })
}

/// The extent of a pile from its column heights: one past the last column above the lowest.
pub fn extent(heights: impl Iterator<Item = f64> + Clone) -> usize {
    let floor = heights.clone().fold(f64::INFINITY, f64::min);
    heights
        .enumerate()
        .filter(|(_, h)| *h > floor)
        .map(|(i, _)| i + 1)
        .max()
        .unwrap_or(0)
}

/// The downstream end of the rolling stream with the time it was taken: the continuum's
/// record of its front ([`Continuum::front_position`]), taken at the spacing in time of
/// [`Continuum::sample_due`] whatever the step, and any record read back from a
/// `series.csv`. A lattice records its front after every step as [`StepFronts`] (the
/// column, counted from 1, of the end of its rolling stream, [`Lattice::front`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct KinkRecord {
    pub times: Vec<f64>,
    pub fronts: Vec<f64>,
}

/// A record of the kink's front, sample by sample, as [`kink`] reads it.
pub trait KinkSeries {
    /// The number of samples.
    fn samples(&self) -> usize;
    /// The time and the front of sample `k`.
    fn sample(&self, k: usize) -> (f64, f64);
}

impl KinkSeries for KinkRecord {
    fn samples(&self) -> usize {
        self.times.len().min(self.fronts.len())
    }

    fn sample(&self, k: usize) -> (f64, f64) {
        (self.times[k], self.fronts[k])
    }
}

/// A lattice's front after every step, 4 bytes a step (a run of millions of steps holds
/// no more): `0[k]` is the column, from 1, after step `k + 1`; 0 when nothing rolls.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StepFronts(pub Vec<u32>);

impl KinkSeries for StepFronts {
    fn samples(&self) -> usize {
        self.0.len()
    }

    fn sample(&self, k: usize) -> (f64, f64) {
        ((k + 1) as f64, f64::from(self.0[k]))
    }
}

impl Observer<Lattice> for StepFronts {
    fn after_step(&mut self, lattice: &Lattice) -> ControlFlow<()> {
        crate::model::Model::sample(lattice, self);
        ControlFlow::Continue(())
    }
}

impl KinkRecord {
    /// Takes the model's front if a sample is due ([`Continuum::sample_due`]).
    pub fn sample(&mut self, model: &Continuum) {
        if model.sample_due(self.times.last().copied()) {
            self.times.push(model.time());
            self.fronts.push(model.front_position());
        }
    }
}

impl Observer<Continuum> for KinkRecord {
    fn after_step(&mut self, model: &Continuum) -> ControlFlow<()> {
        self.sample(model);
        ControlFlow::Continue(())
    }
}

/// What the analysis finds on a run: the pile's [`Analysis`], with its verdict confirmed
/// by the kink where the run's front was recorded, and the [`Kink`] itself. `summary.json`
/// holds it under `analysis`, the kink as `analysis.kink`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Findings {
    #[serde(flatten)]
    pub pile: Analysis,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kink: Option<Kink>,
}

impl Findings {
    fn new(
        mut pile: Analysis,
        front: Option<&dyn KinkSeries>,
        extent: f64,
        inflow: (f64, f64),
        smoothing: usize,
    ) -> Self {
        let kink = front.map(|f| kink(f, extent, inflow, smoothing));
        if let Some(kink) = &kink {
            pile.confirm_with(kink);
        }
        Findings { pile, kink }
    }
}

/// The analysis of a lattice run: its pile, and the kink of the front `front` if it was
/// recorded, under `flux` (`N1 + ... + NK`) grains poured a step. Every lattice run is analysed
/// through here (`strata run`, `strata analyze`, the validation, the tests).
pub fn lattice_run(pile: &Pile, front: Option<&dyn KinkSeries>, flux: f64) -> Findings {
    let extent = extent(pile.heights().iter().map(|&h| f64::from(h))) as f64;
    // The end of a lattice stream jumps by up to tens of columns from one step to the
    // next as its last packets are captured (a random or rough stream the most): its
    // climbs are read off it smoothed over a fiftieth of a climb and more.
    let smoothing = (pile.columns() / 8).clamp(SMOOTHING, 5 * SMOOTHING);
    Findings::new(lattice(pile), front, extent, (flux, 1.0), smoothing)
}

/// The analysis of a continuum run: its deposit on cells of width `dx` whose heights are
/// `h`, poured with an inflow of thickness `flux` (`R1^0 + R2^0`) rolling at `v`, and the
/// kink of the front `front` if it was recorded. Every continuum run is analysed through
/// here.
pub fn continuum_run(
    deposit: &Deposit,
    h: &[f64],
    dx: f64,
    flux: f64,
    v: f64,
    front: Option<&dyn KinkSeries>,
) -> Findings {
    let extent = extent(h.iter().copied()) as f64 * dx;
    Findings::new(
        continuum(deposit, h.len(), dx, flux),
        front,
        extent,
        (flux, v),
        SMOOTHING,
    )
}

impl Kink {
    /// The kink of a run whose front was not recorded: no climbs, no speed.
    pub fn unknown() -> Kink {
        Kink::of(Vec::new(), f64::NAN, f64::NAN)
    }

    /// The kink of these climbs, under an inflow `flux` rolling at `v`: `v_up` from the
    /// steady climbs, where most of them agree.
    fn of(climbs: Vec<Climb>, flux: f64, v: f64) -> Kink {
        let steady = &climbs[climbs.len() / 2..];
        let speeds: Vec<f64> = steady.iter().map(|c| c.speed).collect();
        let centre = median(&speeds);
        let agreeing: Vec<f64> = speeds
            .iter()
            .copied()
            .filter(|s| (s / centre - 1.0).abs() <= AGREE)
            .collect();
        let agree = 2 * agreeing.len() > speeds.len();
        let (kink_speed, note) = match (agree, speeds.len()) {
            (_, 0) => (f64::NAN, None),
            (true, _) => (median(&agreeing), None),
            (false, m) => {
                let (low, high) = speeds
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &s| {
                        (a.min(s), b.max(s))
                    });
                let note = format!(
                    "no kink speed: {} of the {m} steady climbs agree within {:.0}% \
                     (their speeds run from {low:.3} to {high:.3})",
                    agreeing.len(),
                    AGREE * 100.0
                );
                (f64::NAN, Some(note))
            }
        };
        let kink_speed_spread = if agree && agreeing.len() >= 2 {
            let m = mean(agreeing.iter().copied());
            let var =
                agreeing.iter().map(|s| (s - m).powi(2)).sum::<f64>() / (agreeing.len() - 1) as f64;
            var.sqrt()
        } else {
            f64::NAN
        };
        let period = if steady.len() >= 2 {
            (steady[steady.len() - 1].start - steady[0].start) / (steady.len() - 1) as f64
        } else {
            f64::NAN
        };
        Kink {
            steady: steady.len(),
            agreeing: if agree { agreeing.len() } else { 0 },
            climbs,
            kink_speed,
            kink_speed_spread,
            note,
            period,
            predicted_wavelength: flux * (v + kink_speed) / kink_speed,
        }
    }
}

/// The median of `values` (NaN if there are none).
fn median(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    match sorted.len() {
        0 => f64::NAN,
        m if m % 2 == 1 => sorted[m / 2],
        m => 0.5 * (sorted[m / 2 - 1] + sorted[m / 2]),
    }
}

/// Runs a lattice to `stop` and analyses it as `strata run` does: the model at the end,
/// the analysis of its pile and its kink.
pub fn run_lattice(params: LatticeParams, stop: &LatticeStop) -> (Lattice, Analysis, Kink) {
    let flux = params.flux() as f64;
    let mut model = Lattice::new(params);
    let mut record = StepFronts::default();
    model.run(stop, &mut record);
    let findings = lattice_run(model.pile(), Some(&record), flux);
    let kink = findings.kink.unwrap_or_else(Kink::unknown);
    (model, findings.pile, kink)
}

/// Runs a continuum model to `stop` and analyses it as `strata run` does.
pub fn run_continuum(params: ContinuumParams, stop: &ContinuumStop) -> (Continuum, Analysis, Kink) {
    let (flux, v) = (params.r1_0 + params.r2_0, params.v);
    let mut model = Continuum::new(params);
    let mut record = KinkRecord::default();
    model.run(stop, &mut record);
    let findings = continuum_run(
        model.deposit(),
        model.h(),
        model.dx(),
        flux,
        v,
        Some(&record),
    );
    let kink = findings.kink.unwrap_or_else(Kink::unknown);
    (model, findings.pile, kink)
}

#[cfg(test)]
mod tests {
    use super::{Climb, Kink};

    fn climbs(speeds: &[f64]) -> Vec<Climb> {
        speeds
            .iter()
            .enumerate()
            .map(|(k, &speed)| Climb {
                start: 100.0 * k as f64,
                end: 100.0 * k as f64 + 50.0,
                speed,
            })
            .collect()
    }

    /// `v_up` comes from the later half of the climbs where most of them agree, with their
    /// spread; where they do not, there is none, and the note says why.
    #[test]
    fn kink_speed_only_from_climbs_that_agree() {
        // The first four are the heap's growth; of the steady four, three agree.
        let speeds = [3.0, 2.0, 1.0, 0.5, 0.25, 0.26, 0.24, 0.40];
        let kink = Kink::of(climbs(&speeds), 20.0, 1.0);
        assert_eq!((kink.steady, kink.agreeing), (4, 3));
        assert_eq!(kink.kink_speed, 0.25);
        assert!((kink.kink_speed_spread - 0.01).abs() < 1e-12);
        assert!(kink.note.is_none());
        assert_eq!(kink.predicted_wavelength, 20.0 * 1.25 / 0.25);

        // Two steady climbs 7 times apart: their median is no speed of the kink.
        let kink = Kink::of(climbs(&[0.5, 1.90, 0.28]), 20.0, 1.0);
        assert_eq!(kink.steady, 2);
        assert!(kink.kink_speed.is_nan() && kink.predicted_wavelength.is_nan());
        let note = kink.note.unwrap();
        assert!(
            note.contains("0 of the 2") && note.contains("0.280 to 1.900"),
            "{note}"
        );

        // One steady climb: its speed, no spread.
        let kink = Kink::of(climbs(&[0.3]), 20.0, 1.0);
        assert_eq!((kink.kink_speed, kink.steady, kink.agreeing), (0.3, 1, 1));
        assert!(kink.kink_speed_spread.is_nan());
        assert!(Kink::unknown().kink_speed.is_nan() && Kink::unknown().note.is_none());
    }
    /// The rule of [`super::without_streaks`] as written: the thinnest run under `streak`
    /// (the lowest of equals) joins its neighbours, again and again.
    fn plain(vertical: &[(u8, f64)], streak: f64) -> Vec<(u8, f64)> {
        let mut runs: Vec<(u8, f64)> = Vec::new();
        for &(small, thickness) in vertical {
            match runs.last_mut() {
                Some(last) if last.0 == small => last.1 += thickness,
                _ => runs.push((small, thickness)),
            }
        }
        while runs.len() > 1 {
            let Some((i, _)) = runs
                .iter()
                .enumerate()
                .filter(|(_, r)| r.1 < streak)
                .min_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
            else {
                break;
            };
            let (_, thickness) = runs.remove(i);
            if i == 0 {
                runs[0].1 += thickness;
            } else if i == runs.len() {
                runs[i - 1].1 += thickness;
            } else if runs[i - 1].0 == runs[i].0 {
                let next = runs.remove(i);
                runs[i - 1].1 += thickness + next.1;
            } else if runs[i].1 > runs[i - 1].1 {
                runs[i].1 += thickness;
            } else {
                runs[i - 1].1 += thickness;
            }
        }
        runs
    }

    #[test]
    fn streaks_are_removed_as_the_plain_rule_removes_them() {
        // A small linear congruential sequence: verticals of 0 to 60 slices of two to four
        // species, thicknesses of 1 to 4 (many ties) or fractions.
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            seed >> 33
        };
        for case in 0..3000 {
            let len = (next() % 61) as usize;
            let species = 2 + case % 3;
            let vertical: Vec<(u8, f64)> = (0..len)
                .map(|_| {
                    let thickness = if case % 2 == 0 {
                        (1 + next() % 4) as f64
                    } else {
                        (1 + next() % 1000) as f64 / 250.0
                    };
                    ((next() % species) as u8, thickness)
                })
                .collect();
            let streak = (next() % 5) as f64 + 0.5;
            let (fast, plain) = (
                super::without_streaks(&vertical, streak),
                plain(&vertical, streak),
            );
            let bits = |runs: &[(u8, f64)]| -> Vec<(u8, u64)> {
                runs.iter().map(|&(s, t)| (s, t.to_bits())).collect()
            };
            assert_eq!(bits(&fast), bits(&plain), "{vertical:?}, streak {streak}");
        }
    }
}
