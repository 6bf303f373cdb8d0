//! The kink's dynamics, read off the record of the downstream end of the rolling stream:
//! its climbs, their speed `v_up` and the period between them (docs/analysis.md, "Kink").

use super::*;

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
/// (its front is smooth), and the least a lattice's is (see [`lattice_findings`]).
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
pub(super) fn median(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    match sorted.len() {
        0 => f64::NAN,
        m if m % 2 == 1 => sorted[m / 2],
        m => 0.5 * (sorted[m / 2 - 1] + sorted[m / 2]),
    }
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

    #[test]
    fn runs_of_whole_grains_measure_as_the_same_runs_of_lengths() {
        // The lattice's verticals hold whole grains in 4 bytes; every number of the
        // layering must be the one the same runs give as f64.
        let mut seed = 777u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            seed >> 33
        };
        for case in 0..200 {
            let species = 2 + case % 3;
            let grains: Vec<Vec<(u8, u32)>> = (0..1 + case % 7)
                .map(|_| {
                    (0..next() % 80)
                        .map(|_| ((next() % species as u64) as u8, 1 + (next() % 9) as u32))
                        .collect()
                })
                .collect();
            let lengths: Vec<Vec<(u8, f64)>> = grains
                .iter()
                .map(|v| v.iter().map(|&(a, n)| (a, f64::from(n))).collect())
                .collect();
            let (a, b) = (
                super::streak_of(&grains, 1.0, species),
                super::streak_of(&lengths, 1.0, species),
            );
            assert_eq!(a.to_bits(), b.to_bits());
            let (a, b) = (
                super::layering(&grains, a, species),
                super::layering(&lengths, b, species),
            );
            assert_eq!(format!("{a:?}"), format!("{b:?}"), "case {case}");
        }
    }
}
