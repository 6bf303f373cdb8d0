//! What the paper measures on a pile, computed the same way for both models: the layers
//! crossed by vertical lines through the middle of the pile (their number and the layer-pair
//! thickness, the paper's `lambda`, measured vertically), the segregation profile along
//! the slope, and a verdict. Definitions: docs/analysis.md.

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

/// A vertical line through the static pile, bottom first: `(small-rich, thickness)` runs.
pub type Vertical = Vec<(bool, f64)>;

/// The layers of one pile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Layering {
    /// Mean number of complete layer pairs (a small-rich layer and the large-rich layer on
    /// it, neither the first nor the last run of the vertical) per vertical.
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub layer_pairs: f64,
    /// Mean thickness of a layer pair, measured vertically (NaN without pairs).
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub wavelength: f64,
    /// Standard deviation of the pair thicknesses.
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub wavelength_spread: f64,
    /// Mean thickness of the small-rich and of the large-rich layers of the pairs.
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub small_thickness: f64,
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub large_thickness: f64,
}

/// How the two species are spread along the slope.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Segregation {
    /// Fraction of small grains in each column of the static pile (NaN where empty).
    #[serde(skip)]
    pub phi1: Vec<f64>,
    /// Centres of mass of the small and of the large static grains, in columns or units of
    /// length from the pouring point.
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub small_centre: f64,
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub large_centre: f64,
    /// 0 when every column holds the pile's mean composition, 1 when every column holds one
    /// species only: `sum_x w(x) |phi1(x) - mean| / (2 mean (1 - mean))`, `w` the column's
    /// share of the pile.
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
/// conser, `lambda = R^0 (v + v_up)/v_up`, allows no layer pair): [`STREAK`] times the
/// larger of `scale` and the mean pair thickness before streaks are removed.
pub fn streak_of(verticals: &[Vertical], scale: f64) -> f64 {
    let first = pairs_of(verticals, 0.0);
    let pair = mean(first.iter().map(|p| p.0 + p.1));
    STREAK * pair.max(scale).max(0.0)
}

/// Layer statistics of some verticals, runs thinner than `streak` removed.
pub fn layering(verticals: &[Vertical], streak: f64) -> Layering {
    let pairs = pairs_of(verticals, streak);
    let thickness: Vec<f64> = pairs.iter().map(|p| p.0 + p.1).collect();
    let wavelength = mean(thickness.iter().copied());
    let spread = mean(thickness.iter().map(|t| (t - wavelength).powi(2))).sqrt();
    Layering {
        layer_pairs: pairs.len() as f64 / verticals.len().max(1) as f64,
        wavelength,
        wavelength_spread: spread,
        small_thickness: mean(pairs.iter().map(|p| p.0)),
        large_thickness: mean(pairs.iter().map(|p| p.1)),
    }
}

/// The complete layer pairs `(small-rich thickness, large-rich thickness)` of verticals,
/// after removing the streaks thinner than `streak`.
fn pairs_of(verticals: &[Vertical], streak: f64) -> Vec<(f64, f64)> {
    verticals
        .iter()
        .flat_map(|v| complete_pairs(&without_streaks(v, streak)))
        .collect()
}

/// The complete layer pairs of one vertical's runs: a small-rich run and the large-rich run
/// on it, neither the first nor the last run (cut by the floor and the surface).
fn complete_pairs(runs: &[(bool, f64)]) -> Vec<(f64, f64)> {
    if runs.len() < 4 {
        return Vec::new();
    }
    runs[1..runs.len() - 1]
        .windows(2)
        .filter(|w| w[0].0 && !w[1].0)
        .map(|w| (w[0].1, w[1].1))
        .collect()
}

/// The runs of one kind of a vertical, with the streaks removed: the thinnest run under
/// `streak` thickness joins the runs on both sides of it (which are of the other kind), and
/// so on until no run is that thin. A layer broken by thin dips stays one layer.
///
/// The runs are a linked list and the candidates a heap (thinnest first, the lowest of
/// equals first), so a mixed column of many thin runs costs `k log k`, not `k^2`.
fn without_streaks(vertical: &[(bool, f64)], streak: f64) -> Vec<(bool, f64)> {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let mut runs: Vec<(bool, f64)> = Vec::new();
    for &(small, thickness) in vertical {
        match runs.last_mut() {
            Some(last) if last.0 == small => last.1 += thickness,
            _ => runs.push((small, thickness)),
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
        } else {
            // A run inside: the runs on both sides join with it into the one below.
            runs[p].1 += thickness + runs[q].1;
            alive[q] = false;
            left -= 1;
            let after = next[q];
            next[p] = after;
            if after < n {
                prev[after] = p;
            }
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

/// The segregation profile from the amounts of small and large static grains per column
/// and the composition of each column's surface.
pub fn segregation(small: &[f64], large: &[f64], surface: &[f64], dx: f64) -> Segregation {
    let total: f64 = small.iter().chain(large).sum();
    let small_total: f64 = small.iter().sum();
    let centre = |amounts: &[f64]| {
        let sum: f64 = amounts.iter().sum();
        let moment: f64 = amounts
            .iter()
            .enumerate()
            .map(|(i, a)| (i as f64 + 0.5) * dx * a)
            .sum();
        moment / sum
    };
    let phi1: Vec<f64> = small
        .iter()
        .zip(large)
        .map(|(s, l)| if s + l > 0.0 { s / (s + l) } else { f64::NAN })
        .collect();
    let mean = small_total / total;
    let spread: f64 = phi1
        .iter()
        .zip(small.iter().zip(large))
        .filter(|(p, _)| !p.is_nan())
        .map(|(p, (s, l))| (s + l) / total * (p - mean).abs())
        .sum();
    let index = if mean > 0.0 && mean < 1.0 {
        spread / (2.0 * mean * (1.0 - mean))
    } else {
        0.0
    };
    let extent = extent(small.iter().zip(large).map(|(s, l)| s + l));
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

/// The runs of a vertical from the compositions of its slices, bottom first, each
/// `thickness` thick.
fn vertical(slices: impl Iterator<Item = (f64, f64)>) -> Vertical {
    let mut runs: Vertical = Vec::new();
    let mut below = None;
    for (phi1, thickness) in slices {
        let small = small_rich(phi1, below);
        below = Some(small);
        match runs.last_mut() {
            Some(last) if last.0 == small => last.1 += thickness,
            _ => runs.push((small, thickness)),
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
/// (`(phi1, thickness)`, bottom first), the amounts of small and large grains, the height
/// and the surface's composition; the width `dx` of a column and the streak rule's length
/// scale `scale` (see [`streak_of`]).
struct ColumnData {
    slices: Vec<Vec<(f64, f64)>>,
    small: Vec<f64>,
    large: Vec<f64>,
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
    let reach = extent(columns.h.iter().copied()).max(1).min(n);
    let verticals: Vec<Vertical> = columns.slices[..reach]
        .iter()
        .map(|s| vertical(s.iter().copied()))
        .collect();
    // The streak rule's pair thickness, from all the verticals.
    let streak = streak_of(&verticals, columns.scale);
    let mut pairs_by_tenth = [f64::NAN; 10];
    let mut modulation_by_tenth = [f64::NAN; 10];
    let mut phi1_by_tenth = [f64::NAN; 10];
    for t in 0..10 {
        let here: Vec<usize> = (0..reach).filter(|&i| tenth(i, n) == t).collect();
        if !here.is_empty() {
            let count: usize = here
                .iter()
                .map(|&i| complete_pairs(&without_streaks(&verticals[i], streak)).len())
                .sum();
            pairs_by_tenth[t] = count as f64 / here.len() as f64;
            modulation_by_tenth[t] = mean(
                here.iter()
                    .map(|&i| modulation(&columns.slices[i]))
                    .filter(|m| !m.is_nan()),
            );
        }
        let all: Vec<usize> = (0..n).filter(|&i| tenth(i, n) == t).collect();
        let small: f64 = all.iter().map(|&i| columns.small[i]).sum();
        let total: f64 = all
            .iter()
            .map(|&i| columns.small[i] + columns.large[i])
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
            self::layering(&inside, streak)
        }
        None => self::layering(&verticals, streak),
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
    let segregation = segregation(&columns.small, &columns.large, &columns.surface, columns.dx);
    let repose = repose(&columns.h, &columns.surface, columns.dx);
    let extent = reach as f64 / n as f64;
    Analysis {
        verdict: verdict(&profile, extent, &segregation, None),
        layering,
        perpendicular: self::layering(&perpendicular, streak_of(&perpendicular, columns.scale)),
        profile,
        segregation,
        repose,
        extent,
    }
}

/// The analysis of a lattice pile: runs of small and large grains (substrate left out).
pub fn lattice(pile: &Pile) -> Analysis {
    let n = pile.columns();
    let slices: Vec<Vec<(f64, f64)>> = (0..n)
        .map(|i| {
            pile.column_runs(i)
                .filter(|(cell, _)| matches!(cell, Cell::Small | Cell::Large))
                .map(|(cell, k)| (f64::from(u8::from(cell == Cell::Small)), f64::from(k)))
                .collect()
        })
        .collect();
    let count = |i: usize, which: Cell| {
        pile.column_runs(i)
            .filter(|(cell, _)| *cell == which)
            .map(|(_, k)| f64::from(k))
            .sum::<f64>()
    };
    let h: Vec<f64> = pile.heights().iter().map(|&h| f64::from(h)).collect();
    let surface: Vec<f64> = (0..n)
        .map(|i| f64::from(u8::from(pile.top(i) == Cell::Small)))
        .collect();
    let repose = repose(&h, &surface, 1.0);
    let across = perpendiculars(&h, 1.0, &repose, 0.5, |x, z| {
        if x < 0.0 || z < 0.0 || x >= n as f64 {
            return None;
        }
        match pile.cell(x as usize, z as u32) {
            Cell::Small => Some(1.0),
            Cell::Large => Some(0.0),
            Cell::Empty | Cell::Substrate => None,
        }
    });
    analyse(
        ColumnData {
            slices,
            small: (0..n).map(|i| count(i, Cell::Small)).collect(),
            large: (0..n).map(|i| count(i, Cell::Large)).collect(),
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
    });
    analyse(
        ColumnData {
            slices,
            small: (0..cells).map(|i| amount(i, true)).collect(),
            large: (0..cells).map(|i| amount(i, false)).collect(),
            h,
            surface,
            dx,
            scale: flux,
        },
        across,
    )
}

/// Lines from the surface into the pile, perpendicular to its mean slope `repose.mean`,
/// starting above the columns of [`VERTICALS`]; `sample(x, z)` gives the composition
/// `phi1` of the pile at `(x, z)` (`None` outside the pile). Steps of `step` along the line.
fn perpendiculars(
    h: &[f64],
    dx: f64,
    repose: &Repose,
    step: f64,
    sample: impl Fn(f64, f64) -> Option<f64>,
) -> Vec<Vertical> {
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
            let line = (1..).map_while(|k| {
                let t = k as f64 * step;
                sample(x0 + t * ux, z0 + t * uz).map(|phi1| (phi1, step))
            });
            vertical(line)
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
    /// `v_up`: the median speed of the later half of the climbs (the earlier ones belong
    /// to the growth of the heap before the layering sets in); NaN without climbs.
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub kink_speed: f64,
    /// Mean time between the starts of those climbs (NaN with fewer than two).
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub period: f64,
    /// The layer-pair thickness the paper's conservation law predicts from `v_up`:
    /// `lambda = R^0 (v + v_up) / v_up` (eq. conser, `mu_fluid = mu_bulk`).
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub predicted_wavelength: f64,
}

/// A climb must take the front up at least this fraction of the pile's extent.
pub const CLIMB: f64 = 0.2;

/// The kink from the front positions `front[k]` at times `times[k]`, on a pile of extent
/// `extent`, under an inflow `flux` (`N1 + N2`, or `R1^0 + R2^0`) rolling at speed `v`.
///
/// The front, smoothed over 11 samples, falls while the kink climbs and rises at about `v`
/// in the avalanche that follows. Each falling stretch that covers at least [`CLIMB`] of
/// the extent is a climb; its speed is the least-squares slope of the front over its middle
/// 60% (its ends mix with the avalanches).
pub fn kink(times: &[f64], front: &[f64], extent: f64, flux: f64, v: f64) -> Kink {
    let n = front.len().min(times.len());
    // Running means over the samples i - 5 ..= i + 5 (fewer at the ends), from prefix sums.
    let mut prefix = Vec::with_capacity(n + 1);
    prefix.push(0.0);
    for f in &front[..n] {
        prefix.push(prefix[prefix.len() - 1] + f);
    }
    let smooth: Vec<f64> = (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(5), (i + 6).min(n));
            (prefix[b] - prefix[a]) / (b - a) as f64
        })
        .collect();
    let lag = 10;
    let mut stretches = Vec::new();
    let mut start = None;
    for k in 0..n.saturating_sub(lag) {
        let falling = smooth[k + lag] < smooth[k];
        match (falling, start) {
            (true, None) => start = Some(k),
            (false, Some(a)) => {
                stretches.push((a, k + lag));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(a) = start {
        stretches.push((a, n - 1));
    }
    let climbs: Vec<Climb> = stretches
        .into_iter()
        .filter(|&(a, b)| smooth[a] - smooth[b] >= CLIMB * extent)
        .filter_map(|(a, b)| {
            let cut = (b - a) / 5;
            let (a, b) = (a + cut, b - cut);
            let points: Vec<(f64, f64)> = (a..=b).map(|k| (times[k], front[k])).collect();
            let line = fit_line(&points)?;
            Some(Climb {
                start: times[a],
                end: times[b],
                speed: -line.slope,
            })
        })
        .collect();
    let steady = &climbs[climbs.len() / 2..];
    let mut speeds: Vec<f64> = steady.iter().map(|c| c.speed).collect();
    speeds.sort_by(f64::total_cmp);
    let kink_speed = match speeds.len() {
        0 => f64::NAN,
        m if m % 2 == 1 => speeds[m / 2],
        m => 0.5 * (speeds[m / 2 - 1] + speeds[m / 2]),
    };
    let period = if steady.len() >= 2 {
        (steady[steady.len() - 1].start - steady[0].start) / (steady.len() - 1) as f64
    } else {
        f64::NAN
    };
    Kink {
        climbs,
        kink_speed,
        period,
        predicted_wavelength: flux * (v + kink_speed) / kink_speed,
    }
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

/// The downstream end of the rolling stream with the time it was taken: the record [`kink`]
/// reads. The lattice's is taken after every step (its time is the step count); the
/// continuum's at the spacing in time of [`Continuum::sample_due`], whatever the step. The
/// lattice's front is the column, counted from 1, of its last rolling grain (0 when none
/// rolls); the continuum's is [`Continuum::front_position`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FrontRecord {
    pub times: Vec<f64>,
    pub fronts: Vec<f64>,
}

impl Observer<Lattice> for FrontRecord {
    fn after_step(&mut self, lattice: &Lattice) -> ControlFlow<()> {
        self.times.push(lattice.steps() as f64);
        self.fronts
            .push(lattice.front().map_or(0.0, |i| i as f64 + 1.0));
        ControlFlow::Continue(())
    }
}

impl Observer<Continuum> for FrontRecord {
    fn after_step(&mut self, model: &Continuum) -> ControlFlow<()> {
        if model.sample_due(self.times.last().copied()) {
            self.times.push(model.time());
            self.fronts.push(model.front_position());
        }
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
        front: Option<&FrontRecord>,
        extent: f64,
        flux: f64,
        v: f64,
    ) -> Self {
        let kink = front.map(|f| kink(&f.times, &f.fronts, extent, flux, v));
        if let Some(kink) = &kink {
            pile.confirm_with(kink);
        }
        Findings { pile, kink }
    }
}

/// The analysis of a lattice run: its pile, and the kink of the front `front` if it was
/// recorded, under `flux` (`N1 + N2`) grains poured a step. Every lattice run is analysed
/// through here (`strata run`, `strata analyze`, the validation, the tests).
pub fn lattice_run(pile: &Pile, front: Option<&FrontRecord>, flux: f64) -> Findings {
    let extent = extent(pile.heights().iter().map(|&h| f64::from(h))) as f64;
    Findings::new(lattice(pile), front, extent, flux, 1.0)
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
    front: Option<&FrontRecord>,
) -> Findings {
    let extent = extent(h.iter().copied()) as f64 * dx;
    Findings::new(
        continuum(deposit, h.len(), dx, flux),
        front,
        extent,
        flux,
        v,
    )
}

impl Kink {
    /// The kink of a run whose front was not recorded: no climbs, no speed.
    pub fn unknown() -> Kink {
        Kink {
            climbs: Vec::new(),
            kink_speed: f64::NAN,
            period: f64::NAN,
            predicted_wavelength: f64::NAN,
        }
    }
}

/// Runs a lattice to `stop` and analyses it as `strata run` does: the model at the end,
/// the analysis of its pile and its kink.
pub fn run_lattice(params: LatticeParams, stop: &LatticeStop) -> (Lattice, Analysis, Kink) {
    let flux = f64::from(params.n1) + f64::from(params.n2);
    let mut model = Lattice::new(params);
    let mut record = FrontRecord::default();
    model.run(stop, &mut record);
    let findings = lattice_run(model.pile(), Some(&record), flux);
    let kink = findings.kink.unwrap_or_else(Kink::unknown);
    (model, findings.pile, kink)
}

/// Runs a continuum model to `stop` and analyses it as `strata run` does.
pub fn run_continuum(params: ContinuumParams, stop: &ContinuumStop) -> (Continuum, Analysis, Kink) {
    let (flux, v) = (params.r1_0 + params.r2_0, params.v);
    let mut model = Continuum::new(params);
    let mut record = FrontRecord::default();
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
    /// The rule of [`super::without_streaks`] as written: the thinnest run under `streak`
    /// (the lowest of equals) joins its neighbours, again and again.
    fn plain(vertical: &[(bool, f64)], streak: f64) -> Vec<(bool, f64)> {
        let mut runs: Vec<(bool, f64)> = Vec::new();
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
            } else {
                let next = runs.remove(i);
                runs[i - 1].1 += thickness + next.1;
            }
        }
        runs
    }

    #[test]
    fn streaks_are_removed_as_the_plain_rule_removes_them() {
        // A small linear congruential sequence: verticals of 0 to 60 slices, thicknesses
        // of 1 to 4 (many ties) or fractions.
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            seed >> 33
        };
        for case in 0..3000 {
            let len = (next() % 61) as usize;
            let vertical: Vec<(bool, f64)> = (0..len)
                .map(|_| {
                    let thickness = if case % 2 == 0 {
                        (1 + next() % 4) as f64
                    } else {
                        (1 + next() % 1000) as f64 / 250.0
                    };
                    (next() % 2 == 0, thickness)
                })
                .collect();
            let streak = (next() % 5) as f64 + 0.5;
            let (fast, plain) = (
                super::without_streaks(&vertical, streak),
                plain(&vertical, streak),
            );
            let bits = |runs: &[(bool, f64)]| -> Vec<(bool, u64)> {
                runs.iter().map(|&(s, t)| (s, t.to_bits())).collect()
            };
            assert_eq!(bits(&fast), bits(&plain), "{vertical:?}, streak {streak}");
        }
    }
}
