//! The continuum model's cases: the generalized repose angles (Fig. 5), thick-flow
//! stratification and segregation (Fig. 6a, 6b) on two grids, and the thin-flow transition
//! between them, shifted to `delta_c < 0` by the cross rates.

use anyhow::{bail, Result};
use rayon::prelude::*;
use strata_core::analysis::{self, Analysis, Verdict};
use strata_core::continuum::{Continuum, ContinuumParams, ContinuumStop};
use strata_files::config::{ModelConfig, RunConfig};

use super::{num, Case, Check, Figure, Workspace};
use crate::plots::{chart, Series};
use crate::render::Reduction;

pub const FIG6A: &str = include_str!("../../../../examples/fig6a.toml");
pub const FIG6B: &str = include_str!("../../../../examples/fig6b.toml");
pub const THIN: &str = include_str!("../../../../examples/continuum-thin-stratified.toml");

/// The continuum parameters and stop of a built-in file with overrides.
pub fn params(file: &str, text: &str, overrides: &[String]) -> Result<(ContinuumParams, f64)> {
    match RunConfig::parse(file, text, overrides)?.into_model() {
        ModelConfig::Continuum { params, stop } => Ok((params, stop.time())),
        ModelConfig::Lattice { .. } => bail!("{file}: not a continuum run"),
    }
}

fn verdict_text(a: &Analysis) -> String {
    format!(
        "{} ({} pairs, wavelength {}, index {})",
        verdict_name(a.verdict),
        num(a.layering.layer_pairs, 2),
        num(a.layering.wavelength, 2),
        num(a.segregation.index, 2)
    )
}

pub fn verdict_name(v: Verdict) -> &'static str {
    v.name()
}

/// The picture of the deposit of the 400-cell run of Fig. 6a (`a`) or Fig. 6b, drawn as
/// `strata run` draws `deposit.png`.
fn deposit_figure(
    work: &Workspace,
    runs: &[(usize, bool, Analysis, Continuum)],
    a: bool,
    name: &str,
    caption: &str,
) -> Result<Figure> {
    let (file, text) = if a {
        ("examples/fig6a.toml", FIG6A)
    } else {
        ("examples/fig6b.toml", FIG6B)
    };
    let output = RunConfig::parse(file, text, &[])?.output().clone();
    let model = &runs
        .iter()
        .find(|r| r.0 == 400 && r.1 == a)
        .expect("every run was made")
        .3;
    let options = crate::run::picture_options(&output, output.picture_pixels, Reduction::Mean);
    let picture = crate::run::continuum::deposit_picture(model, &output, &options);
    crate::render::write_png(&work.figure(name), &picture)?;
    Ok(Figure {
        file: name.into(),
        caption: caption.into(),
    })
}

/// Fig. 6a and 6b on two grids, and Fig. 5 with the slopes the runs stand at.
pub fn fig5_and_fig6(work: &Workspace) -> Result<Vec<Case>> {
    let grids = [200, 400, 800];
    // Fig. 6a and 6b on each grid, and the variant of Fig. 6b without cross-amplification
    // (g12 = g21 = 0) on 400 cells, marked by cells = 0.
    let runs: Vec<(usize, bool, Analysis, Continuum)> = grids
        .iter()
        .flat_map(|&cells| [(cells, true), (cells, false)])
        .chain([(0, false)])
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|(cells, a)| {
            let (file, text) = if a {
                ("examples/fig6a.toml", FIG6A)
            } else {
                ("examples/fig6b.toml", FIG6B)
            };
            let overrides: Vec<String> = if cells == 0 {
                vec![
                    "continuum.g12=0".into(),
                    "continuum.g21=0".into(),
                    "continuum.cells=400".into(),
                ]
            } else {
                vec![format!("continuum.cells={cells}")]
            };
            let (p, time) = params(file, text, &overrides)?;
            let (model, analysis, _) = analysis::run_continuum(p, &ContinuumStop::new(time)?);
            Ok((cells, a, analysis, model))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut checks = Vec::new();
    for (cells, a, analysis, _) in runs.iter().filter(|r| r.0 > 0) {
        let (name, want) = if *a {
            ("Fig. 6a", Verdict::Stratified)
        } else {
            ("Fig. 6b", Verdict::Segregated)
        };
        checks.push(Check::new(
            &format!("{name}, {cells} cells: the paper's verdict"),
            verdict_text(analysis),
            verdict_name(want).into(),
            analysis.verdict == want,
        ));
    }
    for (a, name) in [(true, "Fig. 6a"), (false, "Fig. 6b")] {
        let verdicts: Vec<Verdict> = runs
            .iter()
            .filter(|r| r.0 > 0 && r.1 == a)
            .map(|r| r.2.verdict)
            .collect();
        checks.push(Check::new(
            &format!("{name}: one verdict on every grid"),
            verdicts
                .iter()
                .map(|v| verdict_name(*v))
                .collect::<Vec<_>>()
                .join(", "),
            "the same on 200, 400 and 800 cells".into(),
            verdicts.windows(2).all(|w| w[0] == w[1]),
        ));
    }
    let variant = &runs
        .iter()
        .find(|r| r.0 == 0)
        .expect("every run was made")
        .2;
    checks.push(Check::new(
        "Fig. 6b with g12 = g21 = 0 (400 cells)",
        verdict_text(variant),
        "segregated".into(),
        variant.verdict == Verdict::Segregated,
    ));
    let describe = |a: &Analysis| {
        let band = a.profile.layered_band.map_or("no layers".to_string(), |b| {
            format!("layered from {:.1} to {:.1} of L", b.from, b.to)
        });
        let tenths: Vec<String> = a.profile.phi1_by_tenth.iter().map(|p| num(*p, 2)).collect();
        format!("{band}; phi1 by tenth {}", tenths.join(" "))
    };
    let at = |cells: usize, a: bool| {
        &runs
            .iter()
            .find(|r| r.0 == cells && r.1 == a)
            .expect("every run was made")
            .2
    };
    let fig6 = Case {
        title: "Fig. 6: continuum thick flow, stratification and segregation".into(),
        claim: "Section IV.B: with percolation, the pile stratifies when the large grains \
                are the rougher (Fig. 6a, theta22 = 0.6 > theta11 = 0.5) and segregates, \
                small grains on top, when the small grains are (Fig. 6b, theta11 = 0.7 > \
                theta22 = 0.5), with a small mixing region between the two species."
            .into(),
        setup: "examples/fig6a.toml: L = 50, thick flow, R1_0 = R2_0 = 1, epsilon = 0.25, v = 1, \
                theta11 = 0.5, theta12 = 0.9, theta21 = 0.2, theta22 = 0.6, g11 = g22 = 1, \
                g12 = g21 = 0.1, wall, t = 800; examples/fig6b.toml the same with \
                theta11 = 0.7, theta22 = 0.5. Pictures on 400 cells; verdicts on 200, 400 and \
                800 cells; Fig. 6b also without cross-amplification (g12 = g21 = 0)."
            .into(),
        figures: vec![
            deposit_figure(
                work,
                &runs,
                true,
                "fig6a.png",
                "Fig. 6a, 400 cells: the deposit, phi1 from black (large) to light (small)",
            )?,
            deposit_figure(work, &runs, false, "fig6b.png", "Fig. 6b, 400 cells")?,
        ],
        checks,
        notes: vec![
            format!(
                "Fig. 6a, 400 cells: {}. The lower part is large-rich with the epsilon share \
                 of small grains (section IV.B), modulated (modulation {} in the eighth \
                 tenth) but never small-rich: a mixture, not layers (docs/analysis.md).",
                describe(at(400, true)),
                num(at(400, true).profile.modulation_by_tenth[7], 2)
            ),
            format!(
                "Fig. 6b, 400 cells: {}. Small grains on top, large grains below, and a band \
                 of thin layers in the centre where the paper speaks of a small mixing \
                 region; without cross-amplification: {} ({}).",
                describe(at(400, false)),
                verdict_name(variant.verdict),
                describe(variant)
            ),
        ],
    };

    // Fig. 5: the angles of docs/model.md, and where the runs' surfaces stand.
    let lines = |p: &ContinuumParams| {
        let at = |a: f64, b: f64| vec![(0.0, a), (1.0, b)];
        (at(p.theta11, p.theta12), at(p.theta21, p.theta22))
    };
    let mut figures = Vec::new();
    let mut checks = Vec::new();
    let mut notes = Vec::new();
    for (name, file, text, stratifies) in [
        ("fig5-6a.svg", "examples/fig6a.toml", FIG6A, true),
        ("fig5-6b.svg", "examples/fig6b.toml", FIG6B, false),
    ] {
        let (p, _) = params(file, text, &[])?;
        let run = runs
            .iter()
            .find(|r| r.0 == 400 && r.1 == stratifies)
            .expect("every run was made");
        let (repose, model) = (&run.2.repose, &run.3);
        let (theta1, theta2) = lines(&p);
        chart(
            &work.figure(name),
            &format!(
                "Generalized repose angles, theta11 = {}, theta22 = {}",
                p.theta11, p.theta22
            ),
            (
                "phi2 (fraction of large grains on the surface)",
                "angle (tangent)",
            ),
            &[
                Series::line("theta_1(phi2): small grains rolling", theta1),
                Series::line("theta_2(phi2): large grains rolling", theta2),
                Series::dots(
                    "slopes of the run's small-rich and large-rich surface",
                    vec![(0.0, repose.small_surface), (1.0, repose.large_surface)],
                ),
            ],
        )?;
        figures.push(Figure {
            file: name.into(),
            caption: format!(
                "{}: theta_1 and theta_2 against phi2 ({}), with the mean slopes of the \
                 run's surface where it is small-rich (at phi2 = 0) and large-rich (at \
                 phi2 = 1), 400 cells",
                file,
                if stratifies {
                    "theta11 < theta22"
                } else {
                    "theta11 > theta22"
                }
            ),
        });
        let order = |a: f64, b: f64| if a > b { ">" } else { "<" };
        let same_order = (repose.small_surface > repose.large_surface) == (p.theta11 > p.theta22);
        let text = format!(
            "small-rich {} {} large-rich {}",
            num(repose.small_surface, 3),
            order(repose.small_surface, repose.large_surface),
            num(repose.large_surface, 3)
        );
        if stratifies {
            notes.push(format!(
                "{file}: the surface is small-rich and large-rich in turn as the layers are \
                 laid; {text} (theta11 = {}, theta22 = {}).",
                p.theta11, p.theta22
            ));
        } else {
            checks.push(Check::new(
                &format!("{file}: the segregated parts stand in the order of theta11, theta22"),
                text,
                format!("small-rich {} large-rich", order(p.theta11, p.theta22)),
                same_order,
            ));
            // Section IV.B: where R1 > epsilon only small grains meet the surface, which
            // stands near theta11; "except for a small region where R1 < epsilon" the rest
            // is large grains, near theta22.
            let theta = model.theta();
            let dx = model.dx();
            let upper: Vec<f64> = (0..p.cells)
                .filter(|&i| model.r1()[i] > p.epsilon)
                .map(|i| theta[i])
                .collect();
            let upper_slope = upper.iter().sum::<f64>() / upper.len() as f64;
            let stretch = (0..p.cells)
                .filter(|&i| model.r1()[i] <= p.epsilon && model.phi1()[i] >= 0.5)
                .count() as f64
                * dx;
            checks.push(Check::new(
                &format!("{file}: the part where R1 > epsilon stands near theta11"),
                format!(
                    "{} (mean over x < {})",
                    num(upper_slope, 3),
                    num(upper.len() as f64 * dx, 1)
                ),
                format!("{} +- 0.05", p.theta11),
                (upper_slope - p.theta11).abs() <= 0.05,
            ));
            checks.push(Check::new(
                &format!("{file}: the large-rich part stands near theta22"),
                num(repose.large_surface, 3),
                format!("{} +- 0.1", p.theta22),
                (repose.large_surface - p.theta22).abs() <= 0.1,
            ));
            notes.push(format!(
                "{file}: the surface is small-rich with R1 <= epsilon over {} of the silo's \
                 {} (the paper: \"a small region\"); there the surface stands lower, {} on \
                 average over the small-rich part, the small grains being captured slowly \
                 from a thin rolling layer.",
                num(stretch, 1),
                p.length,
                num(repose.small_surface, 3)
            ));
        }
    }
    let fig5 = Case {
        title: "Fig. 5: generalized angles of repose".into(),
        claim: "Section IV.A: the angle at which a rolling grain of species a stops depends \
                on the composition of the surface, theta_a(phi2), linearly between theta_a1 \
                and theta_a2 (docs/model.md), with theta21 < theta11 and theta22 < theta12; the \
                two orderings of theta11 and theta22 give stratification or segregation."
            .into(),
        setup: "The angles of Fig. 6a and Fig. 6b; the slopes measured at the end of the runs \
                of the Fig. 6 case (400 cells): the mean slope of the small-rich and of the \
                large-rich surface between 10% and 90% of the pile's extent, and the mean \
                angle where R1 > epsilon (section IV.B: there only small grains meet the \
                surface)."
            .into(),
        figures,
        checks,
        notes,
    };
    Ok(vec![fig5, fig6])
}

/// The verdicts of a scan over `delta = theta22 - theta11` (about `centre`) and the cross
/// rates `g12 = g21`, on 200 cells of a built-in run file, and per rate the boundary
/// `delta_c` between two deltas of the scan that the fewest runs contradict (layered below
/// it, or not layered above it; of equals, the highest), with the number of runs on the
/// wrong side.
struct Scan {
    points: Vec<(f64, f64)>,
    verdicts: Vec<Verdict>,
    delta_c: Vec<(f64, f64)>,
    contradicting: Vec<usize>,
    /// Whether every delta > 0 gives layers, for every rate.
    positive_layered: bool,
    step: f64,
}

fn scan(
    (file, text): (&str, &str),
    centre: f64,
    rates: &[f64],
    deltas: &[f64],
    step: f64,
) -> Result<Scan> {
    let points: Vec<(f64, f64)> = rates
        .iter()
        .flat_map(|&g| deltas.iter().map(move |&d| (g, d)))
        .collect();
    let verdicts: Vec<Verdict> = points
        .par_iter()
        .map(|&(g, delta)| {
            let overrides = [
                "continuum.cells=200".to_string(),
                format!("continuum.theta11={}", centre - delta / 2.0),
                format!("continuum.theta22={}", centre + delta / 2.0),
                format!("continuum.g12={g}"),
                format!("continuum.g21={g}"),
            ];
            let (p, time) = params(file, text, &overrides)?;
            Ok(analysis::run_continuum(p, &ContinuumStop::new(time)?)
                .1
                .verdict)
        })
        .collect::<Result<Vec<_>>>()?;
    let mut delta_c = Vec::new();
    let mut contradicting = Vec::new();
    let mut positive_layered = true;
    for (k, &g) in rates.iter().enumerate() {
        let row = &verdicts[k * deltas.len()..(k + 1) * deltas.len()];
        let wrong = |j: usize| {
            (0..deltas.len())
                .filter(|&i| (i < j) == row[i].is_layered())
                .count()
        };
        let j = (0..=deltas.len())
            .rev()
            .min_by_key(|&j| wrong(j))
            .unwrap_or(0);
        delta_c.push((g, deltas[0] + step * (j as f64 - 0.5)));
        contradicting.push(wrong(j));
        positive_layered &= deltas
            .iter()
            .zip(row)
            .all(|(&d, &v)| d <= 1e-9 || v.is_layered());
    }
    Ok(Scan {
        points,
        verdicts,
        delta_c,
        contradicting,
        positive_layered,
        step,
    })
}

impl Scan {
    /// The verdict of each run, and delta_c, as a figure.
    fn chart(&self, path: &std::path::Path, title: &str) -> Result<()> {
        let of = |want: Verdict| -> Vec<(f64, f64)> {
            self.points
                .iter()
                .zip(&self.verdicts)
                .filter(|(_, &v)| v == want)
                .map(|(&(g, d), _)| (g, d))
                .collect()
        };
        chart(
            path,
            title,
            ("g12 = g21", "delta = theta22 - theta11"),
            &[
                Series::dots("stratified", of(Verdict::Stratified)),
                Series::dots("banded", of(Verdict::Banded)),
                Series::dots("segregated", of(Verdict::Segregated)),
                Series::dots("mixed", of(Verdict::Mixed)),
                Series::line("delta_c", self.delta_c.clone()),
            ],
        )
    }
}

/// `delta_c` per rate, for a table.
fn delta_c_text(c: &[(f64, f64)]) -> String {
    c.iter()
        .map(|(g, d)| format!("g = {g}: {}", num(*d, 3)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Thick flow: the paper's remark that the transition sits at delta = 0, with the cross
/// rates of Fig. 6 and without them.
pub fn thick_flow_transition(work: &Workspace) -> Result<Vec<Case>> {
    let rates = [0.0, 0.1];
    let step = 0.05;
    let deltas: Vec<f64> = (0..=10).map(|k| -0.3 + step * f64::from(k)).collect();
    let s = scan(("examples/fig6a.toml", FIG6A), 0.55, &rates, &deltas, step)?;
    s.chart(
        &work.figure("thick-transition.svg"),
        "Thick flow: verdict against delta and the cross rates g12 = g21",
    )?;
    let near_zero = s.delta_c.iter().all(|c| c.1.abs() <= step);
    Ok(vec![Case {
        title: "Thick flow: the stratification-segregation transition".into(),
        claim: "Section IV.B: in thick flow (percolation) the transition between \
                stratification and segregation sits at delta = theta22 - theta11 = 0."
            .into(),
        setup: format!(
            "examples/fig6a.toml on 200 cells (L = 50, thick flow, R1_0 = R2_0 = 1, \
             epsilon = 0.25, v = 1, theta12 = 0.9, theta21 = 0.2, g11 = g22 = 1, t = 800) \
             with theta11 = 0.55 - delta/2, theta22 = 0.55 + delta/2 for delta from -0.3 to \
             0.2 in steps of {step}, and g12 = g21 = {rates:?} (Fig. 6's rates, and none). \
             delta_c as in the thin-flow case; layered means stratified or banded."
        ),
        figures: vec![Figure {
            file: "thick-transition.svg".into(),
            caption: "Verdict of each run, and delta_c against the cross rate".into(),
        }],
        checks: vec![
            Check::new(
                "layered for every delta > 0, with and without cross rates",
                if s.positive_layered { "yes" } else { "no" }.into(),
                "yes".into(),
                s.positive_layered,
            ),
            Check::new(
                "delta_c at 0, with and without cross rates",
                delta_c_text(&s.delta_c),
                format!("within {step} of 0"),
                near_zero,
            ),
        ],
        notes: vec![format!(
            "Runs on the wrong side of delta_c, per cross rate: {:?}; verdicts per rate \
             (delta from -0.3): {}. A delta_c at the bottom of the scan (-0.325) means \
             layers for every delta scanned: with the cross rates, the thin-flow matrix \
             where R1 <= epsilon lays its band of thin layers in the centre of the pile \
             however the roughness is ordered (Fig. 6b's band).",
            s.contradicting,
            rates
                .iter()
                .enumerate()
                .map(|(k, g)| format!(
                    "g = {g}: {}",
                    s.verdicts[k * deltas.len()..(k + 1) * deltas.len()]
                        .iter()
                        .map(|v| verdict_name(*v))
                        .collect::<Vec<_>>()
                        .join(" ")
                ))
                .collect::<Vec<_>>()
                .join("; ")
        )],
    }])
}

/// The thin-flow transition, shifted to `delta_c < 0` by the cross rates.
pub fn thin_flow_transition(work: &Workspace) -> Result<Vec<Case>> {
    let rates = [0.0, 0.01, 0.02, 0.05, 0.1];
    let step = 0.05;
    let deltas: Vec<f64> = (0..=14).map(|k| -0.5 + step * f64::from(k)).collect();
    let s = scan(
        ("examples/continuum-thin-stratified.toml", THIN),
        0.6,
        &rates,
        &deltas,
        step,
    )?;
    s.chart(
        &work.figure("thin-transition.svg"),
        "Thin flow: verdict against delta and the cross rates g12 = g21",
    )?;
    let (delta_c, contradicting, positive_stratified) = (
        s.delta_c.clone(),
        s.contradicting.clone(),
        s.positive_layered,
    );
    let step = s.step;
    let text = delta_c_text;
    let shifted = delta_c.iter().skip(1).all(|c| c.1 < 0.0);
    let to_zero = delta_c[0].1.abs() <= step;
    let monotone = delta_c.windows(2).all(|w| w[1].1 <= w[0].1);
    Ok(vec![Case {
        title: "Thin flow: the stratification-segregation transition".into(),
        claim: "Sections IV.C and V.A: in thin flow the pile stratifies for delta = theta22 - \
                theta11 > 0; cross-amplification (g12, g21 > 0) shifts the transition to \
                segregation from delta = 0 to delta_c < 0; the shift disappears without \
                the cross rates."
            .into(),
        setup: format!(
            "examples/continuum-thin-stratified.toml on 200 cells (L = 50, thin flow, \
             R1_0 = R2_0 = 0.5, v = 1, theta12 = 0.9, theta21 = 0.2, g11 = g22 = 1, \
             t = 1200) with theta11 = 0.6 - delta/2, theta22 = 0.6 + delta/2 for delta from \
             -0.5 to 0.2 in steps of {step}, and g12 = g21 = {rates:?}. delta_c: the boundary \
             between two deltas of the scan that the fewest runs contradict."
        ),
        figures: vec![Figure {
            file: "thin-transition.svg".into(),
            caption: "Verdict of each run, and delta_c against the cross rate".into(),
        }],
        checks: vec![
            Check::new(
                "layered (stratified or banded) for every delta > 0 and every cross rate",
                if positive_stratified { "yes" } else { "no" }.into(),
                "yes".into(),
                positive_stratified,
            ),
            Check::new(
                "delta_c < 0 with cross rates",
                text(&delta_c[1..]),
                "all < 0".into(),
                shifted,
            ),
            Check::new(
                "delta_c moves away from 0 as the cross rates grow",
                text(&delta_c),
                "non-increasing in g".into(),
                monotone,
            ),
            Check::new(
                "delta_c -> 0 without cross rates",
                num(delta_c[0].1, 3),
                format!("within {step} of 0"),
                to_zero,
            ),
        ],
        notes: vec![format!(
            "Runs on the wrong side of delta_c, per cross rate: {contradicting:?}."
        )],
    }])
}
