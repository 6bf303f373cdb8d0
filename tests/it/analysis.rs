//! The measurements of the analysis against the physics the paper states: Fig. 3a is
//! stratified and Fig. 3b segregated; the lattice turns from segregation to stratification
//! as s22 - s11 turns positive; the layer-pair thickness is linear in the flux.

use strata_core::analysis::{self, Verdict};
use strata_core::lattice::{Lattice, LatticeParams, LatticeSpec, LatticeStop};
use strata_files::config::{Model, RunConfig};

use super::common::{fig3a, fig3b};

fn lattice(params: LatticeParams, max_height: u32) -> analysis::Analysis {
    let mut model = Lattice::new(params);
    let stop = LatticeStop::new(Some(max_height), None).unwrap();
    model.run(&stop, &mut ());
    analysis::lattice(model.pile())
}

#[test]
fn fig3a_is_stratified_and_fig3b_segregated() {
    let a = lattice(fig3a(), 900);
    assert_eq!(a.verdict, Verdict::Stratified, "{a:?}");
    // Layers parallel to the surface: across them they are thinner by cos(angle).
    let m = a.repose.mean;
    let expected = a.layering.wavelength / (1.0 + m * m).sqrt();
    let off = (a.perpendicular.wavelength - expected).abs() / expected;
    assert!(
        off < 0.15,
        "perpendicular {:?}, vertical {}",
        a.perpendicular,
        a.layering.wavelength
    );
    let b = lattice(fig3b(), 900);
    assert_eq!(b.verdict, Verdict::Segregated, "{b:?}");
    // Segregated: small grains uphill of large ones, a sharp boundary between them.
    assert!(b.segregation.small_centre < b.segregation.large_centre);
    assert!(b.segregation.index > a.segregation.index);
    assert!(b.segregation.mixed_width <= 2.0, "{:?}", b.segregation);
    // Each part of the surface stands at its own repose slope: a grain stops where the
    // slope is at most s_aa, and raises it by one (s11 = 5, s22 = 4).
    assert!(
        (5.0..=6.0).contains(&b.repose.small_surface),
        "{:?}",
        b.repose
    );
    assert!(
        (4.0..=5.0).contains(&b.repose.large_surface),
        "{:?}",
        b.repose
    );
}

#[test]
fn lattice_stratifies_exactly_when_large_grains_are_rougher() {
    for s22 in [2, 3, 4, 5, 6] {
        let params = LatticeParams::new(LatticeSpec {
            slopes: vec![vec![4, 7], vec![1, s22]],
            ..fig3a().to_spec()
        })
        .unwrap();
        let verdict = lattice(params, 900).verdict;
        let expected = if s22 > 4 {
            Verdict::Stratified
        } else {
            Verdict::Segregated
        };
        assert_eq!(verdict, expected, "s22 - s11 = {}", s22 as i32 - 4);
    }
}

#[test]
fn lattice_wavelength_is_linear_in_the_flux() {
    let points: Vec<(f64, f64)> = (3..=20)
        .step_by(1)
        .map(|n| {
            let params = LatticeParams::new(LatticeSpec {
                pour: vec![n, n],
                columns: 400,
                ..fig3a().to_spec()
            })
            .unwrap();
            (f64::from(n), lattice(params, 1800).layering.wavelength)
        })
        .collect();
    let n = points.len() as f64;
    let (mx, my) = (
        points.iter().map(|p| p.0).sum::<f64>() / n,
        points.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let syy: f64 = points.iter().map(|p| (p.1 - my).powi(2)).sum();
    let r2 = sxy * sxy / (sxx * syy);
    let slope = sxy / sxx;
    println!(
        "lambda = {slope:.2} N + {:.1}, R^2 = {r2:.4}",
        my - slope * mx
    );
    assert!(r2 >= 0.99, "R^2 = {r2} for {points:?}");
    assert!(sxy / sxx > 0.0);
}

fn continuum(example: &str, cells: usize) -> analysis::Analysis {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(example);
    let overrides = [format!("continuum.cells={cells}")];
    let config = RunConfig::load(&path, &overrides).unwrap();
    let Model::Continuum { params, stop } = config.into_model() else {
        panic!("{example} is not a continuum run");
    };
    analysis::run_continuum(params, &stop).1
}

#[test]
fn fig6a_and_fig6b_read_the_same_on_two_grids() {
    for example in ["examples/fig6a.toml", "examples/fig6b.toml"] {
        let [coarse, fine] = [200, 400].map(|cells| continuum(example, cells));
        // Layers, small over large, in the middle of the slope only: banded, on both grids
        // (Fig. 6b read "segregated" on 200 cells and "stratified" on 400 when four
        // verticals decided).
        for a in [&coarse, &fine] {
            assert_eq!(a.verdict, Verdict::Banded, "{example}: {a:?}");
            let band = a.profile.layered_band.unwrap();
            assert!(band.from >= 0.2 && band.to <= 0.6, "{example}: {band:?}");
            assert!(a.profile.phi1_by_tenth[0] > 0.9 && a.profile.phi1_by_tenth[9] < 0.2);
        }
        // The deposit's composition along the slope is the same on both grids.
        for (p, q) in coarse
            .profile
            .phi1_by_tenth
            .iter()
            .zip(&fine.profile.phi1_by_tenth)
        {
            assert!((p - q).abs() < 0.05, "{example}: {p} against {q}");
        }
    }
    // The layers are told apart at one resolution, so their thickness does not follow the
    // grid (it did, 2.96 to 1.64 from 100 to 800 cells, when every laid film counted).
    let [coarse, fine] = [200, 400].map(|cells| continuum("examples/fig6a.toml", cells));
    let (a, b) = (coarse.layering.wavelength, fine.layering.wavelength);
    assert!((a - b).abs() / b < 0.15, "200 cells {a}, 400 cells {b}");
}

#[test]
fn a_segregated_thin_flow_silo_is_not_read_as_layers() {
    // The steady state of eq. steady-up/down lays films whose phi1 wobbles by about 0.1
    // over a few thousandths of a unit: no layers, whatever the grid.
    for cells in [200, 400] {
        let a = continuum("examples/continuum-thin-segregated.toml", cells);
        assert_eq!(a.verdict, Verdict::Segregated, "{cells} cells: {a:?}");
        // A pile without layers has no wavelength.
        assert!(a.layering.wavelength.is_nan() && a.profile.layered_band.is_none());
    }
}

#[test]
fn a_layer_broken_by_thin_dips_is_one_layer() {
    // Small-rich layers of thickness 1 laid as films of 0.09 with dips of 0.01 between
    // them, between large-rich layers of thickness 1: two complete pairs of thickness 2.
    let broken = || {
        // Species 0: small-rich; 1: large-rich.
        let mut films: Vec<(u8, f64)> = Vec::new();
        for _ in 0..10 {
            films.extend([(0, 0.09), (1, 0.01)]);
        }
        films
    };
    let mut vertical = vec![(1, 2.0)];
    for _ in 0..3 {
        vertical.extend(broken());
        vertical.push((1, 1.0));
    }
    vertical.push((1, 1.0));
    let streak = analysis::streak_of(std::slice::from_ref(&vertical), 1.0, 2);
    let layering = analysis::layering(&[vertical], streak, 2);
    assert_eq!(layering.layer_pairs, 2.0, "{layering:?}");
    assert!((layering.wavelength - 2.0).abs() < 1e-9, "{layering:?}");
}

#[test]
fn lattice_kink_climbs_at_a_steady_speed_that_predicts_the_wavelength() {
    for n in [4, 10] {
        let params = LatticeParams::new(LatticeSpec {
            pour: vec![n, n],
            columns: 400,
            ..fig3a().to_spec()
        })
        .unwrap();
        let stop = LatticeStop::new(Some(1800), None).unwrap();
        let (model, _, kink) = analysis::run_lattice(params, &stop);
        // Constant in time: the later climbs share one speed.
        let later = &kink.climbs[kink.climbs.len() / 2..];
        assert!(later.len() >= 2, "N = {n}: {kink:?}");
        for climb in later {
            let off = (climb.speed - kink.kink_speed).abs() / kink.kink_speed;
            assert!(
                off < 0.1,
                "N = {n}: climb at {} vs {}",
                climb.speed,
                kink.kink_speed
            );
        }
        // The conservation law lambda = (N1 + N2)(v + v_up)/v_up against the layers.
        let measured = analysis::lattice(model.pile()).layering.wavelength;
        let off = (kink.predicted_wavelength - measured).abs() / measured;
        assert!(
            off < 0.1,
            "N = {n}: predicted {} measured {measured}",
            kink.predicted_wavelength
        );
    }
}

/// Three species: examples/ternary.toml lays triplets small, medium, large from the bottom
/// (the validation report checks the same run against eq. conser); a short run of it, with
/// no triplet yet, has no order, and its findings (NaN thicknesses among them) read back
/// from JSON as they were written.
#[test]
fn ternary_lays_triplets_and_its_findings_read_back() {
    let (params, stop) = super::common::lattice_example("ternary");
    let (_, a, kink) = analysis::run_lattice(params.clone(), &stop);
    assert_eq!(a.verdict, Verdict::Stratified, "{a:?}");
    assert_eq!(a.layering.order.as_deref(), Some(&[1u8, 2, 3][..]));
    assert!(a.layering.order_share.unwrap() >= 0.9);
    let thickness = a.layering.species_thickness.clone().unwrap();
    assert_eq!(thickness.len(), 3);
    assert!(thickness.iter().all(|&t| t > 20.0), "{thickness:?}");
    assert!(
        (a.layering.wavelength - kink.predicted_wavelength).abs() < 0.1 * a.layering.wavelength
    );

    let (_, short, _) = analysis::run_lattice(params, &LatticeStop::after_steps(300));
    assert_eq!(short.layering.order.as_deref(), Some(&[][..]));
    let json = serde_json::to_string(&short).unwrap();
    let back: analysis::Analysis = serde_json::from_str(&json).unwrap();
    assert_eq!(serde_json::to_string(&back).unwrap(), json);
    assert!(back
        .layering
        .species_thickness
        .unwrap()
        .iter()
        .all(|t| t.is_nan()));

    // Two species write none of the three.
    let fig3a = lattice(fig3a(), 900);
    assert!(fig3a.layering.order.is_none() && fig3a.layering.species_thickness.is_none());
}
