//! The continuum solver: conservation of grains to rounding, the advection and collision
//! parts against exact solutions, convergence under refinement, the stratigraphic record,
//! and the pictures of Fig. 6.

use super::common::{fig6a, fig6b};
use proptest::prelude::*;
use strata_core::continuum::{
    use_simd, Continuum, ContinuumParams, ContinuumSpec, ContinuumStop, InitialState, Simd, LARGE,
    SMALL,
};
use strata_core::flow::{Boundary, Regime};
use strata_files::npy;

fn run(params: ContinuumParams, time: f64) -> Continuum {
    let mut model = Continuum::new(params);
    assert!(model.run(&ContinuumStop::new(time).unwrap(), &mut ()));
    model
}

/// Mean absolute difference of a coarse profile and a fine one averaged onto it.
fn l1_difference(coarse: &[f64], fine: &[f64]) -> f64 {
    let k = fine.len() / coarse.len();
    let total: f64 = coarse
        .iter()
        .enumerate()
        .map(|(i, c)| (c - fine[i * k..(i + 1) * k].iter().sum::<f64>() / k as f64).abs())
        .sum();
    total / coarse.len() as f64
}

fn with_cells(params: ContinuumParams, cells: usize) -> ContinuumParams {
    ContinuumParams::new(ContinuumSpec {
        cells,
        deposit_dz: params.length / cells as f64,
        ..params.to_spec()
    })
    .unwrap()
}

#[test]
fn fig6a_conserves_grains_to_rounding() {
    let model = run(with_cells(fig6a(), 200), 200.0);
    let v = model.volumes();
    assert!(v.imbalance() < 1e-12, "imbalance {}", v.imbalance());
    assert!((v.poured[SMALL] - 200.0).abs() < 1e-9);
    // Against the fields themselves, not the solver's ledger: in a silo nothing leaves, so
    // the pile (sum of h dx) and the rolling layers hold all that was poured,
    // v (R1^0 + R2^0) t = 400.
    let dx = model.dx();
    let pile: f64 = model.h().iter().sum::<f64>() * dx;
    let rolling: f64 = model.r1().iter().chain(model.r2()).sum::<f64>() * dx;
    assert!(
        (pile + rolling - 400.0).abs() < 1e-9 * 400.0,
        "pile {pile} + rolling {rolling} != 400 poured"
    );
    assert!(pile > 300.0, "the pile holds most of it: {pile}");
    // The pile holds what the fields say: the record is as thick as the pile is high.
    for i in 0..200 {
        let recorded = model.deposit().thickness(i);
        assert!((recorded - model.h()[i]).abs() < 1e-9, "cell {i}");
    }
}

/// Any continuum parameters, small grids and short runs.
pub(super) fn any_params() -> impl Strategy<Value = ContinuumParams> {
    (
        (2usize..40, 1.0f64..40.0),
        prop_oneof![Just(Regime::Thin), Just(Regime::Thick)],
        (0.0f64..2.0, 0.01f64..2.0, 0.0f64..1.0, 0.2f64..3.0),
        (0.0f64..1.5, 0.0f64..1.5, 0.0f64..1.5, 0.0f64..1.5),
        (0.0f64..3.0, 0.0f64..3.0, 0.0f64..1.0, 0.0f64..1.0),
        prop_oneof![Just(Boundary::Wall), Just(Boundary::Open)],
        0.1f64..1.0,
    )
        .prop_map(
            |((cells, length), regime, (r1_0, r2_0, epsilon, v), thetas, rates, boundary, c)| {
                ContinuumParams::new(ContinuumSpec {
                    length,
                    cells,
                    regime,
                    r1_0,
                    r2_0,
                    epsilon,
                    v,
                    theta11: thetas.0,
                    theta12: thetas.1,
                    theta21: thetas.2,
                    theta22: thetas.3,
                    g11: rates.0,
                    g22: rates.1,
                    g12: rates.2,
                    g21: rates.3,
                    boundary,
                    courant: c,
                    deposit_dz: length / cells as f64,
                    deposit_tolerance: 0.01,
                })
                .unwrap()
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// For any parameters: poured = static + rolling + outflow per species to 1e-9, no
    /// negative thickness or height, compositions in [0, 1], the record as thick as h.
    #[test]
    fn any_run_conserves_grains_and_stays_physical(params in any_params(), time in 1.0f64..60.0) {
        let cells = params.cells;
        let inflow = params.v * (params.r1_0 + params.r2_0) * time;
        let model = run(params, time);
        let v = model.volumes();
        prop_assert!(v.imbalance() < 1e-9, "imbalance {}", v.imbalance());
        // Against the fields: the pile and the rolling layers hold what was poured, less
        // what left past an open edge (the only amount the fields cannot show).
        let dx = model.dx();
        let held: f64 = (model.h().iter().sum::<f64>()
            + model.r1().iter().chain(model.r2()).sum::<f64>())
            * dx;
        let left = v.outflow[SMALL] + v.outflow[LARGE];
        prop_assert!(
            (held + left - inflow).abs() <= 1e-9 * inflow.max(1.0),
            "held {held} + outflow {left} != poured {inflow}"
        );
        for i in 0..cells {
            prop_assert!(model.r1()[i] >= 0.0 && model.r2()[i] >= 0.0);
            prop_assert!(model.h()[i] >= 0.0);
            prop_assert!((0.0..=1.0).contains(&model.phi1()[i]));
            let recorded = model.deposit().thickness(i);
            prop_assert!((recorded - model.h()[i]).abs() <= 1e-9 * (1.0 + model.h()[i]));
        }
    }
}

/// No collisions: the rolling layer is carried downhill at speed `v`, nothing else moves.
fn advection_only(cells: usize, courant: f64, v: f64) -> ContinuumParams {
    ContinuumParams::new(ContinuumSpec {
        v,
        length: 10.0,
        cells,
        regime: Regime::Thin,
        r1_0: 0.0,
        r2_0: 0.0,
        g11: 0.0,
        g22: 0.0,
        g12: 0.0,
        g21: 0.0,
        boundary: Boundary::Open,
        courant,
        deposit_dz: 10.0 / cells as f64,
        ..fig6a().to_spec()
    })
    .unwrap()
}

fn pulse(x: f64) -> f64 {
    (-((x - 2.5) / 0.5).powi(2)).exp()
}

fn advected_pulse_error(cells: usize, courant: f64, time: f64, v: f64) -> f64 {
    let params = advection_only(cells, courant, v);
    let start = Continuum::new(params.clone());
    let r1: Vec<f64> = (0..cells).map(|i| pulse(start.x(i))).collect();
    let state = InitialState {
        h: vec![0.0; cells],
        phi1: vec![0.0; cells],
        r1,
        r2: vec![0.0; cells],
    };
    let mut model = Continuum::with_state(params, state);
    assert!(model.run(&ContinuumStop::new(time).unwrap(), &mut ()));
    assert!(model.h().iter().all(|&h| h == 0.0));
    (0..cells)
        .map(|i| (model.r1()[i] - pulse(model.x(i) - v * time)).abs())
        .sum::<f64>()
        * model.dx()
}

#[test]
fn advection_moves_a_pulse_at_speed_v() {
    // At Courant number 1 first-order upwinding is the exact shift by one cell a step, at
    // any speed.
    for v in [1.0, 2.5] {
        assert!(
            advected_pulse_error(200, 1.0, 4.0 / v, v) < 1e-12,
            "v = {v}"
        );
    }
    // Below it, the error falls with the grid at the first order of the scheme.
    let errors: Vec<f64> = [200, 400, 800, 1600]
        .iter()
        .map(|&n| advected_pulse_error(n, 0.5, 4.0, 1.0))
        .collect();
    let orders: Vec<f64> = errors.windows(2).map(|p| (p[0] / p[1]).log2()).collect();
    // Numerical diffusion: the order approaches 1 from below as the pulse gets resolved.
    assert!(orders.windows(2).all(|o| o[1] > o[0]), "{orders:?}");
    assert!(
        (0.85..1.1).contains(&orders[2]),
        "observed orders {orders:?}"
    );
}

/// A rolling layer on a uniform slope `theta0 < theta11` of small grains: away from the
/// inlet it stays uniform, the slope stays `theta0`, and it is captured at the rate
/// `g11 (theta11 - theta0)`: `R1(t) = R1(0) exp(-g11 (theta11 - theta0) t)`.
fn capture_decay(cells: usize) -> (f64, f64) {
    let (theta0, r0, time) = (0.3, 0.1, 5.0);
    let params = ContinuumParams::new(ContinuumSpec {
        length: 40.0,
        cells,
        regime: Regime::Thin,
        r1_0: 0.0,
        r2_0: 0.0,
        g12: 0.0,
        g21: 0.0,
        boundary: Boundary::Open,
        deposit_dz: 40.0 / cells as f64,
        ..fig6a().to_spec()
    })
    .unwrap();
    let dx = params.dx();
    let state = InitialState {
        h: (0..cells)
            .map(|i| theta0 * (40.0 - (i as f64 + 0.5) * dx))
            .collect(),
        phi1: vec![1.0; cells],
        r1: vec![r0; cells],
        r2: vec![0.0; cells],
    };
    let rate = params.g11 * (params.theta11 - theta0);
    let mut model = Continuum::with_state(params, state);
    assert!(model.run(&ContinuumStop::new(time).unwrap(), &mut ()));
    let exact = r0 * (-rate * time).exp();
    // Far from the inlet (whose front has moved to x = v t) and from the open end.
    let middle = (cells / 2)..(cells * 3 / 4);
    let theta = model.theta();
    let mut worst: f64 = 0.0;
    for i in middle {
        assert!(
            (theta[i] - theta0).abs() < 1e-9,
            "slope changed at cell {i}"
        );
        worst = worst.max((model.r1()[i] - exact).abs());
    }
    (worst, exact)
}

#[test]
fn capture_decays_exponentially_at_the_predicted_rate() {
    let errors: Vec<f64> = [100, 200, 400]
        .iter()
        .map(|&n| capture_decay(n).0)
        .collect();
    let (_, exact) = capture_decay(100);
    assert!(errors[0] < 0.05 * exact, "{errors:?} against {exact}");
    for pair in errors.windows(2) {
        let order = (pair[0] / pair[1]).log2();
        assert!(
            (0.8..1.2).contains(&order),
            "observed order {order} from {errors:?}"
        );
    }
}

#[test]
fn single_species_pile_converges_at_first_order() {
    // Only large grains: the Bouchaud-de Gennes pile of one species.
    let params = ContinuumParams::new(ContinuumSpec {
        regime: Regime::Thin,
        r1_0: 0.0,
        r2_0: 0.5,
        ..fig6a().to_spec()
    })
    .unwrap();
    let h: Vec<Vec<f64>> = [100, 200, 400]
        .iter()
        .map(|&n| run(with_cells(params.clone(), n), 100.0).h().to_vec())
        .collect();
    let (e1, e2) = (l1_difference(&h[0], &h[1]), l1_difference(&h[1], &h[2]));
    let order = (e1 / e2).log2();
    assert!(
        (0.8..1.2).contains(&order),
        "observed order {order} ({e1}, {e2})"
    );
}

#[test]
fn fig6a_converges_under_refinement_early_on() {
    // Before the layers form (t = 10) the two-species thick flow converges like the rest;
    // later the stratifying instability amplifies differences (docs/numerics.md).
    let h: Vec<Vec<f64>> = [100, 200, 400, 800]
        .iter()
        .map(|&n| run(with_cells(fig6a(), n), 10.0).h().to_vec())
        .collect();
    let e: Vec<f64> = h.windows(2).map(|w| l1_difference(&w[0], &w[1])).collect();
    assert!(
        e[2] < e[1] && e[1] < e[0],
        "differences do not shrink: {e:?}"
    );
}

/// Composition changes up the deposit at cell column `i` of a `[rows, cells]` raster: the
/// crossings of the column's mean composition (the layers of Fig. 6a are mixtures, a
/// sawtooth between about 0.35 and 0 in the lower part of the pile).
fn layer_boundaries(raster: &[f32], cells: usize, i: usize) -> usize {
    let column: Vec<f32> = raster
        .chunks_exact(cells)
        .map(|row| row[i])
        .filter(|p| !p.is_nan())
        .collect();
    let mean = column.iter().sum::<f32>() / column.len() as f32;
    let above: Vec<bool> = column.iter().map(|&p| p > mean).collect();
    above.windows(2).filter(|w| w[0] != w[1]).count()
}

#[test]
fn fig6a_stratifies_on_two_grids() {
    for cells in [200, 400] {
        let model = run(with_cells(fig6a(), cells), 800.0);
        let dz = model.params().deposit_dz;
        let rows = model.deposit().rows(dz);
        let raster = model.deposit().raster(dz, rows);
        // Verticals through the lower two thirds of the pile cross many layer pairs.
        for x in [25.0, 35.0, 45.0] {
            let i = (x / model.dx()) as usize;
            let n = layer_boundaries(&raster, cells, i);
            assert!(n >= 15, "{cells} cells, x = {x}: {n} layer boundaries");
        }
    }
}

/// The kink's record is spaced in time, so a shorter time step finds the same climbs: with
/// one sample a step, Fig. 6a at courant 0.05625 found none (its front, stalling for many
/// steps in each cell, never fell over the detector's ten samples) and was "segregated".
#[test]
fn fig6a_kink_and_verdict_hold_at_a_short_time_step() {
    let found = |courant: f64| {
        let params = ContinuumParams::new(ContinuumSpec {
            courant,
            ..with_cells(fig6a(), 200).to_spec()
        })
        .unwrap();
        let (_, analysis, kink) =
            strata_core::analysis::run_continuum(params, &ContinuumStop::new(800.0).unwrap());
        (analysis.verdict, kink.climbs.len(), kink.period)
    };
    let (verdict, climbs, period) = found(0.9);
    let (short_verdict, short_climbs, short_period) = found(0.05625);
    assert_eq!(short_verdict, verdict);
    assert!(
        climbs >= 8 && short_climbs >= 8,
        "{climbs} and {short_climbs} climbs"
    );
    assert!(
        (short_period - period).abs() < 0.2 * period,
        "period {period} against {short_period}"
    );
}

#[test]
fn fig6b_puts_small_grains_on_top_and_large_at_the_bottom() {
    for cells in [200, 400] {
        let model = run(with_cells(fig6b(), cells), 800.0);
        let dz = model.params().deposit_dz;
        let rows = model.deposit().rows(dz);
        let raster = model.deposit().raster(dz, rows);
        let mean_phi = |range: std::ops::Range<f64>| {
            let (a, b) = (
                (range.start / model.dx()) as usize,
                (range.end / model.dx()) as usize,
            );
            let values: Vec<f32> = raster
                .chunks_exact(cells)
                .flat_map(|row| row[a..b].to_vec())
                .filter(|p| !p.is_nan())
                .collect();
            values.iter().sum::<f32>() / values.len() as f32
        };
        // Upper part of the pile: small grains only; lower part: mostly large.
        assert!(
            mean_phi(0.0..12.0) > 0.9,
            "{cells} cells: {}",
            mean_phi(0.0..12.0)
        );
        assert!(
            mean_phi(38.0..50.0) < 0.1,
            "{cells} cells: {}",
            mean_phi(38.0..50.0)
        );
    }
}

#[test]
fn deposit_export_is_float32_phi_with_nan_above_the_pile() {
    let model = run(with_cells(fig6a(), 100), 100.0);
    let dz = 0.25;
    let mut bytes = Vec::new();
    npy::write_deposit(&mut bytes, model.deposit(), dz).unwrap();
    let array = npy::read(&mut bytes.as_slice()).unwrap();
    assert_eq!(array.dtype, npy::Dtype::F32);
    let rows = model.deposit().rows(dz);
    assert_eq!(array.shape, vec![rows, 100]);
    let values = array.to_f32();
    for i in 0..100 {
        let h = model.h()[i];
        for row in 0..rows {
            let v = values[row * 100 + i];
            let middle = (row as f64 + 0.5) * dz;
            if middle < h - dz {
                assert!((0.0..=1.0).contains(&v), "cell {i} row {row}: {v}");
            } else if middle > h + dz {
                assert!(v.is_nan(), "cell {i} row {row} above h = {h}: {v}");
            }
        }
    }
    // The composition recorded adds up to the small grains in the pile.
    let small: f64 = (0..100)
        .map(|i| {
            model
                .deposit()
                .layers(i)
                .map(|l| l.thickness * l.phi1)
                .sum::<f64>()
        })
        .sum::<f64>()
        * model.dx();
    let v = model.volumes();
    assert!((small - v.static_[SMALL]).abs() < 0.05 * v.static_[SMALL]);
    assert!(v.static_[LARGE] > 0.0);
}

#[test]
fn fig6b_without_cross_amplification_segregates_without_layers() {
    // With g12 = g21 = 0 the lower part of the pile is large grains with no layers; with the
    // paper's 0.1 this implementation finds thin mixed layers there (docs/numerics.md).
    for cells in [200, 400] {
        let params = ContinuumParams::new(ContinuumSpec {
            g12: 0.0,
            g21: 0.0,
            ..with_cells(fig6b(), cells).to_spec()
        })
        .unwrap();
        let model = run(params, 800.0);
        let dz = model.params().deposit_dz;
        let rows = model.deposit().rows(dz);
        let raster = model.deposit().raster(dz, rows);
        for x in [35.0, 45.0] {
            let i = (x / model.dx()) as usize;
            let n = layer_boundaries(&raster, cells, i);
            assert!(n <= 1, "{cells} cells, x = {x}: {n} layer boundaries");
        }
    }
}

#[test]
fn thin_flow_segregation_reaches_the_steady_state_of_the_silo() {
    // examples/continuum-thin-segregated.toml: delta = -0.4, weak cross rates. In the steady
    // state (paper section V.A) the profiles keep their shape and the pile rises uniformly
    // at dh/dt = v R^0 / L.
    let params = ContinuumParams::new(ContinuumSpec {
        regime: Regime::Thin,
        r1_0: 0.5,
        r2_0: 0.5,
        theta11: 0.8,
        theta22: 0.4,
        g12: 0.02,
        g21: 0.02,
        ..with_cells(fig6a(), 200).to_spec()
    })
    .unwrap();
    let rise = params.v * (params.r1_0 + params.r2_0) / params.length;
    let mut model = Continuum::new(params);
    assert!(model.run_until(1000.0, &mut ()));
    let (h0, r1_0, r2_0) = (model.h().to_vec(), model.r1().to_vec(), model.r2().to_vec());
    assert!(model.run_until(1100.0, &mut ()));
    for i in 0..200 {
        let dh = model.h()[i] - h0[i];
        assert!(
            (dh - 100.0 * rise).abs() < 0.05 * 100.0 * rise,
            "cell {i}: rose {dh}"
        );
        assert!((model.r1()[i] - r1_0[i]).abs() < 0.01, "cell {i}");
        assert!((model.r2()[i] - r2_0[i]).abs() < 0.02, "cell {i}");
    }
    // Segregated: small grains at the surface uphill, large downhill.
    assert!(model.phi1()[..60].iter().all(|&p| p > 0.99));
    assert!(model.phi1()[140..].iter().all(|&p| p < 0.01));
}

/// The numbers docs/numerics.md and docs/performance.md quote on Fig. 6a's convergence and
/// time step are those the solver gives: the section of docs/numerics.md between its
/// markers is this test's table (`STRATA_UPDATE_DOCS=1` rewrites it). About 4 s.
#[test]
fn numerics_md_holds_the_convergence_tables_of_fig6a() {
    use std::fmt::Write as _;
    let mut out = String::new();
    let grids = [100, 200, 400, 800];
    writeln!(
        out,
        "Fig. 6a: mean |h difference| between successive grids {grids:?}"
    )
    .unwrap();
    for time in [10.0, 100.0, 200.0, 800.0] {
        let h: Vec<Vec<f64>> = grids
            .iter()
            .map(|&n| run(with_cells(fig6a(), n), time).h().to_vec())
            .collect();
        let e: Vec<String> = h
            .windows(2)
            .map(|w| format!("{:.4}", l1_difference(&w[0], &w[1])))
            .collect();
        writeln!(out, "  t = {time}: {}", e.join(", ")).unwrap();
    }
    writeln!(
        out,
        "Fig. 6a, 200 cells: the same between courant 0.9, 0.45, 0.225, 0.1125"
    )
    .unwrap();
    for time in [10.0, 50.0] {
        let h: Vec<Vec<f64>> = [0.9, 0.45, 0.225, 0.1125]
            .iter()
            .map(|&courant| {
                let params = ContinuumParams::new(ContinuumSpec {
                    courant,
                    ..with_cells(fig6a(), 200).to_spec()
                })
                .unwrap();
                run(params, time).h().to_vec()
            })
            .collect();
        let e: Vec<String> = h
            .windows(2)
            .map(|w| format!("{:.4}", l1_difference(&w[0], &w[1])))
            .collect();
        writeln!(out, "  t = {time}: {}", e.join(", ")).unwrap();
    }
    writeln!(
        out,
        "Fig. 6a at t = 800: layer-pair thickness (docs/analysis.md) on {grids:?}"
    )
    .unwrap();
    for &n in &grids {
        let model = run(with_cells(fig6a(), n), 800.0);
        let a = strata_core::analysis::of_deposit(model.deposit(), n, model.dx(), 2.0);
        writeln!(
            out,
            "  {n} cells: {:.3} ({:.2} pairs)",
            a.layering.wavelength, a.layering.layer_pairs
        )
        .unwrap();
    }
    // What bounds the time step: the collision term of the rolling layers, or the uphill
    // advection of h; and in which cells.
    let params = fig6a();
    let mut model = Continuum::new(params.clone());
    let inv_dx = 1.0 / model.dx();
    let (mut steps, mut by_collision, mut near_wall) = (0, 0, 0);
    while model.time() < 800.0 {
        let theta = model.theta();
        let mut worst = (inv_dx, 0, false);
        for (i, &slope) in theta.iter().enumerate() {
            let e = params.exchange(slope, model.phi1()[i], model.r1()[i], model.r2()[i]);
            let (collision, coupling) = (inv_dx + e.collision_rate, e.slope_coupling * inv_dx);
            let bound = collision.max(coupling);
            if bound > worst.0 {
                worst = (bound, i, collision >= coupling);
            }
        }
        steps += 1;
        by_collision += usize::from(worst.2);
        near_wall += usize::from(worst.1 >= params.cells * 9 / 10);
        model.step_towards(800.0);
    }
    writeln!(
        out,
        "Fig. 6a, 400 cells: {steps} steps, mean dt {:.4}; bound by the collision term in \
         {by_collision}, by a cell of the last tenth next to the wall in {near_wall}",
        800.0 / steps as f64
    )
    .unwrap();
    super::common::keep_section(
        "docs/numerics.md",
        "the convergence tables",
        &format!("```\n{out}```\n"),
        "cargo test --release --test it numerics_md",
    );
}

/// Everything a run leaves, bit for bit: the fields, the record, the ledger, the time.
fn outcome(model: &Continuum) -> Vec<u64> {
    let fields = [model.h(), model.r1(), model.r2(), model.phi1()];
    let record = (0..model.params().cells).flat_map(|i| {
        model
            .deposit()
            .layers(i)
            .flat_map(|l| [l.thickness, l.phi1])
            .collect::<Vec<_>>()
    });
    let v = model.volumes();
    fields
        .into_iter()
        .flatten()
        .copied()
        .chain(record)
        .chain(v.static_.into_iter().chain(v.outflow))
        .chain([model.time()])
        .map(f64::to_bits)
        .collect()
}

/// The solver's sweeps are compiled for several vector widths (SSE2, AVX2, AVX-512 on
/// x86-64); every one this processor has gives the same runs, bit for bit: Fig. 6a's
/// parameters in thick and thin flow, on a silo and on an open heap, from the paper's start
/// and from a state that meets the limits (bare cells and cells all but bare, steps up and
/// down, rolling layers that stop short of the end).
#[test]
fn every_vector_width_gives_the_same_run() {
    let levels = Simd::available();
    let mut runs = 0;
    for regime in [Regime::Thick, Regime::Thin] {
        for boundary in [Boundary::Wall, Boundary::Open] {
            let params = ContinuumParams::new(ContinuumSpec {
                cells: 203,
                regime,
                boundary,
                ..fig6a().to_spec()
            })
            .unwrap();
            let n = params.cells;
            let height = |i: usize| match i % 7 {
                0 | 1 => 0.0,
                2 => 1e-4,
                _ => 2.0 - 0.009 * i as f64,
            };
            let steep = InitialState {
                h: (0..n).map(height).collect(),
                phi1: (0..n).map(|i| (i % 5) as f64 / 4.0).collect(),
                r1: (0..n)
                    .map(|i| if i < 150 { 0.3 * (i % 3) as f64 } else { 0.0 })
                    .collect(),
                r2: (0..n).map(|i| if i < 120 { 0.5 } else { 0.0 }).collect(),
            };
            for start in [None, Some(steep)] {
                let run = |level| {
                    use_simd(Some(level));
                    let mut model = match start.clone() {
                        None => Continuum::new(params.clone()),
                        Some(state) => Continuum::with_state(params.clone(), state),
                    };
                    for _ in 0..600 {
                        model.step_towards(f64::INFINITY);
                    }
                    use_simd(None);
                    outcome(&model)
                };
                let reference = run(Simd::Baseline);
                for &level in &levels[1..] {
                    assert!(
                        run(level) == reference,
                        "{level:?} differs from the baseline ({regime:?}, {boundary:?})"
                    );
                    runs += 1;
                }
            }
        }
    }
    println!("{runs} runs compared with the baseline ({levels:?} available)");
}
