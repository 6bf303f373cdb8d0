//! Everything the theory says of one run: the steady state, the kink and the wavelength
//! laws for a continuum run's parameters, the lattice's, and the caveats of each.

use super::*;

/// The choices the kink needs that a run file does not hold.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TheoryOptions {
    /// Default: the middle of the interval of [`KinkParams::theta0_range`].
    pub theta0: Option<f64>,
    /// Default: `v`, as the experiments find (the kink climbs at about the rolling speed).
    pub v_up: Option<f64>,
}

/// Steps of the kink's integration in [`continuum_theory`] (at most).
const KINK_STEPS: f64 = 200.0;

/// The steady state of section V.A for a continuum run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SteadyTheory {
    pub params: SiloParams,
    /// `delta = theta22 - theta11`: below 0 the steady state is stable (segregation), above
    /// 0 unstable (stratification).
    pub delta: f64,
    pub stable: bool,
    pub x_m: f64,
    /// `v / (gamma psi)`.
    pub mixing_length: f64,
    /// `L (1 + gamma21/gamma) / 2`, where eq. (36, steady-up)'s angle diverges.
    pub divergence: f64,
    /// `R1(x_m)` by eq. (36, steady-up) and by eq. (37, steady-down).
    pub r1_at_x_m: [f64; 2],
    /// At the centres of 50 equal intervals of `[0, L]`.
    pub profile: Vec<SteadyPoint>,
}

/// The kink of section V.B for a continuum run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KinkTheory {
    pub params: KinkParams,
    pub theta0_default: bool,
    pub v_up_default: bool,
    pub w: f64,
    pub delta11: f64,
    pub delta21: f64,
    pub delta22: f64,
    pub speed_condition: Inequality,
    pub start_slope: f64,
    /// [`lower_kink_end`].
    pub lower_end: f64,
    pub profile: KinkProfile,
    /// `R^0 / w`, eq. (45, upper_kink) at `u = 0`.
    pub upper_height: f64,
    pub upper_length: f64,
}

/// The wavelength of section V.C for a run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WavelengthTheory {
    pub v_up: f64,
    pub v_up_default: bool,
    pub mu_ratio: f64,
    /// Eq. (48, conser).
    pub lambda: f64,
    /// `C_up = v_up / (gamma R^0)` (continuum only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c_up: Option<f64>,
    /// Eq. (50, lambda1) with this `v` and `C_up`, as a function of `R^0` (continuum only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lambda_thin: Option<Line>,
}

/// Section V for a continuum run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ContinuumTheory {
    pub regime: Regime,
    pub boundary: Boundary,
    pub steady: SteadyTheory,
    /// Eq. (47, condStrat).
    pub kink_exists: Inequality,
    /// None where no stationary kink exists with the default `theta0` or `v_up`; `note`
    /// says why.
    pub kink: Option<KinkTheory>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    pub wavelength: WavelengthTheory,
    /// Where this run departs from the assumptions of section V.
    pub caveats: Vec<String>,
}

/// Section V for a continuum run. A `theta0` or `v_up` given in `options` must satisfy
/// [`KinkParams::validate`]; defaults that do not leave the kink out, with a note.
pub fn continuum_theory(
    p: &ContinuumParams,
    options: &TheoryOptions,
) -> Result<ContinuumTheory, TheoryError> {
    positive("g11", p.g11)?;
    require(
        "theta21",
        p.theta21,
        p.theta21 < p.theta11,
        format!(
            "section V needs theta21 < theta11 = {} (psi > 0: small grains are captured first)",
            p.theta11
        ),
    )?;
    let silo = SiloParams::from_continuum(p);
    let profile = steady_profile(&silo, 50)?;
    let x_m = x_m(&silo);
    let delta = p.theta22 - p.theta11;
    let steady = SteadyTheory {
        params: silo,
        delta,
        stable: delta < 0.0,
        x_m,
        mixing_length: silo.mixing_length(),
        divergence: silo.divergence(),
        r1_at_x_m: r1_at_x_m(&silo),
        profile,
    };

    let v_up = options.v_up.unwrap_or(p.v);
    positive("v_up", v_up)?;
    let kink_exists = stationary_kink_exists(p.theta11, p.theta21, p.theta22);
    let mut k = KinkParams {
        theta11: p.theta11,
        theta21: p.theta21,
        theta22: p.theta22,
        theta0: 0.0,
        v: p.v,
        v_up,
        gamma: p.g11,
        r0: silo.r0,
    };
    let (low, high) = k.theta0_range();
    k.theta0 = options.theta0.unwrap_or((low + high) / 2.0);
    let (kink, note) = match k.validate() {
        Ok(()) => (Some(kink_theory(&k, options)?), None),
        Err(e) if e.name == "theta0" && options.theta0.is_none() => (
            None,
            Some(format!(
                "no stationary kink: eq. (47, condStrat) fails, (theta11 + theta21)/2 = {} is not \
                 below theta22 = {}",
                show(low),
                show(high)
            )),
        ),
        Err(e) if e.name == "v_up" && options.v_up.is_none() => (
            None,
            Some(format!(
                "no stationary kink at the default v_up = v = {}: it needs v_up < gamma R^0 = \
                 {}; give v_up",
                show(v_up),
                show(k.gamma * k.r0)
            )),
        ),
        Err(e) => return Err(e),
    };
    let c_up = c_up(v_up, p.g11, silo.r0);
    let wavelength = WavelengthTheory {
        v_up,
        v_up_default: options.v_up.is_none(),
        mu_ratio: 1.0,
        lambda: lambda_from_v_up(silo.r0, p.v, v_up, 1.0),
        c_up: Some(c_up),
        lambda_thin: Some(Line {
            slope: 1.0,
            intercept: lambda_thin(0.0, p.v, p.g11, c_up, 1.0),
        }),
    };
    Ok(ContinuumTheory {
        regime: p.regime,
        boundary: p.boundary,
        steady,
        kink_exists,
        kink,
        note,
        wavelength,
        caveats: continuum_caveats(p),
    })
}

fn kink_theory(k: &KinkParams, options: &TheoryOptions) -> Result<KinkTheory, TheoryError> {
    let start_slope = start_kink_slope(k);
    let lower_end = lower_kink_end(k);
    // The slope only rises from start_slope, so the lower part ends before
    // lower_end / start_slope: at most KINK_STEPS steps.
    let du = if lower_end > 0.0 {
        lower_end / start_slope / KINK_STEPS
    } else {
        k.v_up / k.gamma
    };
    Ok(KinkTheory {
        params: *k,
        theta0_default: options.theta0.is_none(),
        v_up_default: options.v_up.is_none(),
        w: k.w(),
        delta11: k.delta11(),
        delta21: k.delta21(),
        delta22: k.delta22(),
        speed_condition: kink_speed_condition(k.v_up, k.gamma, k.r0),
        start_slope,
        lower_end,
        profile: kink_profile(k, du)?,
        upper_height: upper_kink(k, 0.0),
        upper_length: upper_kink_length(k),
    })
}

/// Where a continuum run departs from the assumptions of section V, each with its numbers.
pub fn continuum_caveats(p: &ContinuumParams) -> Vec<String> {
    let mut caveats = Vec::new();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0);
    if !close(p.theta11 - p.theta21, p.theta12 - p.theta22) {
        caveats.push(format!(
            "unequal slopes: theta11 - theta21 = {} but theta12 - theta22 = {}; the paper's psi \
             is constant, psi = theta11 - theta21 is used (the surface of small grains at x_m)",
            show(p.theta11 - p.theta21),
            show(p.theta12 - p.theta22)
        ));
    }
    if !close(p.theta22 - p.theta21, p.theta12 - p.theta11) {
        caveats.push(format!(
            "unequal slopes: theta22 - theta21 = {} but theta12 - theta11 = {}; m = theta22 - \
             theta21 is used (theta_2(phi) = theta22 - m phi1 exactly)",
            show(p.theta22 - p.theta21),
            show(p.theta12 - p.theta11)
        ));
    }
    if !close(p.g11, p.g22) {
        caveats.push(format!(
            "g11 = {} but g22 = {}; the paper assumes them equal, gamma = g11 is used",
            p.g11, p.g22
        ));
    }
    if !close(p.g12, p.g21) {
        caveats.push(format!(
            "g12 = {} but g21 = {}; eq. (36, steady-up)'s cross rate (the paper's gamma21: rolling \
             large grains setting static small ones rolling) is g12; g21 does not enter",
            p.g12, p.g21
        ));
    }
    if !close(p.g12, p.g11) {
        caveats.push(format!(
            "eq. (42, kinkComplete) assumes the cross rate equal to gamma (\"gamma21 = gamma\"); this \
             run has g12 = {}, g11 = {}",
            p.g12, p.g11
        ));
    }
    if !close(p.r1_0, p.r2_0) {
        caveats.push(format!(
            "R1_0 = {} but R2_0 = {}; the paper assumes R1_0 = R2_0 = R^0/2, R^0 = {} is used",
            p.r1_0,
            p.r2_0,
            show(total_inflow(p))
        ));
    }
    if p.boundary == Boundary::Open {
        caveats.push(
            "the steady state is that of a silo (a wall at x = L); this run has an open edge"
                .to_string(),
        );
    }
    if p.regime == Regime::Thick {
        caveats.push(format!(
            "thick flow: eq. (36, steady-up)'s angle and eq. (42, kinkComplete) are the thin-flow forms \
             (eq. 22, canonical1); where R1 > epsilon = {} the percolation form (eq. \
             29, percoUpperPart) gives theta - theta11 = -v/(gamma (L - x)) in the upper part",
            p.epsilon
        ));
    }
    if p.theta22 > p.theta11 {
        caveats.push(format!(
            "delta = theta22 - theta11 = {} > 0: the steady state is unstable and the run \
             stratifies (section V.A); its profiles are for reference",
            show(p.theta22 - p.theta11)
        ));
    } else if p.regime == Regime::Thin {
        caveats.push(
            "thin flow: cross-amplification moves the onset of stratification to some \
             delta_c < 0 (section IV.C), so delta < 0 alone does not make the steady state \
             stable"
                .to_string(),
        );
    }
    let mixing = p.v / (p.g11 * (p.theta11 - p.theta21));
    if mixing > 0.1 * p.length {
        caveats.push(format!(
            "v/(gamma psi) = {mixing:.4} is not small against L = {}: eqs. (36, steady-up) and \
             (37, steady-down) assume v/gamma << L",
            p.length
        ));
    }
    caveats
}

/// Section V for a lattice run: the lattice has no `gamma`, so only the conservation law
/// (with `R^0 = N1 + N2` and `v = 1` column per step) and the conditions in terms of the
/// slopes `s_ab = tan theta_ab` (section II) apply.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LatticeTheory {
    #[serde(rename = "R0")]
    pub r0: f64,
    pub v: f64,
    /// `s11 < s22`: the segregated state is unstable and the pile stratifies (section II.B).
    pub stratifies: Inequality,
    /// Eq. (47, condStrat), `(s11 + s21)/2 < s22`.
    pub kink_exists: Inequality,
    /// Eq. (48, conser) for a given `v_up` (columns per step).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wavelength: Option<WavelengthTheory>,
    pub caveats: Vec<String>,
}

/// Section V for a lattice run, with the kink speed `v_up` (columns per step) if known.
pub fn lattice_theory(p: &LatticeParams, v_up: Option<f64>) -> Result<LatticeTheory, TheoryError> {
    let k = p.species();
    require(
        "species",
        k as f64,
        k == 2,
        "section V is written for two species; a run of more has no analytical results",
    )?;
    let r0 = p.flux() as f64;
    let (n1, n2) = (p.pour[0], p.pour[1]);
    let slope = |s: u32| f64::from(s);
    let wavelength = match v_up {
        Some(v_up) => {
            positive("v_up", v_up)?;
            Some(WavelengthTheory {
                v_up,
                v_up_default: false,
                mu_ratio: 1.0,
                lambda: lambda_from_v_up(r0, 1.0, v_up, 1.0),
                c_up: None,
                lambda_thin: None,
            })
        }
        None => None,
    };
    let mut caveats = vec![
        "the lattice has no collision rate gamma: the steady state, the kink's shape and \
         C_up need the continuum model"
            .to_string(),
    ];
    if n1 != n2 {
        caveats.push(format!(
            "N1 = {n1} but N2 = {n2}; the paper assumes equal volumes, R^0 = N1 + N2 = {r0} is used"
        ));
    }
    Ok(LatticeTheory {
        r0,
        v: 1.0,
        stratifies: Inequality::less(slope(p.s(0, 0)), slope(p.s(1, 1))),
        kink_exists: stationary_kink_exists(slope(p.s(0, 0)), slope(p.s(1, 0)), slope(p.s(1, 1))),
        wavelength,
        caveats,
    })
}

// ---------------------------------------------------------------------------------------
// The experiment of section V.C
// ---------------------------------------------------------------------------------------

/// The experimental values of section V.C, in cm and s. `C` and `C_up` are not given
/// separately: `C/C_up = 1` and `R_c^0 = v/(C gamma) = 0.5 cm` need `C = 1`, so `C_up = 1`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Experiment {
    /// `L`, cm.
    pub length: f64,
    /// Grain sizes, cm.
    pub d1: f64,
    pub d2: f64,
    /// Rolling speed, cm/s.
    pub v: f64,
    /// `gamma`, 1/s.
    pub gamma: f64,
    /// `tan psi = tan theta11 - tan theta21`.
    pub tan_psi: f64,
    /// `mu_fluid / mu_bulk`.
    pub mu_ratio: f64,
    /// `C` of `v = C gamma R^0`.
    pub c: f64,
    /// `C_up` of `v_up = C_up gamma R^0`.
    pub c_up: f64,
}

impl Default for Experiment {
    fn default() -> Self {
        Experiment {
            length: 30.0,
            d1: 0.027,
            d2: 0.08,
            v: 10.0,
            gamma: 20.0,
            tan_psi: 0.2,
            mu_ratio: 0.85,
            c: 1.0,
            c_up: 1.0,
        }
    }
}

/// What section V predicts for the experiment, in cm and s.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ExperimentTheory {
    pub experiment: Experiment,
    /// `v / gamma`.
    pub v_over_gamma: f64,
    /// `v / (gamma tan psi)`: the paper's 2.5 cm.
    pub mixing_length: f64,
    /// `L/2 - v/(gamma tan psi)`.
    pub x_m: f64,
    /// `R_c^0 = v/(C gamma)`: the paper's 0.5 cm.
    #[serde(rename = "R_c0")]
    pub r_c0: f64,
    /// Eq. (50, lambda1) against `R^0`.
    pub lambda_thin: Line,
    /// Eq. (52, lambda2) against `R^0`.
    pub lambda_thick: Line,
    /// Both at `R_c^0`.
    pub lambda_at_r_c0: f64,
    /// `C_up gamma R_c^0`.
    pub v_up_at_r_c0: f64,
}

impl Experiment {
    /// Section V's predictions.
    pub fn theory(&self) -> ExperimentTheory {
        let r_c0 = crossover_r0(self.v, self.c, self.gamma);
        let thin = |r0| lambda_thin(r0, self.v, self.gamma, self.c_up, self.mu_ratio);
        let thick = |r0| lambda_thick(r0, self.c, self.c_up, self.mu_ratio);
        ExperimentTheory {
            experiment: *self,
            v_over_gamma: self.v / self.gamma,
            mixing_length: self.v / (self.gamma * self.tan_psi),
            x_m: self.length / 2.0 - self.v / (self.gamma * self.tan_psi),
            r_c0,
            lambda_thin: Line {
                slope: self.mu_ratio,
                intercept: thin(0.0),
            },
            lambda_thick: Line {
                slope: thick(1.0),
                intercept: 0.0,
            },
            lambda_at_r_c0: thin(r_c0),
            v_up_at_r_c0: self.c_up * self.gamma * r_c0,
        }
    }
}
