//! Beyond the paper, in the lattice model: three species (triplets of layers, and what the
//! roughness order does to them) and noisy pouring (random streams, rough grains: where
//! Fig. 3a's stratification stops, and the wavelength of a random stream).

use anyhow::{Context, Result};
use rayon::prelude::*;
use strata_core::analysis::{self, Analysis, Kink, Verdict};
use strata_core::lattice::{LatticeParams, LatticeSpec, LatticeStop, Pouring};
use strata_files::config::{ModelConfig, RunConfig};

use super::continuum::verdict_name;
use super::{fit, num, off, Case, Check, Figure, Workspace};
use crate::plots::{chart, Series};

const TERNARY: &str = include_str!("../../../../examples/ternary.toml");
const FIG3A: &str = include_str!("../../../../examples/fig3a.toml");
const FIG3A_RANDOM: &str = include_str!("../../../../examples/fig3a-random.toml");

/// The lattice parameters of one of the built-in run files.
fn lattice_of(file: &str, text: &str) -> Result<(LatticeSpec, LatticeStop)> {
    match RunConfig::parse(file, text, &[])?.into_model() {
        ModelConfig::Lattice { params, stop } => Ok((params.to_spec(), stop)),
        ModelConfig::Continuum { .. } => anyhow::bail!("{file}: not a lattice run"),
    }
}

/// Runs and analyses a lattice of parameters `spec`.
fn analysed(spec: LatticeSpec, stop: &LatticeStop) -> Result<(Analysis, Kink)> {
    let (_, analysis, kink) = analysis::run_lattice(LatticeParams::new(spec)?, stop);
    Ok((analysis, kink))
}

/// `[1, 2, 3]` as "1-2-3"; "none" without repeats.
fn order_name(a: &Analysis) -> String {
    match a.layering.order.as_deref() {
        Some(order) if !order.is_empty() => order
            .iter()
            .map(u8::to_string)
            .collect::<Vec<_>>()
            .join("-"),
        _ => "none".into(),
    }
}

/// Three species: examples/ternary.toml, its triplets and the conservation law, and the six
/// orders of the roughnesses `s11`, `s22`, `s33`.
pub fn ternary(work: &Workspace) -> Result<Vec<Case>> {
    let (dir, run) = work.run("ternary", "examples/ternary.toml", TERNARY, &[])?;
    let a = &run.analysis.pile;
    let kink = run.analysis.kink.as_ref().context("ternary: no kink")?;
    let figures = vec![Figure {
        caption: "examples/ternary.toml: species 1 (small) yellow, 2 teal, 3 (large) purple".into(),
        ..work.keep(&dir.join("pile.png"), "ternary.png")?
    }];
    let order = a.layering.order.clone().unwrap_or_default();
    let share = a.layering.order_share.unwrap_or(f64::NAN);
    let predicted = kink.predicted_wavelength;

    // The roughness of each species on itself, in every order, the cross slopes kept.
    let (spec, stop) = lattice_of("examples/ternary.toml", TERNARY)?;
    let orders = [
        [4, 5, 6],
        [4, 6, 5],
        [5, 4, 6],
        [5, 6, 4],
        [6, 4, 5],
        [6, 5, 4],
    ];
    let scan: Vec<(Analysis, Kink)> = orders
        .par_iter()
        .map(|diagonal| {
            let mut slopes = spec.slopes.clone();
            for (a, &s) in diagonal.iter().enumerate() {
                slopes[a][a] = s;
            }
            analysed(
                LatticeSpec {
                    slopes,
                    ..spec.clone()
                },
                &stop,
            )
        })
        .collect::<Result<_>>()?;
    let thin = analysed(
        LatticeSpec {
            regime: strata_core::flow::Regime::Thin,
            ..spec.clone()
        },
        &stop,
    )?;
    let mut notes: Vec<String> = orders
        .iter()
        .zip(&scan)
        .map(|(d, (a, _))| {
            format!(
                "s11, s22, s33 = {}, {}, {}: {}, {} triplets per vertical, order {}, \
                 segregation index {}",
                d[0],
                d[1],
                d[2],
                verdict_name(a.verdict),
                num(a.layering.layer_pairs, 2),
                order_name(a),
                num(a.segregation.index, 2)
            )
        })
        .collect();
    notes.push(format!(
        "thin flow, s11, s22, s33 = 4, 5, 6: {}, {} triplets per vertical, order {}",
        verdict_name(thin.0.verdict),
        num(thin.0.layering.layer_pairs, 2),
        order_name(&thin.0)
    ));
    notes.push(
        "The order of the layers follows the size of the grains, not the rank of their \
         roughness: every layered pile of the scan lays small, medium, large from the \
         bottom, the order in which the kink stops them (the smaller grains screen the \
         larger ones in thick flow). What the roughness decides is whether there are \
         layers at all: with s33 < s11 (the largest grains the smoothest on themselves) \
         the pile segregates, or keeps a narrow band of layers."
            .into(),
    );
    let layered_orders: Vec<String> = scan
        .iter()
        .filter(|(a, _)| a.verdict.is_layered())
        .map(|(a, _)| order_name(a))
        .collect();
    let by_size = !layered_orders.is_empty() && layered_orders.iter().all(|o| o == "1-2-3");
    let (reversed, _) = &scan[5];
    let checks = vec![
        Check::new(
            "s11 < s22 < s33: triplets",
            format!(
                "{}, {} triplets per vertical, wavelength {}",
                verdict_name(run.verdict),
                num(run.layer_pairs, 2),
                num(run.wavelength, 1)
            ),
            "stratified".into(),
            run.verdict == Verdict::Stratified,
        ),
        Check::new(
            "the triplets' order, bottom first",
            format!("{} in {:.0}% of the triplets", order_name(a), 100.0 * share),
            "1-2-3 (small, medium, large) in 90% or more".into(),
            order == [1, 2, 3] && share >= 0.9,
        ),
        Check::new(
            "eq. (48, conser) with R^0 = N1 + N2 + N3",
            format!(
                "wavelength {}, (N1 + N2 + N3)(1 + v_up)/v_up = {} (v_up = {})",
                num(run.wavelength, 1),
                num(predicted, 1),
                num(kink.kink_speed, 3)
            ),
            "within 10%".into(),
            off(predicted, run.wavelength) < 0.1,
        ),
        Check::new(
            "reversed roughness s11 > s22 > s33",
            format!(
                "{} (segregation index {})",
                verdict_name(reversed.verdict),
                num(reversed.segregation.index, 2)
            ),
            "segregated".into(),
            reversed.verdict == Verdict::Segregated,
        ),
        Check::new(
            "the order of the layers when the roughness is in another order",
            format!(
                "{} layered piles, orders {}",
                layered_orders.len(),
                layered_orders.join(", ")
            ),
            "1-2-3 in every layered pile".into(),
            by_size,
        ),
    ];
    Ok(vec![Case {
        title: "Three species: triplets".into(),
        claim: "Beyond the paper (docs/model.md, \"More than two species\"): the experiments' \
                ternary mixtures stratify into repeating triplets of layers. In the lattice \
                model of three species whose roughness grows with size (s11 < s22 < s33), \
                the kink lays triplets small, medium, large, and eq. (48, conser) holds with \
                R^0 = N1 + N2 + N3."
            .into(),
        setup: "examples/ternary.toml (L = 200, N1 = N2 = N3 = 10, thick flow, epsilon = 1, \
                s11 = 4, s12 = 7, s13 = 8, s21 = 2, s22 = 5, s23 = 7, s31 = 1, s32 = 3, \
                s33 = 6, to height 1800); then s11, s22, s33 in each order of 4, 5, 6, the \
                cross slopes kept; and the example in thin flow."
            .into(),
        figures,
        checks,
        notes,
    }])
}

/// Noisy pouring: Fig. 3a poured at random and with rough grains, over the noise and the
/// flux; and the wavelength of a random stream against that of packets.
pub fn noise(work: &Workspace) -> Result<Vec<Case>> {
    let (dir, example) = work.run(
        "fig3a-random",
        "examples/fig3a-random.toml",
        FIG3A_RANDOM,
        &[],
    )?;
    let (strong_dir, strong) = work.run(
        "fig3a-random-q4",
        "examples/fig3a-random.toml",
        FIG3A_RANDOM,
        &["lattice.slope_noise=4".into()],
    )?;
    let mut figures = vec![
        Figure {
            caption: "examples/fig3a-random.toml: Fig. 3a poured at random, slope_noise = 2".into(),
            ..work.keep(&dir.join("pile.png"), "fig3a-random.png")?
        },
        Figure {
            caption: "The same with slope_noise = 4: no layers".into(),
            ..work.keep(&strong_dir.join("pile.png"), "fig3a-random-q4.png")?
        },
    ];
    let (fig3a, stop) = lattice_of("examples/fig3a.toml", FIG3A)?;
    let with = |n: u32, pouring: Pouring, q: u32| LatticeSpec {
        pour: vec![n, n],
        pouring,
        slope_noise: q,
        ..fig3a.clone()
    };

    // The noise, for packets and a random stream at N = 10, and for a random stream at
    // N = 4 and 20.
    let noises: Vec<u32> = (0..=6).collect();
    let streams = [
        ("packets, N = 10", 10, Pouring::Packets),
        ("random, N = 4", 4, Pouring::Random),
        ("random, N = 10", 10, Pouring::Random),
        ("random, N = 20", 20, Pouring::Random),
    ];
    let grid: Vec<(usize, u32)> = (0..streams.len())
        .flat_map(|s| noises.iter().map(move |&q| (s, q)))
        .collect();
    let scan: Vec<Analysis> = grid
        .par_iter()
        .map(|&(s, q)| analysed(with(streams[s].1, streams[s].2, q), &stop).map(|r| r.0))
        .collect::<Result<_>>()?;
    let at = |s: usize, q: u32| &scan[s * noises.len() + q as usize];
    let series = |pick: fn(&Analysis) -> f64| -> Vec<Series> {
        streams
            .iter()
            .enumerate()
            .map(|(s, (name, _, _))| {
                Series::line(
                    name,
                    noises
                        .iter()
                        .map(|&q| (f64::from(q), pick(at(s, q))))
                        .collect(),
                )
            })
            .collect()
    };
    chart(
        &work.figure("noise-layers.svg"),
        "Fig. 3a with rough grains: layer pairs against the slope noise",
        (
            "slope_noise q",
            "layer pairs per vertical (0 unless stratified)",
        ),
        &series(|a| {
            if a.verdict == Verdict::Stratified {
                a.layering.layer_pairs
            } else {
                0.0
            }
        }),
    )?;
    chart(
        &work.figure("noise-segregation.svg"),
        "Fig. 3a with rough grains: segregation index against the slope noise",
        ("slope_noise q", "segregation index"),
        &series(|a| a.segregation.index),
    )?;
    figures.push(Figure {
        file: "noise-layers.svg".into(),
        caption: "Layer pairs of stratified piles (0 for the others) against q".into(),
    });
    figures.push(Figure {
        file: "noise-segregation.svg".into(),
        caption: "Segregation index against q".into(),
    });
    // The first noise at which each stream no longer stratifies.
    let stops: Vec<Option<u32>> = (0..streams.len())
        .map(|s| {
            noises
                .iter()
                .copied()
                .find(|&q| at(s, q).verdict != Verdict::Stratified)
        })
        .collect();
    let mut notes: Vec<String> = (0..streams.len())
        .map(|s| {
            let name = streams[s].0;
            match stops[s] {
                Some(0) => format!("{name}: not stratified even without noise"),
                Some(q) => {
                    let beyond = (q..=6).all(|q| at(s, q).verdict != Verdict::Stratified);
                    format!(
                        "{name}: stratified up to slope_noise = {}, not at {q}{}",
                        q - 1,
                        if beyond {
                            " nor beyond"
                        } else {
                            " (stratified again above)"
                        }
                    )
                }
                None => format!("{name}: stratified over the whole scan"),
            }
        })
        .collect();
    for (s, (name, _, _)) in streams.iter().enumerate() {
        let row: Vec<String> = noises
            .iter()
            .map(|&q| {
                let a = at(s, q);
                format!(
                    "q = {q}: {} {}",
                    verdict_name(a.verdict),
                    num(a.layering.layer_pairs, 1)
                )
            })
            .collect();
        notes.push(format!("{name}: {}", row.join(", ")));
    }
    let random_smooth = at(2, 0);
    let mut checks = vec![
        Check::new(
            "random stream, smooth grains (q = 0), N = 10",
            format!(
                "{} ({} layer pairs)",
                verdict_name(random_smooth.verdict),
                num(random_smooth.layering.layer_pairs, 2)
            ),
            "stratified".into(),
            random_smooth.verdict == Verdict::Stratified,
        ),
        Check::new(
            "examples/fig3a-random.toml (random, q = 2)",
            format!(
                "{} ({} layer pairs, kink speed {})",
                verdict_name(example.verdict),
                num(example.layer_pairs, 2),
                num(example.kink_speed, 3)
            ),
            "stratified".into(),
            example.verdict == Verdict::Stratified,
        ),
        Check::new(
            "small noise, q = 1, every stream",
            (0..streams.len())
                .map(|s| verdict_name(at(s, 1).verdict))
                .collect::<Vec<_>>()
                .join(", "),
            "stratified".into(),
            (0..streams.len()).all(|s| at(s, 1).verdict == Verdict::Stratified),
        ),
        Check::new(
            "strong noise: where stratification stops",
            format!(
                "q = 4 example: {} (segregation index {}); q = 6: {}",
                verdict_name(strong.verdict),
                num(strong.analysis.pile.segregation.index, 2),
                (0..streams.len())
                    .map(|s| verdict_name(at(s, 6).verdict))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            "not stratified".into(),
            strong.verdict != Verdict::Stratified
                && (0..streams.len()).all(|s| at(s, 6).verdict != Verdict::Stratified),
        ),
    ];
    notes.push(
        "The noise is to be read against the differences of the repose slopes, 1 and 2 \
         cells here (s22 - s11 = 1, s12 - s22 = s11 - s21 = 2): the layers outlive shifts \
         of several times those, and the fewer grains a step pours, the more noise they \
         outlive."
            .into(),
    );
    // The noise each random stream's layers survive, N = 4, 10, 20.
    let survived: Vec<u32> = stops[1..]
        .iter()
        .map(|s| s.map_or(7, |q| q.saturating_sub(1)))
        .collect();
    checks.push(Check::new(
        "the noise the layers outlive falls as the flux grows",
        format!(
            "random N = 4, 10, 20: stratified up to q = {}",
            survived
                .iter()
                .map(u32::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
        "falling with N".into(),
        survived.windows(2).all(|w| w[0] >= w[1]) && survived[0] > survived[2],
    ));
    let mut cases = vec![Case {
        title: "Noisy pouring: a random stream and rough grains".into(),
        claim: "Beyond the paper (docs/model.md, \"Noisy pouring\"): real pouring is a random \
                stream, not packets, and real grains are irregular. Fig. 3a's stratification \
                survives a random stream and small slope noise, and stops once the noise \
                outweighs the differences of the repose slopes; where it stops depends on \
                the flux."
            .into(),
        setup: "Fig. 3a (L = 200, thick flow, epsilon = 1, s11 = 4, s12 = 7, s21 = 2, \
                s22 = 5, to height 900), seed 1, slope_noise q from 0 to 6, in packets of \
                N1 = N2 = 10 and as random streams of N = N1 = N2 = 4, 10 and 20; \
                examples/fig3a-random.toml (random, q = 2) and the same with q = 4."
            .into(),
        figures,
        checks,
        notes,
    }];
    cases.push(random_wavelength(work, &fig3a)?);
    Ok(cases)
}

/// The wavelength against the flux for a random stream and for packets.
fn random_wavelength(work: &Workspace, fig3a: &LatticeSpec) -> Result<Case> {
    let flux = [3u32, 5, 8, 12, 16, 20];
    let stop = LatticeStop::at_height(1800);
    let runs: Vec<(Analysis, Kink)> = [Pouring::Packets, Pouring::Random]
        .iter()
        .flat_map(|&pouring| flux.iter().map(move |&n| (pouring, n)))
        .collect::<Vec<_>>()
        .par_iter()
        .map(|&(pouring, n)| {
            analysed(
                LatticeSpec {
                    pour: vec![n, n],
                    columns: 400,
                    pouring,
                    ..fig3a.clone()
                },
                &stop,
            )
        })
        .collect::<Result<_>>()?;
    let (packets, random) = runs.split_at(flux.len());
    let points = |runs: &[(Analysis, Kink)]| -> Vec<(f64, f64)> {
        flux.iter()
            .zip(runs)
            .map(|(&n, r)| (f64::from(n), r.0.layering.wavelength))
            .collect()
    };
    let predicted = |runs: &[(Analysis, Kink)]| -> Vec<(f64, f64)> {
        flux.iter()
            .zip(runs)
            .map(|(&n, r)| (f64::from(n), r.1.predicted_wavelength))
            .collect()
    };
    chart(
        &work.figure("random-wavelength.svg"),
        "Lattice: wavelength against the flux, a random stream and packets",
        ("N = N1 = N2 (grains per step)", "wavelength (rows)"),
        &[
            Series::dots("packets", points(packets)),
            Series::dots("random stream", points(random)),
            Series::dashed("eq. (48, conser), packets", predicted(packets)),
            Series::dashed("eq. (48, conser), random stream", predicted(random)),
        ],
    )?;
    let (slope_r, intercept_r, r2_r) = fit(&points(random));
    let (slope_p, _, _) = fit(&points(packets));
    let all_stratified = random.iter().all(|r| r.0.verdict == Verdict::Stratified);
    let speeds: Vec<f64> = random.iter().map(|r| r.1.kink_speed).collect();
    let speed_spread = speeds
        .iter()
        .map(|&s| off(s, speeds[0]))
        .fold(0.0, f64::max);
    let notes = flux
        .iter()
        .zip(packets.iter().zip(random))
        .map(|(n, (p, r))| {
            format!(
                "N = {n}: packets wavelength {} (eq. (48, conser) {}), random {} (eq. (48, conser) {}, \
                 v_up {}), ratio {}",
                num(p.0.layering.wavelength, 1),
                num(p.1.predicted_wavelength, 1),
                num(r.0.layering.wavelength, 1),
                num(r.1.predicted_wavelength, 1),
                num(r.1.kink_speed, 3),
                num(r.0.layering.wavelength / p.0.layering.wavelength, 2)
            )
        })
        .chain([
            "A random stream lays thinner pairs than packets, the more so the larger the \
             flux, although its kink climbs at the same speed: eq. (48, conser), which holds for \
             packets, over-predicts its pairs at large N. The layers a random stream lays \
             are split by the stream's own fluctuations into more, thinner pairs than the \
             kink's period alone would lay (docs/validation.md leaves this measured, not \
             explained)."
                .to_string(),
        ])
        .collect();
    Ok(Case {
        title: "Noisy pouring: the wavelength of a random stream".into(),
        claim: "Beyond the paper: how the wavelength against the flux (section V.C, linear \
                for packets) changes when the stream is random."
            .into(),
        setup: "Fig. 3a's slopes, L = 400, N1 = N2 = N from 3 to 20, to height 1800, in \
                packets and as a random stream (seed 1)."
            .into(),
        figures: vec![Figure {
            file: "random-wavelength.svg".into(),
            caption: "Wavelength against N, packets and a random stream, with eq. (48, conser) \
                      from each run's v_up"
                .into(),
        }],
        checks: vec![
            Check::new(
                "a random stream stratifies at every N",
                format!(
                    "{} of {}",
                    random
                        .iter()
                        .filter(|r| r.0.verdict == Verdict::Stratified)
                        .count(),
                    flux.len()
                ),
                "all".into(),
                all_stratified,
            ),
            Check::new(
                "its wavelength grows with N",
                format!(
                    "lambda = {slope_r:.2} N + {intercept_r:.1}, R^2 = {r2_r:.3} (packets: \
                     slope {slope_p:.2})"
                ),
                "slope > 0, R^2 >= 0.95".into(),
                slope_r > 0.0 && r2_r >= 0.95,
            ),
            Check::new(
                "its kink climbs at one speed whatever N",
                format!(
                    "v_up from {} to {}",
                    num(speeds.iter().copied().fold(f64::INFINITY, f64::min), 3),
                    num(speeds.iter().copied().fold(0.0, f64::max), 3)
                ),
                "within 15%".into(),
                speed_spread < 0.15,
            ),
        ],
        notes,
    })
}
