//! The lattice model's cases: Fig. 3a and 3b with the frames of Fig. 4, and the wavelength
//! against the flux with the kink's conservation law.

use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use strata_core::analysis::{self, Verdict};
use strata_core::lattice::{LatticeParams, LatticeSpec, LatticeStop};
use strata_files::config::{Every, ModelConfig, RunConfig};

use super::continuum::verdict_name;
use super::{fit, num, off, Case, Check, Figure, Workspace};
use crate::plots::{chart, Series};

const FIG3A: &str = include_str!("../../../../examples/fig3a.toml");
const FIG3B: &str = include_str!("../../../../examples/fig3b.toml");

/// Fig. 3a (stratification), Fig. 3b (segregation) and Fig. 4 (the kink climbing).
pub fn fig3_and_fig4(work: &Workspace) -> Result<Vec<Case>> {
    let (a_dir, a) = work.run(
        "fig3a",
        "examples/fig3a.toml",
        FIG3A,
        &["output.frame_pngs=true".into()],
    )?;
    let (b_dir, b) = work.run("fig3b", "examples/fig3b.toml", FIG3B, &[])?;
    let mut figures = vec![
        Figure {
            caption: "Fig. 3a: s11 = 4, s22 = 5 (delta = 1 > 0); small grains light, large dark"
                .into(),
            ..work.keep(&a_dir.join("pile.png"), "fig3a.png")?
        },
        Figure {
            caption: "Fig. 3b: s11 = 5, s22 = 4 (delta = -1 < 0)".into(),
            ..work.keep(&b_dir.join("pile.png"), "fig3b.png")?
        },
    ];
    // Fig. 4: four frames of the last climb of the kink, from its start to its end.
    let kink = a.analysis.kink.as_ref().context("fig3a: no kink")?;
    let climbs = &kink.climbs;
    let last = climbs.last().context("fig3a: the kink never climbed")?;
    let (start, end) = (last.start, last.end);
    // The interval the animation came to (examples/fig3a.toml spreads its frames).
    let every = match a.frames.as_ref().and_then(|f| f.every) {
        Some(Every::Steps(every)) => every as f64,
        _ => bail!("fig3a: no animation recorded"),
    };
    for k in 0..4 {
        let step = start + (end - start) * f64::from(k) / 3.0;
        let frame = ((step / every).round() as u64).max(1);
        let name = format!("fig4-{}.png", k + 1);
        figures.push(Figure {
            caption: format!(
                "Fig. 4, frame {} of 4: step {}, the kink {} (rolling grains blue and red)",
                k + 1,
                frame as f64 * every,
                [
                    "starting at the wall",
                    "climbing",
                    "climbing",
                    "reaching the top"
                ][k as usize]
            ),
            ..work.keep(&a_dir.join(format!("frames/{frame:05}.png")), &name)?
        });
    }
    let speeds: Vec<f64> = climbs
        .iter()
        .skip(climbs.len() / 2)
        .map(|c| c.speed)
        .collect();
    let v_up = kink.kink_speed;
    let worst = speeds.iter().map(|s| off(*s, v_up)).fold(0.0, f64::max);
    Ok(vec![Case {
        title: "Fig. 3 and 4: lattice stratification and segregation, the kink".into(),
        claim: "Section II: stratification when the large grains are the rougher \
                (s22 > s11), segregation otherwise (Fig. 3a, 3b); the layers are built by a \
                kink that climbs the pile at a steady speed (Fig. 4)."
            .into(),
        setup: "examples/fig3a.toml (L = 200, N1 = N2 = 10, thick flow, epsilon = 1, s11 = 4, \
                s12 = 7, s21 = 2, s22 = 5, to height 900) and examples/fig3b.toml (the same \
                with s11 = 5, s22 = 4)."
            .into(),
        figures,
        checks: vec![
            Check::new(
                "Fig. 3a verdict",
                format!(
                    "{} ({} layer pairs, wavelength {})",
                    verdict_name(a.verdict),
                    num(a.layer_pairs, 2),
                    num(a.wavelength, 1)
                ),
                "stratified".into(),
                a.verdict == Verdict::Stratified,
            ),
            Check::new(
                "Fig. 3b verdict",
                format!(
                    "{} (segregation index {})",
                    verdict_name(b.verdict),
                    num(b.analysis.pile.segregation.index, 2)
                ),
                "segregated".into(),
                b.verdict == Verdict::Segregated,
            ),
            Check::new(
                "Fig. 4: the later climbs share one speed",
                format!(
                    "v_up = {} columns per step, {} climbs within {:.0}% of it",
                    num(v_up, 3),
                    speeds.len(),
                    100.0 * worst
                ),
                "within 10%".into(),
                speeds.len() >= 2 && worst < 0.1,
            ),
        ],
        notes: vec![],
    }])
}

/// The lattice wavelength against `N1 = N2 = N`, and against the conservation law.
pub fn wavelength_against_flux(work: &Workspace) -> Result<Vec<Case>> {
    let flux: Vec<u32> = (3..=20).collect();
    let ModelConfig::Lattice { params, .. } =
        RunConfig::parse("examples/fig3a.toml", FIG3A, &[])?.into_model()
    else {
        anyhow::bail!("examples/fig3a.toml: not a lattice run");
    };
    let fig3a = params.to_spec();
    let measured: Vec<(f64, f64, f64)> = flux
        .par_iter()
        .map(|&n| {
            let params = LatticeParams::new(LatticeSpec {
                pour: vec![n, n],
                columns: 400,
                ..fig3a.clone()
            })?;
            let (_, a, kink) = analysis::run_lattice(params, &LatticeStop::at_height(1800));
            Ok((
                a.layering.wavelength,
                kink.kink_speed,
                kink.predicted_wavelength,
            ))
        })
        .collect::<Result<_>>()?;
    let law: Vec<(f64, f64)> = flux
        .iter()
        .zip(&measured)
        .map(|(&n, m)| (f64::from(n), m.0))
        .collect();
    let (slope, intercept, r2) = fit(&law);
    chart(
        &work.figure("lattice-wavelength.svg"),
        "Lattice: layer-pair thickness against the flux",
        ("N = N1 = N2 (grains per step)", "wavelength (rows)"),
        &[
            Series::dots("measured", law.clone()),
            Series::line(
                &format!("fit {slope:.2} N + {intercept:.1}"),
                law.iter().map(|p| (p.0, slope * p.0 + intercept)).collect(),
            ),
        ],
    )?;
    let against: Vec<(f64, f64)> = measured.iter().map(|m| (m.2, m.0)).collect();
    let top = against.iter().map(|p| p.0.max(p.1)).fold(0.0, f64::max);
    chart(
        &work.figure("lattice-conservation.svg"),
        "Lattice: measured wavelength against (N1 + N2)(v + v_up)/v_up",
        ("(N1 + N2)(v + v_up)/v_up", "measured wavelength"),
        &[
            Series::dots("runs, N = 3 to 20", against.clone()),
            Series::dashed("equality", vec![(0.0, 0.0), (top, top)]),
        ],
    )?;
    let speeds: Vec<(f64, f64)> = flux
        .iter()
        .zip(&measured)
        .map(|(&n, m)| (f64::from(n), m.1))
        .collect();
    chart(
        &work.figure("lattice-kink-speed.svg"),
        "Lattice: kink speed against the flux",
        ("N = N1 = N2", "v_up (columns per step)"),
        &[Series::dots("v_up", speeds.clone())],
    )?;
    let worst = measured.iter().map(|m| off(m.2, m.0)).fold(0.0, f64::max);
    let worst_at = flux[measured
        .iter()
        .enumerate()
        .max_by(|a, b| off(a.1 .2, a.1 .0).total_cmp(&off(b.1 .2, b.1 .0)))
        .map_or(0, |(i, _)| i)];
    let rows: Vec<String> = flux
        .iter()
        .zip(&measured)
        .map(|(n, m)| {
            format!(
                "N = {n}: wavelength {}, v_up {}, predicted {}",
                num(m.0, 1),
                num(m.1, 3),
                num(m.2, 1)
            )
        })
        .collect();
    Ok(vec![Case {
        title: "Lattice: wavelength against the flux, and the kink's conservation law".into(),
        claim: "Section V.C: the layer-pair thickness grows linearly with the flux, and \
                lambda = (v + v_up)/v_up R^0 (eq. (48, conser), mu_fluid = mu_bulk in the models), \
                with R^0 = N1 + N2 and v = 1 column per step in the lattice."
            .into(),
        setup: "Fig. 3a's slopes (s11 = 4, s12 = 7, s21 = 2, s22 = 5, epsilon = 1, thick flow), \
                L = 400, N1 = N2 = N from 3 to 20, to height 1800."
            .into(),
        figures: vec![
            Figure {
                file: "lattice-wavelength.svg".into(),
                caption: "Wavelength against N with the least-squares line".into(),
            },
            Figure {
                file: "lattice-conservation.svg".into(),
                caption: "Measured wavelength against the one the measured v_up predicts".into(),
            },
            Figure {
                file: "lattice-kink-speed.svg".into(),
                caption: "Kink speed v_up against N".into(),
            },
        ],
        checks: vec![
            Check::new(
                "linear in N",
                format!("lambda = {slope:.2} N + {intercept:.1}, R^2 = {r2:.4}"),
                "R^2 >= 0.99".into(),
                r2 >= 0.99,
            ),
            Check::new(
                "eq. (48, conser), every N",
                format!("largest difference {:.1}% (N = {worst_at})", 100.0 * worst),
                "within 10%".into(),
                worst < 0.1,
            ),
        ],
        notes: rows,
    }])
}
