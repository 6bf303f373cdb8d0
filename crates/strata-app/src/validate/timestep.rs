//! The continuum statistics against the time step: each continuum case of the paper at the
//! default Courant number against its small-step limit (docs/numerics.md, "The time step").

use anyhow::Result;
use rayon::prelude::*;
use strata_core::analysis::{self, Analysis, Kink};
use strata_core::continuum::ContinuumStop;

use super::continuum::{params, verdict_name, FIG6A, FIG6B};
use super::{num, off, Case, Check};

/// The grid of every run.
const CELLS: usize = 200;
/// The Courant number of the small-step limit.
const SMALL_STEP: f64 = 0.028;
const PERIOD_TOLERANCE: f64 = 0.03;
const WAVELENGTH_TOLERANCE: f64 = 0.10;
const PHI1_TOLERANCE: f64 = 0.03;

/// Fig. 6a and Fig. 6b on 200 cells at the default Courant number and at 0.028.
pub fn time_step(_: &super::Workspace) -> Result<Vec<Case>> {
    let figures = [
        ("Fig. 6a", "examples/fig6a.toml", FIG6A),
        ("Fig. 6b", "examples/fig6b.toml", FIG6B),
    ];
    let runs: Vec<(Analysis, Kink)> = figures
        .iter()
        .flat_map(|&(_, file, text)| [(file, text, None), (file, text, Some(SMALL_STEP))])
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|(file, text, courant)| {
            let mut overrides = vec![format!("continuum.cells={CELLS}")];
            overrides.extend(courant.map(|c| format!("continuum.courant={c}")));
            let (p, time) = params(file, text, &overrides)?;
            let (_, analysis, kink) = analysis::run_continuum(p, &ContinuumStop::new(time)?);
            Ok((analysis, kink))
        })
        .collect::<Result<Vec<_>>>()?;
    let (default_courant, _) = params(figures[0].1, figures[0].2, &[])?;
    let default_courant = default_courant.courant;
    let mut checks = Vec::new();
    let mut notes = Vec::new();
    for (k, (name, _, _)) in figures.iter().enumerate() {
        let ((a, ka), (b, kb)) = (&runs[2 * k], &runs[2 * k + 1]);
        checks.push(Check::new(
            &format!("{name}: the kink's period, courant {default_courant} against {SMALL_STEP}"),
            format!(
                "{} against {} ({})",
                num(ka.period, 1),
                num(kb.period, 1),
                percent(off(ka.period, kb.period))
            ),
            format!("within {:.0}%", 100.0 * PERIOD_TOLERANCE),
            off(ka.period, kb.period) <= PERIOD_TOLERANCE,
        ));
        let (wa, wb) = (a.layering.wavelength, b.layering.wavelength);
        checks.push(Check::new(
            &format!("{name}: the wavelength"),
            format!(
                "{} against {} ({})",
                num(wa, 2),
                num(wb, 2),
                percent(off(wa, wb))
            ),
            format!("within {:.0}%", 100.0 * WAVELENGTH_TOLERANCE),
            off(wa, wb) <= WAVELENGTH_TOLERANCE,
        ));
        let phi1 = a
            .profile
            .phi1_by_tenth
            .iter()
            .zip(&b.profile.phi1_by_tenth)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        checks.push(Check::new(
            &format!("{name}: phi1 by tenth of the slope"),
            format!("differs by {} at most", num(phi1, 3)),
            format!("within {PHI1_TOLERANCE}"),
            phi1 <= PHI1_TOLERANCE,
        ));
        checks.push(Check::new(
            &format!("{name}: the verdict"),
            format!(
                "{} against {}",
                verdict_name(a.verdict),
                verdict_name(b.verdict)
            ),
            "the same".into(),
            a.verdict == b.verdict,
        ));
        notes.push(format!(
            "{name}: layer pairs {} against {} (not a check: among runs that differ only \
             in a small step the count varies by more than the step changes it, \
             docs/numerics.md)",
            num(a.layering.layer_pairs, 1),
            num(b.layering.layer_pairs, 1)
        ));
    }
    Ok(vec![Case {
        title: "The continuum statistics do not depend on the time step".into(),
        claim: "Not a claim of the paper but of this implementation: the statistics of a run \
                at the default time step are those of the model, not of the step \
                (docs/numerics.md, \"The time step\")."
            .into(),
        setup: format!(
            "examples/fig6a.toml and examples/fig6b.toml on {CELLS} cells, at the default \
             Courant number ({default_courant}) and at {SMALL_STEP}, to t = 800."
        ),
        figures: Vec::new(),
        checks,
        notes,
    }])
}

fn percent(x: f64) -> String {
    format!("{:.1}% apart", 100.0 * x)
}
