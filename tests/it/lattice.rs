//! The lattice model against docs/model.md: the reference vector, the plain
//! implementation (for two to five species, packets or random pouring, smooth or rough
//! grains), conservation of grains, the format of the pile export, and the physics of
//! Fig. 3 (layers when s22 > s11, none when s22 < s11).

use proptest::prelude::*;
use strata_core::analysis;
use strata_core::flow::{Boundary, Regime};
use strata_core::lattice::plain::PlainLattice;
use strata_core::lattice::{
    Cell, Lattice, LatticeParams, LatticeSpec, LatticeStop, Pile, Pouring, StopReason, LARGE, SMALL,
};
use strata_files::npy;

use super::common::{fig3a, fig3b};

fn run(params: LatticeParams, stop: LatticeStop) -> (Lattice, StopReason) {
    let mut lattice = Lattice::new(params);
    let reason = lattice.run(&stop, &mut ());
    (lattice, reason)
}

const FIG3_STOP: LatticeStop = LatticeStop::at_height(900);

#[test]
fn reference_vector_of_docs_model_md() {
    let (lattice, reason) = run(fig3a(), FIG3_STOP);
    assert_eq!(reason, StopReason::MaxHeight);
    assert_eq!(lattice.steps(), 3694);
    let census = lattice.census();
    assert_eq!(census.static_, [36881, 36592]);
    assert_eq!(census.rolling, [59, 348]);
    assert_eq!(census.poured, [36940, 36940]);
    assert_eq!(census.outflow, [0, 0]);
    assert!(lattice.pile().heights()[0] >= 900);
}

/// The filled silo of docs/model.md ("The wall"): Fig. 3a run on to 2400, where its toe has
/// long reached the wall.
#[test]
fn reference_vector_of_a_filled_silo() {
    let (lattice, reason) = run(fig3a(), LatticeStop::at_height(2400));
    assert_eq!(reason, StopReason::MaxHeight);
    assert_eq!(lattice.steps(), 18610);
    let census = lattice.census();
    assert_eq!(census.static_, [186029, 185833]);
    assert_eq!(census.rolling, [71, 267]);
    let h = lattice.pile().heights();
    assert_eq!((h[198], h[199]), (1323, 1325));
    let mut plain = PlainLattice::new(fig3a());
    plain.run(&LatticeStop::at_height(2400));
    assert_eq!(lattice.pile().to_raster(), plain.to_raster());
}

#[test]
fn reference_vector_cell_for_cell_against_the_plain_rule() {
    let (lattice, _) = run(fig3a(), FIG3_STOP);
    let mut plain = PlainLattice::new(fig3a());
    plain.run(&FIG3_STOP);
    assert_eq!(plain.steps, 3694);
    assert_eq!(lattice.pile().to_raster(), plain.to_raster());
}

/// The most any column stands above both of its neighbours (the edge columns above their one
/// neighbour).
fn most_above_both_neighbours(heights: &[u32]) -> i64 {
    let h = |i: usize| i64::from(heights[i]);
    (0..heights.len())
        .map(|i| {
            let left = if i > 0 { h(i - 1) } else { h(i + 1) };
            let right = if i + 1 < heights.len() {
                h(i + 1)
            } else {
                h(i - 1)
            };
            h(i) - left.max(right)
        })
        .max()
        .unwrap_or(0)
}

/// The wall of a silo that fills (docs/model.md, "The wall"): run on far past the height at
/// which the toe reaches the wall, the pile grows no tower (no column more than a step's
/// pour above both neighbours, the wall column within `max s_ab + 1` of its neighbour, the
/// pile no taller than column 1 and a packet), and its wavelength and kink speed stay within
/// 15% of those of the pile before its toe reached the wall. The rule before this one left
/// Fig. 3a's wall column 7255 high at 2400, beside a neighbour of 1276.
#[test]
fn a_filled_silo_grows_no_tower_and_keeps_its_layers() {
    let random = super::common::lattice_example("fig3a-random").0;
    let ternary = super::common::lattice_example("ternary").0;
    for (name, params, before, after) in [
        ("fig3a", fig3a(), 900, 2400),
        ("ternary", ternary, 1100, 1800),
        ("fig3a-random", random, 900, 2400),
    ] {
        let (l, flux) = (params.columns, params.flux() as i64);
        let (early, pile_before, kink_before) =
            analysis::run_lattice(params.clone(), &LatticeStop::at_height(before));
        let (late, pile_after, kink_after) =
            analysis::run_lattice(params.clone(), &LatticeStop::at_height(after));
        let (h0, h) = (early.pile().heights(), late.pile().heights());
        assert_eq!(
            h0[l - 1],
            params.substrate,
            "{name}: the toe reached the wall early"
        );
        assert!(
            h[l - 1] > h[l / 2] / 2,
            "{name}: the silo did not fill: {h:?}"
        );
        let above = most_above_both_neighbours(h);
        assert!(
            above <= flux,
            "{name}: a column {above} above both neighbours"
        );
        assert!(
            i64::from(h[l - 1]) - i64::from(h[l - 2]) <= i64::from(params.max_slope()) + 1,
            "{name}: the wall column {} beside {}",
            h[l - 1],
            h[l - 2]
        );
        assert!(
            u64::from(late.pile().max_height()) <= u64::from(h[0]) + flux as u64,
            "{name}: the pile is {} high for a column 1 of {}",
            late.pile().max_height(),
            h[0]
        );
        let (w0, w) = (
            pile_before.layering.wavelength,
            pile_after.layering.wavelength,
        );
        assert!(
            (w / w0 - 1.0).abs() < 0.15,
            "{name}: wavelength {w0} -> {w}"
        );
        let (v0, v) = (kink_before.kink_speed, kink_after.kink_speed);
        assert!(
            (v / v0 - 1.0).abs() < 0.15,
            "{name}: kink speed {v0} -> {v}"
        );
    }
}

/// Changes of species up the middle column, substrate excluded.
fn species_changes_up(pile: &Pile, column: usize) -> usize {
    let grains: Vec<Cell> = pile
        .column_runs(column)
        .filter(|(cell, _)| cell.species().is_some())
        .map(|(cell, _)| cell)
        .collect();
    grains.windows(2).filter(|w| w[0] != w[1]).count()
}

#[test]
fn fig3a_stratifies_and_fig3b_segregates() {
    let (a, _) = run(fig3a(), FIG3_STOP);
    let (b, _) = run(fig3b(), FIG3_STOP);
    // Fig. 3a: layer pairs cross the pile (5 or more pairs on each of these verticals).
    for column in [20, 40, 60, 80] {
        let changes = species_changes_up(a.pile(), column);
        assert!(
            changes >= 10,
            "Fig. 3a column {column} has only {changes} layer boundaries"
        );
    }
    // Fig. 3b: large grains at the bottom, small on top: one boundary at most, away from the
    // small staircase where the two regions meet.
    for column in [20, 60, 80, 100, 120] {
        let changes = species_changes_up(b.pile(), column);
        assert!(
            changes <= 1,
            "Fig. 3b column {column} has {changes} boundaries"
        );
    }
    // Its surface: small grains on the upper part of the slope, large on the lower part.
    // (Beyond the toe of the pile the surface is the substrate.)
    let surface = |range: std::ops::Range<usize>, cells: &[Cell]| {
        range.filter(|&i| cells.contains(&b.pile().top(i))).count()
    };
    assert_eq!(surface(0..70, &[Cell::SMALL]), 70);
    assert_eq!(surface(90..200, &[Cell::LARGE, Cell::Substrate]), 110);
}

#[test]
fn pile_export_is_the_npy_of_model_md() {
    let (lattice, _) = run(fig3a(), FIG3_STOP);
    let mut bytes = Vec::new();
    npy::write_pile(&mut bytes, lattice.pile()).unwrap();
    assert_eq!(&bytes[..6], b"\x93NUMPY");
    let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    assert_eq!(
        (10 + header_len) % 64,
        0,
        "data must start on a 64-byte boundary"
    );
    let header = std::str::from_utf8(&bytes[10..10 + header_len]).unwrap();
    assert!(header.contains("'descr': '|u1'"), "{header}");
    assert!(header.contains("'fortran_order': False"), "{header}");
    let array = npy::read(&mut bytes.as_slice()).unwrap();
    let height = lattice.pile().max_height() as usize;
    assert_eq!(array.shape, vec![height, 200]);
    // Row 0 is the bottom: substrate everywhere.
    assert!(array.data[..200].iter().all(|&c| c == 3));
    // Column 1 is 900 high: its cell 899 is a grain, the row above it (if any) is empty.
    assert_ne!(array.data[899 * 200], 0);
    assert!(array.data.iter().all(|&c| c <= 3));
    let census = lattice.census();
    let count = |code: u8| array.data.iter().filter(|&&c| c == code).count() as u64;
    assert_eq!(count(1), census.static_[SMALL]);
    assert_eq!(count(2), census.static_[LARGE]);
    assert_eq!(count(3), 200);
    assert_eq!(
        [Cell::Empty, Cell::SMALL, Cell::LARGE, Cell::Substrate].map(|c| c.code(2)),
        [0, 1, 2, 3]
    );
}

#[test]
fn same_configuration_same_bytes() {
    let export = || {
        let (lattice, _) = run(fig3b(), FIG3_STOP);
        let mut bytes = Vec::new();
        npy::write_pile(&mut bytes, lattice.pile()).unwrap();
        bytes
    };
    assert_eq!(export(), export());
}

#[test]
fn long_runs_split_across_run_words() {
    let mut pile = Pile::new(2, 0, 2);
    let big = (1 << 28) + 5;
    pile.push(0, Cell::SMALL, big);
    pile.push(0, Cell::SMALL, 3);
    pile.push(0, Cell::LARGE, 1);
    let runs: Vec<_> = pile.column_runs(0).collect();
    assert_eq!(
        runs.iter().map(|r| u64::from(r.1)).sum::<u64>(),
        big as u64 + 4
    );
    assert!(runs.len() >= 3);
    assert_eq!(pile.heights()[0], big + 4);
    assert_eq!(pile.top(0), Cell::LARGE);
    assert_eq!(pile.cell(0, big + 2), Cell::SMALL);
    assert_eq!(pile.cell(0, big + 3), Cell::LARGE);
    assert_eq!(pile.top(1), Cell::Empty);
    assert_eq!(pile.census()[1], big as u64 + 3);
}

#[test]
fn open_edge_lets_grains_out_and_wall_keeps_them() {
    let stop = LatticeStop::new(None, Some(3000)).unwrap();
    let open = LatticeParams::new(LatticeSpec {
        columns: 60,
        boundary: Boundary::Open,
        ..fig3a().to_spec()
    })
    .unwrap();
    let (lattice, reason) = run(open.clone(), stop);
    assert_eq!(reason, StopReason::Steps);
    let census = lattice.census();
    assert!(census.outflow[SMALL] > 0 && census.outflow[LARGE] > 0);
    // The heap saturates: column 1 can never exceed substrate + L (max s + 1).
    assert!(lattice.pile().heights()[0] <= 1 + 60 * 8);
    let (walled, _) = run(
        LatticeParams::new(LatticeSpec {
            boundary: Boundary::Wall,
            ..open.to_spec()
        })
        .unwrap(),
        stop,
    );
    assert_eq!(walled.census().outflow, [0, 0]);
}

/// Column counts to draw from: any up to 200, and more often one next to a multiple of 64,
/// where the fast lattice's column sets carry from one 64-bit word to the next.
fn any_columns() -> impl Strategy<Value = usize> {
    prop_oneof![
        2usize..=200,
        prop::sample::select(vec![63, 64, 65, 127, 128, 129, 191, 192, 193]),
    ]
}

/// Any lattice parameters: two to five species (three most often), both boundaries and
/// regimes, `epsilon` 0 (larger grains always screened in thick flow), 1 or more, fluxes
/// often 0, packets or random pouring, smooth or rough grains, on up to 200 columns.
fn any_params() -> impl Strategy<Value = LatticeParams> {
    let flux = prop_oneof![1 => Just(0u32), 3 => 1u32..8];
    let species = prop_oneof![1 => Just(2usize), 2 => Just(3), 1 => 4usize..=5];
    species
        .prop_flat_map(move |k| {
            (
                any_columns(),
                prop_oneof![Just(Regime::Thin), Just(Regime::Thick)],
                prop::collection::vec(flux.clone(), k),
                prop_oneof![Just(0u32), Just(1), 2u32..12],
                prop::collection::vec(prop::collection::vec(0u32..9, k), k),
                0u32..3,
                prop_oneof![Just(Boundary::Wall), Just(Boundary::Open)],
                (
                    prop_oneof![Just(Pouring::Packets), Just(Pouring::Random)],
                    any::<u64>(),
                    prop_oneof![3 => Just(0u32), 1 => 1u32..4],
                ),
            )
        })
        .prop_filter_map(
            "nothing poured",
            |(columns, regime, pour, epsilon, slopes, substrate, boundary, noise)| {
                let (pouring, seed, slope_noise) = noise;
                LatticeParams::new(LatticeSpec {
                    columns,
                    regime,
                    pour,
                    epsilon,
                    slopes,
                    substrate,
                    boundary,
                    pouring,
                    seed,
                    slope_noise,
                })
                .ok()
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// poured = static + rolling + outflow for each species after every step, and the fast
    /// lattice is the plain rule, cell for cell and grain for grain, for any number of
    /// species and with the same draws. Runs are long enough for packets to roll past
    /// column 64 and beyond, and for small silos to fill (the wall column then stays within
    /// `max s_ab + 1` of its neighbour).
    #[test]
    fn grains_are_conserved_and_fast_equals_plain(params in any_params(), steps in 1u64..3000) {
        let k = params.species();
        let mut fast = Lattice::new(params.clone());
        let mut plain = PlainLattice::new(params.clone());
        for _ in 0..steps {
            fast.step();
            plain.step();
            // The front: the end of the first unbroken run of rolling columns.
            let rolling: Vec<bool> =
                fast.rolling_packets().map(|p| p.iter().any(|&n| n > 0)).collect();
            let front = rolling.iter().position(|&r| r).map(|first| {
                first + rolling[first..].iter().take_while(|&&r| r).count() - 1
            });
            prop_assert_eq!(fast.front(), front);
            let c = fast.census();
            for s in 0..k {
                prop_assert_eq!(c.poured[s], c.static_[s] + c.rolling[s] + c.outflow[s]);
            }
            // A wall column never stands more than max s_ab + 1 above its neighbour.
            let h = fast.pile().heights();
            let l = h.len();
            if params.boundary == Boundary::Wall {
                prop_assert!(h[l - 1] <= h[l - 2] + params.max_slope() + 1);
            }
        }
        let c = fast.census();
        prop_assert_eq!(&c.static_, &plain.static_);
        prop_assert_eq!(&c.outflow, &plain.outflow);
        prop_assert_eq!(&c.poured, &plain.poured);
        for (i, packet) in fast.rolling_packets().enumerate() {
            let packet: Vec<u64> = packet.iter().map(|&n| u64::from(n)).collect();
            prop_assert_eq!(packet, plain.rolling(i));
        }
        prop_assert_eq!(fast.pile().to_raster(), plain.to_raster());
        let census = fast.pile().census();
        prop_assert_eq!(&census[1..=k], &c.static_[..]);
    }
}

/// Three species on 130 columns (three words of column sets), in both regimes: the fast
/// lattice and the plain rule agree cell for cell over a long run, in packets and at random,
/// smooth and rough.
#[test]
fn three_species_fast_equals_plain_over_a_long_run() {
    for (regime, pouring, slope_noise) in [
        (Regime::Thick, Pouring::Packets, 0),
        (Regime::Thin, Pouring::Packets, 0),
        (Regime::Thick, Pouring::Random, 0),
        (Regime::Thick, Pouring::Random, 1),
    ] {
        let params = LatticeParams::new(LatticeSpec {
            columns: 130,
            regime,
            pour: vec![4, 4, 4],
            epsilon: 1,
            slopes: vec![vec![3, 5, 6], vec![2, 4, 5], vec![1, 3, 5]],
            substrate: 1,
            boundary: Boundary::Wall,
            pouring,
            seed: 9,
            slope_noise,
        })
        .unwrap();
        let stop = LatticeStop::at_height(400);
        let (fast, _) = run(params.clone(), stop);
        let mut plain = PlainLattice::new(params);
        plain.run(&stop);
        assert_eq!(
            fast.steps(),
            plain.steps,
            "{regime:?} {pouring:?} {slope_noise}"
        );
        assert_eq!(
            fast.pile().to_raster(),
            plain.to_raster(),
            "{regime:?} {pouring:?} {slope_noise}"
        );
        assert!(fast.pile().census()[1..4].iter().all(|&n| n > 1000));
    }
}

/// Random pouring: the seed makes the pile (the same seed the same bytes, another seed
/// another pile), each species is poured in proportion to its `N_a` (5 : 3 : 2 here, over
/// 200 000 grains, within 1%), and every grain is accounted for.
#[test]
fn random_pouring_follows_the_seed_and_the_proportions() {
    let params = |seed| {
        LatticeParams::new(LatticeSpec {
            pouring: Pouring::Random,
            seed,
            pour: vec![5, 3, 2],
            slopes: vec![vec![4, 6, 7], vec![3, 5, 6], vec![2, 4, 6]],
            ..fig3a().to_spec()
        })
        .unwrap()
    };
    let stop = LatticeStop::after_steps(20_000);
    let (a, _) = run(params(3), stop);
    let (b, _) = run(params(3), stop);
    let (c, _) = run(params(4), stop);
    assert_eq!(a.pile().to_raster(), b.pile().to_raster());
    assert_ne!(a.pile().to_raster(), c.pile().to_raster());
    let census = a.census();
    assert_eq!(census.poured.iter().sum::<u64>(), 200_000);
    for (s, share) in [0.5, 0.3, 0.2].into_iter().enumerate() {
        let poured = census.poured[s] as f64 / 200_000.0;
        assert!((poured - share).abs() < 0.01, "species {s}: {poured}");
        assert_eq!(
            census.poured[s],
            census.static_[s] + census.rolling[s] + census.outflow[s]
        );
    }
    // Packets pour exactly N_a a step.
    let packets = LatticeParams::new(LatticeSpec {
        pouring: Pouring::Packets,
        ..params(3).to_spec()
    })
    .unwrap();
    let (p, _) = run(packets, stop);
    assert_eq!(p.census().poured, [100_000, 60_000, 40_000]);
}

/// Slope noise shifts each threshold: with `q = 0` the pile is the smooth one whatever the
/// seed, and with `q > 0` it depends on the seed.
#[test]
fn slope_noise_draws_only_when_asked() {
    let params = |seed, slope_noise| {
        LatticeParams::new(LatticeSpec {
            seed,
            slope_noise,
            ..fig3a().to_spec()
        })
        .unwrap()
    };
    let stop = LatticeStop::after_steps(2000);
    let pile = |seed, q| run(params(seed, q), stop).0.pile().to_raster();
    assert_eq!(pile(1, 0), pile(2, 0));
    assert_eq!(pile(1, 0), run(fig3a(), stop).0.pile().to_raster());
    assert_eq!(pile(1, 1), pile(1, 1));
    assert_ne!(pile(1, 1), pile(2, 1));
    assert_ne!(pile(1, 1), pile(1, 0));
}

/// The cells of `pile` (of two species) counted off its `pile.npy` raster, by code, after
/// checking that every column holds as many cells as its height says, with no gap.
fn cells_in_raster(pile: &Pile) -> [u64; 4] {
    let raster = pile.to_raster();
    let l = pile.columns();
    for (i, &height) in pile.heights().iter().enumerate() {
        let column: Vec<u8> = raster.iter().skip(i).step_by(l).copied().collect();
        let filled = column.iter().take_while(|&&c| c != 0).count();
        assert_eq!(filled, height as usize, "column {i}");
        assert!(column[filled..].iter().all(|&c| c == 0));
    }
    let mut cells = [0u64; 4];
    for &code in &raster {
        cells[usize::from(code)] += 1;
    }
    cells
}

/// Conservation counted in the pile itself, not in the lattice's own counters: the small
/// and large cells of the raster are the census's static grains, the substrate is where it
/// started, and every grain poured (steps x flux) is in the pile, rolling, or gone out.
/// Shallow slopes on 100 columns, so that the grains reach the edge and, open, leave.
#[test]
fn grains_are_conserved_in_the_pile_itself() {
    let mut outflow_seen = false;
    for boundary in [Boundary::Wall, Boundary::Open] {
        for regime in [Regime::Thin, Regime::Thick] {
            for (n1, n2, epsilon) in [(10, 10, 1), (7, 3, 0), (0, 5, 2), (4, 0, 3), (6, 9, 5)] {
                let params = LatticeParams::new(LatticeSpec::binary(
                    100,
                    regime,
                    [n1, n2],
                    epsilon,
                    [[2, 4], [1, 3]],
                    2,
                    boundary,
                ))
                .unwrap();
                let case = format!("{boundary:?} {regime:?} N1 {n1} N2 {n2} epsilon {epsilon}");
                let mut lattice = Lattice::new(params);
                for _ in 0..8 {
                    for _ in 0..500 {
                        lattice.step();
                    }
                    let cells = cells_in_raster(lattice.pile());
                    let census = lattice.census();
                    let in_pile = [cells[1], cells[2]];
                    assert_eq!(in_pile[..], census.static_, "{case}");
                    assert_eq!(cells[3], 100 * 2, "{case}");
                    let poured = [n1, n2].map(|n| lattice.steps() * u64::from(n));
                    for s in [SMALL, LARGE] {
                        let rolling: u64 = lattice.rolling_packets().map(|p| u64::from(p[s])).sum();
                        assert_eq!(
                            poured[s],
                            in_pile[s] + rolling + census.outflow[s],
                            "{case}, species {s}"
                        );
                    }
                    if boundary == Boundary::Wall {
                        assert_eq!(census.outflow, [0, 0], "{case}");
                    }
                    outflow_seen |= census.outflow != [0, 0];
                }
            }
        }
    }
    assert!(outflow_seen, "no grain reached the open edge");
}

#[test]
fn thin_flow_stratifies_or_segregates_with_the_roughness_order() {
    // examples/lattice-thin-stratified.toml and lattice-thin-segregated.toml: as Fig. 3, in thin flow.
    let thin = |s11, s22| {
        LatticeParams::new(LatticeSpec {
            regime: Regime::Thin,
            pour: vec![4, 4],
            slopes: vec![vec![s11, 7], vec![2, s22]],
            ..fig3a().to_spec()
        })
        .unwrap()
    };
    let (stratified, _) = run(thin(4, 5), FIG3_STOP);
    let (segregated, _) = run(thin(5, 4), FIG3_STOP);
    for column in [40, 80, 120] {
        let layered = species_changes_up(stratified.pile(), column);
        let plain = species_changes_up(segregated.pile(), column);
        assert!(
            layered >= 10,
            "column {column}: {layered} boundaries in thin stratification"
        );
        assert!(
            plain <= 1,
            "column {column}: {plain} boundaries in thin segregation"
        );
    }
}

/// The progress of a run to `max_height` follows its work: the fraction done that
/// [`Lattice::fraction_done`] estimates from the pile's shape stays close to the fraction of
/// the run's steps taken, in a silo the pile fills at once (L = 200) and in one whose toe
/// reaches the far wall half-way (L = 2000), where the height alone (`h1 / max_height`)
/// is far off, the grains needed growing as its square first.
#[test]
fn progress_follows_the_steps_not_the_height() {
    for (columns, max_height, within) in [(200, 900, 0.12), (400, 4000, 0.05), (2000, 4000, 0.05)] {
        let params = LatticeParams::new(LatticeSpec {
            columns,
            ..fig3a().to_spec()
        })
        .unwrap();
        let stop = LatticeStop::new(Some(max_height), None).unwrap();
        let mut lattice = Lattice::new(params.clone());
        lattice.run(&stop, &mut ());
        let total = lattice.steps() as f64;
        let mut lattice = Lattice::new(params);
        let (mut worst, mut worst_by_height) = (0.0f64, 0.0f64);
        while lattice.stop_reason(&stop).is_none() {
            lattice.step();
            let done = lattice.steps() as f64 / total;
            if lattice.steps().is_multiple_of(50) && done > 0.1 {
                worst = worst.max((lattice.fraction_done(&stop) - done).abs());
                let by_height = f64::from(lattice.pile().heights()[0]) / f64::from(max_height);
                worst_by_height = worst_by_height.max((by_height - done).abs());
            }
        }
        assert!(
            worst < within,
            "L = {columns}: off by {worst} (the height alone: {worst_by_height})"
        );
        assert!(
            worst_by_height > 2.0 * worst,
            "L = {columns}: {worst_by_height} vs {worst}"
        );
        assert_eq!(lattice.fraction_done(&stop), 1.0);
    }
}
