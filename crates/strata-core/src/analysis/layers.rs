//! The layers of a pile: the verticals through it (or the lines perpendicular to its
//! layers), their runs of one species with the streaks removed, and the layer pairs they
//! cross (docs/analysis.md, "Layers").

use super::*;

/// The streak threshold of some verticals through a pile of length scale `scale` (a grain
/// for the lattice; the inflow thickness `R^0` for the continuum model, below which eq.
/// (48, conser), `lambda = R^0 (v + v_up)/v_up`, allows no layer pair): [`STREAK`] times the
/// larger of `scale` and the mean pair thickness before streaks are removed.
pub fn streak_of<T: Thickness>(verticals: &[Vertical<T>], scale: f64, species: usize) -> f64 {
    let mut sums = Vec::new();
    for_each_repeat(verticals, 0.0, species, |r| sums.push(thickness_of(r)));
    STREAK * mean(sums.into_iter()).max(scale).max(0.0)
}

/// Layer statistics of some verticals through a pile of `species` species, runs thinner
/// than `streak` removed. The repeats are read one at a time, never held together.
pub fn layering<T: Thickness>(verticals: &[Vertical<T>], streak: f64, species: usize) -> Layering {
    let mut thickness: Vec<f64> = Vec::new();
    // The sum and the number of the thicknesses of each species' runs, in the repeats' order.
    let mut of_species = vec![(0.0, 0usize); species];
    // Each order of the repeats' species (labels from 1) and how often it comes.
    let mut orders: Vec<(Vec<u8>, usize)> = Vec::new();
    for_each_repeat(verticals, streak, species, |r| {
        thickness.push(thickness_of(r));
        for &(a, t) in r {
            let (sum, n) = &mut of_species[usize::from(a)];
            *sum += t.into();
            *n += 1;
        }
        if species > 2 {
            let labels = r.iter().map(|l| l.0 + 1);
            match orders
                .iter_mut()
                .find(|(o, _)| o.iter().copied().eq(labels.clone()))
            {
                Some((_, n)) => *n += 1,
                None => orders.push((labels.collect(), 1)),
            }
        }
    });
    let repeats = thickness.len();
    let wavelength = mean(thickness.iter().copied());
    let spread = mean(thickness.iter().map(|t| (t - wavelength).powi(2))).sqrt();
    let of_species = |a: usize| match of_species[a] {
        (_, 0) => f64::NAN,
        (sum, n) => sum / n as f64,
    };
    let (mut order, mut order_share, mut species_thickness) = (None, None, None);
    if species > 2 {
        // The most common order (the first seen of equals).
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
        order_share = Some(best.map_or(f64::NAN, |b| b.1 as f64 / repeats as f64));
        species_thickness = Some((0..species).map(of_species).collect());
    }
    Layering {
        layer_pairs: repeats as f64 / verticals.len().max(1) as f64,
        wavelength,
        wavelength_spread: spread,
        small_thickness: of_species(0),
        large_thickness: of_species(species - 1),
        order,
        order_share,
        species_thickness,
    }
}

/// The thickness of some runs, summed bottom first.
fn thickness_of<T: Thickness>(runs: &[(u8, T)]) -> f64 {
    runs.iter().map(|l| l.1.into()).sum()
}

/// Calls `visit` with each complete repeat of verticals through a pile of `species`
/// species, bottom first and vertical after vertical, after removing the streaks thinner
/// than `streak`.
pub(super) fn for_each_repeat<T: Thickness>(
    verticals: &[Vertical<T>],
    streak: f64,
    species: usize,
    mut visit: impl FnMut(&[(u8, T)]),
) {
    for v in verticals {
        complete_repeats(&without_streaks(v, streak), species).for_each(&mut visit);
    }
}

/// The complete repeats of one vertical's runs through a pile of `species` species: runs
/// of every species once, consecutive, the first of species 0, none of them the first or
/// the last run (cut by the floor and the surface). For two species, a small-rich run and
/// the large-rich run on it: a layer pair.
pub(super) fn complete_repeats<T: Thickness>(
    runs: &[(u8, T)],
    species: usize,
) -> impl Iterator<Item = &[(u8, T)]> {
    let inner = if runs.len() < species + 2 {
        &[][..]
    } else {
        &runs[1..runs.len() - 1]
    };
    inner.windows(species).filter(move |w| {
        w[0].0 == 0 && (0..species).all(|a| w.iter().filter(|l| usize::from(l.0) == a).count() == 1)
    })
}

/// The runs of a vertical, with the streaks removed: the thinnest run under `streak`
/// thickness goes, and so on until no run is that thin. A run between two runs of one
/// species joins them into one (with two species, always); between runs of two different
/// species it joins the thicker of them (the lower of equals); the first and the last run
/// join their only neighbour. A layer broken by thin dips stays one layer.
///
/// The runs are a linked list and the candidates a heap (thinnest first, the lowest of
/// equals first), so a mixed column of many thin runs costs `k log k`, not `k^2`.
pub(super) fn without_streaks<T: Thickness>(vertical: &[(u8, T)], streak: f64) -> Vertical<T> {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let mut runs: Vertical<T> = Vec::new();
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
        .filter(|(_, r)| r.1.into() < streak)
        .map(|(i, r)| Reverse((r.1.into().to_bits(), i)))
        .collect();
    while left > 1 {
        let Some(Reverse((bits, i))) = heap.pop() else {
            break;
        };
        if !alive[i] || runs[i].1.into().to_bits() != bits {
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
            let joined = thickness + runs[q].1;
            runs[p].1 += joined;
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
        if runs[grown].1.into() < streak {
            heap.push(Reverse((runs[grown].1.into().to_bits(), grown)));
        }
    }
    runs.into_iter()
        .zip(alive)
        .filter_map(|(run, alive)| alive.then_some(run))
        .collect()
}

/// The columns the perpendicular lines start above: fractions [`VERTICALS`] of the extent
/// of the pile (the columns holding more than the lowest column does, plus one).
pub(super) fn vertical_columns(heights: impl Iterator<Item = f64> + Clone) -> Vec<usize> {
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
pub(super) fn small_rich(phi1: f64, below: Option<bool>) -> bool {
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
pub(super) fn vertical(slices: impl Iterator<Item = (f64, f64)>) -> Vertical {
    let mut below = None;
    runs(slices.map(|(phi1, thickness)| {
        let small = small_rich(phi1, below);
        below = Some(small);
        (u8::from(!small), thickness)
    }))
}

/// Slices `(species, thickness)`, bottom first, joined into runs of one species.
pub(super) fn runs<T: Thickness>(slices: impl Iterator<Item = (u8, T)>) -> Vertical<T> {
    let mut runs: Vertical<T> = Vec::new();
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
pub(super) fn modulation(slices: &[(f64, f64)]) -> f64 {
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

/// Lines from the surface into the pile, perpendicular to its mean slope `repose.mean`,
/// starting above the columns of [`VERTICALS`]; `sample(x, z)` gives what the pile holds
/// at `(x, z)` (its composition `phi1`, or a species; `None` outside the pile). Steps of
/// `step` along the line; each line is the slices `(sample, step)` it crosses.
pub(super) fn perpendiculars<T>(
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
pub(super) fn binned(layers: impl Iterator<Item = Layer>, bin: f64) -> Vec<Layer> {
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
