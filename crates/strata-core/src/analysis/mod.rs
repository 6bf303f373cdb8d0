//! What the paper measures on a pile, computed the same way for both models: the layers
//! crossed by vertical lines through the middle of the pile (their number and the layer-pair
//! thickness, the paper's `lambda`, measured vertically), the segregation profile along
//! the slope, and a verdict. A lattice pile of `K > 2` species is measured the same way,
//! its layer pairs becoming repeats of the sequence of `K` layers (triplets for three
//! species). Definitions: docs/analysis.md.

mod climbs;
mod layers;
mod rasters;

pub use climbs::*;
pub use layers::*;
pub use rasters::*;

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
pub type Vertical<T = f64> = Vec<(u8, T)>;

/// The thickness of a run of a [`Vertical`]: whole grains on the lattice (`u32`, so that a
/// run takes 8 bytes and the verticals of a pile of 10^8 grains some tens of MB), a length
/// in the continuum model (`f64`). Sums of whole grains are exact either way, so the
/// lattice's numbers are those of `f64` runs.
pub trait Thickness:
    Copy + PartialOrd + std::ops::Add<Output = Self> + std::ops::AddAssign + Into<f64>
{
}
impl Thickness for u32 {}
impl Thickness for f64 {}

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

/// Which tenth of `L` column `i` of `columns` is in.
fn tenth(i: usize, columns: usize) -> usize {
    (i * 10 / columns.max(1)).min(9)
}

/// What the analysis reads of a pile, column by column: the modulation of each column's
/// slices ([`modulation`]) and its vertical (its runs of one species, or of one majority),
/// the amounts of each species, the height and the surface's composition; the width `dx`
/// of a column and the streak rule's length scale `scale` (see [`streak_of`]).
struct ColumnData<T> {
    modulation: Vec<f64>,
    verticals: Vec<Vertical<T>>,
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
fn analyse<T: Thickness>(columns: ColumnData<T>, perpendicular: Vec<Vertical>) -> Analysis {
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
                .map(|&i| complete_repeats(&without_streaks(&verticals[i], streak), k).count())
                .sum();
            pairs_by_tenth[t] = count as f64 / here.len() as f64;
            modulation_by_tenth[t] = mean(
                here.iter()
                    .map(|&i| columns.modulation[i])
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
            // The band's columns, consecutive since tenths grow with the column.
            let inside = |i: &usize| {
                let x = tenth(*i, n) as f64 / 10.0;
                x >= band.from - 1e-9 && x < band.to - 1e-9
            };
            let first = (0..reach).find(inside).unwrap_or(reach);
            let end = (first..reach).find(|i| !inside(i)).unwrap_or(reach);
            self::layering(&verticals[first..end], streak, k)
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

/// The static grains of each species in each column of a lattice pile (`[a][i]`, the
/// smallest species first; substrate left out).
fn amounts(pile: &Pile) -> Vec<Vec<f64>> {
    (0..pile.species())
        .map(|species| {
            (0..pile.columns())
                .map(|i| {
                    pile.column_runs(i)
                        .filter(|(cell, _)| cell.species() == Some(species))
                        .map(|(_, len)| f64::from(len))
                        .sum()
                })
                .collect()
        })
        .collect()
}

/// The composition of a lattice pile along its slope: the fraction of each species among
/// the static grains of each column (`[a][i]`, the smallest species first; substrate left
/// out; NaN in a column of none). The first is [`Segregation::phi1`].
pub fn species_fractions(pile: &Pile) -> Vec<Vec<f64>> {
    let amounts = amounts(pile);
    let total: Vec<f64> = (0..pile.columns())
        .map(|i| amounts.iter().map(|a| a[i]).sum())
        .collect();
    amounts
        .iter()
        .map(|a| {
            a.iter()
                .zip(&total)
                .map(|(&n, &t)| if t > 0.0 { n / t } else { f64::NAN })
                .collect()
        })
        .collect()
}

/// The analysis of a lattice pile: its runs of each species (substrate left out).
pub fn of_pile(pile: &Pile) -> Analysis {
    let n = pile.columns();
    let grains = |i: usize| {
        pile.column_runs(i)
            .filter_map(|(cell, len)| cell.species().map(|a| (a as u8, len)))
    };
    let modulation: Vec<f64> = (0..n)
        .map(|i| {
            let slices: Vec<(f64, f64)> = grains(i)
                .map(|(a, len)| (f64::from(u8::from(a == 0)), f64::from(len)))
                .collect();
            self::modulation(&slices)
        })
        .collect();
    let amounts = amounts(pile);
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
            modulation,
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
pub fn of_deposit(deposit: &Deposit, cells: usize, dx: f64, flux: f64) -> Analysis {
    let (verticals, modulation): (Vec<Vertical>, Vec<f64>) = (0..cells)
        .map(|i| {
            let slices: Vec<(f64, f64)> = binned(deposit.layers(i), STREAK * flux)
                .into_iter()
                .map(|l| (l.phi1, l.thickness))
                .collect();
            (vertical(slices.iter().copied()), self::modulation(&slices))
        })
        .unzip();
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
            verticals,
            modulation,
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
pub fn lattice_findings(pile: &Pile, front: Option<&dyn KinkSeries>, flux: f64) -> Findings {
    let extent = extent(pile.heights().iter().map(|&h| f64::from(h))) as f64;
    // The end of a lattice stream jumps by up to tens of columns from one step to the
    // next as its last packets are captured (a random or rough stream the most): its
    // climbs are read off it smoothed over a fiftieth of a climb and more.
    let smoothing = (pile.columns() / 8).clamp(SMOOTHING, 5 * SMOOTHING);
    Findings::new(of_pile(pile), front, extent, (flux, 1.0), smoothing)
}

/// The analysis of a continuum run: its deposit on cells of width `dx` whose heights are
/// `h`, poured with an inflow of thickness `flux` (`R1^0 + R2^0`) rolling at `v`, and the
/// kink of the front `front` if it was recorded. Every continuum run is analysed through
/// here.
pub fn continuum_findings(
    deposit: &Deposit,
    h: &[f64],
    dx: f64,
    flux: f64,
    v: f64,
    front: Option<&dyn KinkSeries>,
) -> Findings {
    let extent = extent(h.iter().copied()) as f64 * dx;
    Findings::new(
        of_deposit(deposit, h.len(), dx, flux),
        front,
        extent,
        (flux, v),
        SMOOTHING,
    )
}

/// Runs a lattice to `stop` and analyses it as `strata run` does: the model at the end,
/// the analysis of its pile and its kink.
pub fn run_lattice(params: LatticeParams, stop: &LatticeStop) -> (Lattice, Analysis, Kink) {
    let flux = params.flux() as f64;
    let mut model = Lattice::new(params);
    let mut record = StepFronts::default();
    model.run(stop, &mut record);
    let findings = lattice_findings(model.pile(), Some(&record), flux);
    let kink = findings.kink.unwrap_or_else(Kink::unknown);
    (model, findings.pile, kink)
}

/// Runs a continuum model to `stop` and analyses it as `strata run` does.
pub fn run_continuum(params: ContinuumParams, stop: &ContinuumStop) -> (Continuum, Analysis, Kink) {
    let (flux, v) = (params.r1_0 + params.r2_0, params.v);
    let mut model = Continuum::new(params);
    let mut record = KinkRecord::default();
    model.run(stop, &mut record);
    let findings = continuum_findings(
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
