//! `strata theory`: the analytical predictions of paper section V for a run file, or for
//! the experiment of section V.C, as aligned text or as JSON. The formulas are
//! `strata_core::theory`'s; this file only reads arguments and prints.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use serde::Serialize;
use strata_core::flow::{Boundary, Regime};
use strata_core::theory::{
    self, ContinuumTheory, Experiment, ExperimentTheory, Inequality, KinkStop, LatticeTheory,
    SteadyPart, TheoryOptions,
};

use strata_files::config::{ModelConfig, RunConfig};
use strata_files::summary::Summary;

/// What `strata theory` is asked for (from the command line, validated here).
#[derive(Debug)]
pub struct Request {
    /// The run file, with its overrides; `None`: the experiment of section V.C.
    pub config: Option<PathBuf>,
    pub overrides: Vec<String>,
    pub v_up: Option<f64>,
    pub theta0: Option<f64>,
    /// JSON instead of text.
    pub json: bool,
}

/// Prints the predictions the arguments ask for.
pub fn run(args: &Request) -> Result<()> {
    let mut v_up = args.v_up;
    let loaded = match &args.config {
        None => None,
        Some(path) => {
            // A run folder: its configuration, and the kink speed it measured.
            let path = if path.is_dir() {
                let summary = path.join(crate::output::SUMMARY);
                if !summary.is_file() {
                    bail!(
                        "{}: a folder with no {}: give a run file, or the folder of a \
                         finished run",
                        path.display(),
                        crate::output::SUMMARY
                    );
                }
                let measured = Summary::read(path)?.kink_speed;
                if v_up.is_none() && measured.is_finite() {
                    eprintln!(
                        "strata: {}: v_up = {measured} (the kink speed the run measured; \
                         --v-up to choose another)",
                        path.display()
                    );
                    v_up = Some(measured);
                }
                path.join("config.toml")
            } else {
                path.clone()
            };
            let file = path.display().to_string();
            let config = RunConfig::load(&path, &args.overrides)?;
            for warning in config.warnings() {
                eprintln!("strata: warning: {file}: {warning}");
            }
            Some((config, file))
        }
    };
    let config = loaded.as_ref().map(|(c, f)| (c, f.as_str()));
    let (json, text) = predictions(config, v_up, args.theta0)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&json)?);
    } else {
        print!("{text}");
    }
    Ok(())
}

/// The predictions of section V for `config` (a run file named `file` in messages), or
/// with `None` for the experiment of section V.C: as JSON (what `--json` prints) and as
/// text. `v_up` and `theta0` stand in for the kink's speed and the pile's angle.
pub fn predictions(
    config: Option<(&RunConfig, &str)>,
    v_up: Option<f64>,
    theta0: Option<f64>,
) -> Result<(serde_json::Value, String)> {
    let Some((config, file)) = config else {
        let t = Experiment::default().theory();
        return Ok((to_json("experiment", None, &t)?, experiment_text(&t)));
    };
    match config.model() {
        ModelConfig::Continuum { params, .. } => {
            let options = TheoryOptions { theta0, v_up };
            let t = theory::continuum_theory(params, &options)
                .with_context(|| format!("{file}: section V"))?;
            let header = format!(
                "{file}: continuum, {} flow, {}; lengths in the file's units (v/g11 = {})",
                regime(t.regime),
                boundary(t.boundary),
                num(params.v / params.g11)
            );
            Ok((
                to_json("continuum", Some(file), &t)?,
                continuum_text(&header, &t),
            ))
        }
        ModelConfig::Lattice { params, .. } => {
            if theta0.is_some() {
                bail!("--theta0: applies to continuum run files only ({file} is a lattice run)");
            }
            // Its errors: `--v-up` out of range, or a run of more than two species.
            let t = theory::lattice_theory(params, v_up).with_context(|| {
                if params.species() == 2 {
                    format!("{file}: --v-up")
                } else {
                    format!("{file}: lattice.species")
                }
            })?;
            let header = format!(
                "{file}: lattice, {} flow, {}; lengths in cells, v = 1 column per step",
                regime(params.regime),
                boundary(params.boundary)
            );
            Ok((
                to_json("lattice", Some(file), &t)?,
                lattice_text(&header, &t),
            ))
        }
    }
}

fn to_json<T: Serialize>(model: &str, file: Option<&str>, t: &T) -> Result<serde_json::Value> {
    let mut value = serde_json::to_value(t)?;
    if let Some(object) = value.as_object_mut() {
        object.insert("model".into(), model.into());
        if let Some(file) = file {
            object.insert("config".into(), file.into());
        }
    }
    Ok(value)
}

fn regime(r: Regime) -> &'static str {
    match r {
        Regime::Thin => "thin",
        Regime::Thick => "thick",
    }
}

fn boundary(b: Boundary) -> &'static str {
    match b {
        Boundary::Wall => "wall",
        Boundary::Open => "open edge",
    }
}

/// A number with four significant digits, trailing zeros dropped; very small or large ones
/// in scientific notation.
fn num(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{x}");
    }
    if !(1e-3..1e6).contains(&x.abs()) {
        let s = format!("{x:.3e}");
        let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
        let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
        return format!("{mantissa}e{exponent}");
    }
    let decimals = (3 - x.abs().log10().floor() as i32).clamp(0, 8) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// An inequality as `lhs < rhs: holds` (or `fails`).
fn inequality(i: &Inequality) -> String {
    let verdict = if i.holds { "holds" } else { "fails" };
    format!("{} < {}: {verdict}", num(i.lhs), num(i.rhs))
}

/// One aligned line: a label and its value.
fn line(out: &mut String, label: &str, value: impl AsRef<str>) {
    let _ = writeln!(out, "  {label:<38} {}", value.as_ref());
}

fn continuum_text(header: &str, t: &ContinuumTheory) -> String {
    let s = &t.steady;
    let p = &s.params;
    let mut out = String::new();
    let _ = writeln!(out, "{header}");
    let _ = writeln!(
        out,
        "psi = theta11 - theta21 = {}, m = theta22 - theta21 = {}, R^0 = R1_0 + R2_0 = {}, \
         gamma = g11 = {}",
        num(p.psi),
        num(p.m),
        num(p.r0),
        num(p.gamma)
    );
    let _ = writeln!(
        out,
        "\nsteady state of the silo (eqs. (36, steady-up), (37, steady-down))"
    );
    let stability = if s.stable {
        "< 0: stable, the silo segregates"
    } else {
        "> 0: unstable, the silo stratifies; profiles for reference"
    };
    line(
        &mut out,
        "delta = theta22 - theta11",
        format!("{} ({stability})", num(s.delta)),
    );
    line(&mut out, "v/(gamma psi)", num(s.mixing_length));
    line(&mut out, "x_m = L/2 - v/(gamma psi)", num(s.x_m));
    line(
        &mut out,
        "theta diverges at L(1 + g12/g11)/2",
        num(s.divergence),
    );
    line(
        &mut out,
        "R1(x_m): eqs. 36, 37 (steady-up / steady-down)",
        format!(
            "{} / {} (they do not meet: ratio {})",
            num(s.r1_at_x_m[0]),
            num(s.r1_at_x_m[1]),
            num(s.r1_at_x_m[1] / s.r1_at_x_m[0])
        ),
    );
    let _ = writeln!(
        out,
        "  {:>10} {:>10} {:>10} {:>10} {:>10}  part",
        "x", "R1", "R2", "theta", "phi1"
    );
    let ell = s.mixing_length;
    let mut xs = vec![
        0.0,
        s.x_m / 2.0,
        s.x_m,
        s.x_m + ell,
        s.x_m + 3.0 * ell,
        0.75 * p.length,
        p.length - p.v / p.gamma,
    ];
    xs.retain(|x| (0.0..p.length).contains(x));
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    for x in xs {
        if let Ok(q) = theory::steady_state(p, x) {
            let part = match q.part {
                SteadyPart::Upper => "upper",
                SteadyPart::Lower => "lower",
            };
            let _ = writeln!(
                out,
                "  {:>10} {:>10} {:>10} {:>10} {:>10}  {part}",
                num(q.x),
                num(q.r1),
                num(q.r2),
                num(q.theta),
                num(q.phi1)
            );
        }
    }

    let _ = writeln!(
        out,
        "\nkink (eqs. (47, condStrat), (43, startKink), (42, kinkComplete), (45, upper_kink))"
    );
    line(
        &mut out,
        "(theta11 + theta21)/2 < theta22",
        format!("{} (eq. 47, condStrat)", inequality(&t.kink_exists)),
    );
    if let Some(note) = &t.note {
        line(&mut out, "", note);
    }
    if let Some(k) = &t.kink {
        let (low, high) = k.params.theta0_range();
        let theta0 = if k.theta0_default {
            format!(
                "{} (default: the middle of {} .. {}; --theta0)",
                num(k.params.theta0),
                num(low),
                num(high)
            )
        } else {
            num(k.params.theta0)
        };
        line(&mut out, "theta0", theta0);
        let v_up = if k.v_up_default {
            format!("{} (default: v; --v-up)", num(k.params.v_up))
        } else {
            num(k.params.v_up)
        };
        line(&mut out, "v_up", v_up);
        line(&mut out, "v_up < gamma R^0", inequality(&k.speed_condition));
        line(&mut out, "w = v_up/(v + v_up)", num(k.w));
        line(
            &mut out,
            "delta11, delta21, delta22",
            format!("{}, {}, {}", num(k.delta11), num(k.delta21), num(k.delta22)),
        );
        line(
            &mut out,
            "df/du at u = 0 (eq. 43, startKink)",
            num(k.start_slope),
        );
        if let Some(end) = k.profile.points.last() {
            let why = match k.profile.stop {
                KinkStop::LargeCaptured => format!(
                    "df/du = -delta21 = {}: large grains captured",
                    num(-k.delta21)
                ),
                KinkStop::StepLimit => "step limit".to_string(),
            };
            line(
                &mut out,
                "lower part ends (eq. 42, kinkComplete)",
                format!(
                    "u = {}, f = {}, R1 = {} ({why})",
                    num(end.u),
                    num(end.f),
                    num(end.r1)
                ),
            );
        }
        line(
            &mut out,
            "upper part (eq. 45, upper_kink)",
            format!(
                "lambda - f = {} exp(-u/{}), decay length v_up/(w gamma |delta22|)",
                num(k.upper_height),
                num(k.upper_length)
            ),
        );
    }

    let w = &t.wavelength;
    let _ = writeln!(out, "\nwavelength (mu_fluid/mu_bulk = {})", num(w.mu_ratio));
    line(
        &mut out,
        "lambda = R^0 (v + v_up)/v_up",
        format!(
            "{} (eq. (48, conser), v_up = {})",
            num(w.lambda),
            num(w.v_up)
        ),
    );
    if let Some(c_up) = w.c_up {
        line(&mut out, "C_up = v_up/(gamma R^0)", num(c_up));
    }
    if let Some(l) = w.lambda_thin {
        line(
            &mut out,
            "lambda_thin(R^0) (eq. 50, lambda1)",
            format!(
                "{} R^0 + {} (v and C_up fixed)",
                num(l.slope),
                num(l.intercept)
            ),
        );
    }
    caveats(&mut out, &t.caveats);
    out
}

fn lattice_text(header: &str, t: &LatticeTheory) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "{header}");
    line(&mut out, "R^0 = N1 + N2", num(t.r0));
    line(
        &mut out,
        "s11 < s22",
        format!(
            "{} (section II.B: stratification)",
            inequality(&t.stratifies)
        ),
    );
    line(
        &mut out,
        "(s11 + s21)/2 < s22",
        format!(
            "{} (eq. (47, condStrat): a stationary kink)",
            inequality(&t.kink_exists)
        ),
    );
    match &t.wavelength {
        Some(w) => line(
            &mut out,
            "lambda = R^0 (v + v_up)/v_up",
            format!(
                "{} (eq. (48, conser), v_up = {})",
                num(w.lambda),
                num(w.v_up)
            ),
        ),
        None => line(
            &mut out,
            "lambda = R^0 (v + v_up)/v_up",
            "give --v-up (columns per step; `strata analyze` measures it)",
        ),
    }
    caveats(&mut out, &t.caveats);
    out
}

fn experiment_text(t: &ExperimentTheory) -> String {
    let e = &t.experiment;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "the experiment of section V.C (lengths in cm, times in s)"
    );
    let _ = writeln!(
        out,
        "L = {} cm, d1 = {} cm, d2 = {} cm, v = {} cm/s, gamma = {} /s, tan psi = {}, \
         mu_fluid/mu_bulk = {}, C = {}, C_up = {}",
        num(e.length),
        num(e.d1),
        num(e.d2),
        num(e.v),
        num(e.gamma),
        num(e.tan_psi),
        num(e.mu_ratio),
        num(e.c),
        num(e.c_up)
    );
    line(&mut out, "v/gamma", format!("{} cm", num(t.v_over_gamma)));
    line(
        &mut out,
        "v/(gamma tan psi)",
        format!("{} cm (paper: 2.5 cm)", num(t.mixing_length)),
    );
    line(
        &mut out,
        "x_m = L/2 - v/(gamma tan psi)",
        format!("{} cm", num(t.x_m)),
    );
    line(
        &mut out,
        "R_c^0 = v/(C gamma)",
        format!("{} cm (paper: 0.5 cm)", num(t.r_c0)),
    );
    line(
        &mut out,
        "lambda_thin(R^0) (eq. 50, lambda1)",
        format!(
            "{} R^0 + {} cm",
            num(t.lambda_thin.slope),
            num(t.lambda_thin.intercept)
        ),
    );
    line(
        &mut out,
        "lambda_thick(R^0) (eq. 52, lambda2)",
        format!("{} R^0", num(t.lambda_thick.slope)),
    );
    line(
        &mut out,
        "at R^0 = R_c^0",
        format!(
            "lambda = {} cm, v_up = C_up gamma R^0 = {} cm/s",
            num(t.lambda_at_r_c0),
            num(t.v_up_at_r_c0)
        ),
    );
    out
}

fn caveats(out: &mut String, caveats: &[String]) {
    if caveats.is_empty() {
        return;
    }
    let _ = writeln!(out, "\ncaveats");
    for c in caveats {
        let _ = writeln!(out, "  - {c}");
    }
}
