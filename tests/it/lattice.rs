//! The lattice model against MODEL.md section 1: the reference vector, the plain
//! implementation, conservation of grains, the format of the pile export, and the physics
//! of Fig. 3 (layers when s22 > s11, none when s22 < s11).

use proptest::prelude::*;
use strata_core::flow::{Boundary, Regime};
use strata_core::lattice::plain::PlainLattice;
use strata_core::lattice::{
    Cell, Lattice, LatticeParams, LatticeSpec, LatticeStop, Pile, StopReason, LARGE, SMALL,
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
fn reference_vector_of_model_md() {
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

#[test]
fn reference_vector_cell_for_cell_against_the_plain_rule() {
    let (lattice, _) = run(fig3a(), FIG3_STOP);
    let mut plain = PlainLattice::new(fig3a());
    plain.run(&FIG3_STOP);
    assert_eq!(plain.steps, 3694);
    assert_eq!(lattice.pile().to_raster(), plain.to_raster());
}

/// Changes of species up the middle column, substrate excluded.
fn species_changes_up(pile: &Pile, column: usize) -> usize {
    let grains: Vec<Cell> = pile
        .column_runs(column)
        .filter(|(cell, _)| matches!(cell, Cell::Small | Cell::Large))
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
    assert_eq!(surface(0..70, &[Cell::Small]), 70);
    assert_eq!(surface(90..200, &[Cell::Large, Cell::Substrate]), 110);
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
    assert!(array.data[..200]
        .iter()
        .all(|&c| c == Cell::Substrate as u8));
    // Column 1 is 900 high: its cell 899 is a grain, the row above it (if any) is empty.
    assert_ne!(array.data[899 * 200], Cell::Empty as u8);
    assert!(array.data.iter().all(|&c| c <= 3));
    let census = lattice.census();
    let count = |code: Cell| array.data.iter().filter(|&&c| c == code as u8).count() as u64;
    assert_eq!(count(Cell::Small), census.static_[SMALL]);
    assert_eq!(count(Cell::Large), census.static_[LARGE]);
    assert_eq!(count(Cell::Substrate), 200);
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
    let mut pile = Pile::new(2, 0);
    let big = (1 << 30) + 5;
    pile.push(0, Cell::Small, big);
    pile.push(0, Cell::Small, 3);
    pile.push(0, Cell::Large, 1);
    let runs: Vec<_> = pile.column_runs(0).collect();
    assert_eq!(
        runs.iter().map(|r| u64::from(r.1)).sum::<u64>(),
        big as u64 + 4
    );
    assert!(runs.len() >= 3);
    assert_eq!(pile.heights()[0], big + 4);
    assert_eq!(pile.top(0), Cell::Large);
    assert_eq!(pile.cell(0, big + 2), Cell::Small);
    assert_eq!(pile.cell(0, big + 3), Cell::Large);
    assert_eq!(pile.top(1), Cell::Empty);
    assert_eq!(pile.census()[Cell::Small as usize], big as u64 + 3);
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

/// Any lattice parameters, kept small so that the plain rule is quick.
fn any_params() -> impl Strategy<Value = LatticeParams> {
    (
        2usize..40,
        prop_oneof![Just(Regime::Thin), Just(Regime::Thick)],
        (0u32..7, 0u32..7),
        0u32..4,
        (0u32..9, 0u32..9, 0u32..9, 0u32..9),
        0u32..3,
        prop_oneof![Just(Boundary::Wall), Just(Boundary::Open)],
    )
        .prop_map(
            |(columns, regime, (n1, n2), epsilon, (s11, s12, s21, s22), substrate, boundary)| {
                LatticeParams::new(LatticeSpec {
                    columns,
                    regime,
                    n1,
                    n2,
                    epsilon,
                    s11,
                    s12,
                    s21,
                    s22,
                    substrate,
                    boundary,
                })
                .unwrap()
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// poured = static + rolling + outflow for each species after every step, and the fast
    /// lattice is the plain rule, cell for cell and grain for grain.
    #[test]
    fn grains_are_conserved_and_fast_equals_plain(params in any_params(), steps in 1u64..400) {
        let mut fast = Lattice::new(params.clone());
        let mut plain = PlainLattice::new(params.clone());
        for _ in 0..steps {
            fast.step();
            plain.step();
            let front = fast.rolling_packets().iter().rposition(|p| *p != [0, 0]);
            prop_assert_eq!(fast.front(), front);
            let c = fast.census();
            for s in [SMALL, LARGE] {
                prop_assert_eq!(c.poured[s], c.static_[s] + c.rolling[s] + c.outflow[s]);
            }
        }
        let c = fast.census();
        prop_assert_eq!(c.static_, plain.static_);
        prop_assert_eq!(c.outflow, plain.outflow);
        prop_assert_eq!(c.poured, plain.poured);
        for i in 0..params.columns {
            let p = plain.rolling(i);
            prop_assert_eq!(fast.rolling_packets()[i].map(u64::from), p);
        }
        prop_assert_eq!(fast.pile().to_raster(), plain.to_raster());
        let census = fast.pile().census();
        prop_assert_eq!(census[Cell::Small as usize], c.static_[SMALL]);
        prop_assert_eq!(census[Cell::Large as usize], c.static_[LARGE]);
    }
}

#[test]
fn thin_flow_stratifies_or_segregates_with_the_roughness_order() {
    // examples/thin-stratified.toml and thin-segregated.toml: as Fig. 3, in thin flow.
    let thin = |s11, s22| {
        LatticeParams::new(LatticeSpec {
            regime: Regime::Thin,
            n1: 4,
            n2: 4,
            s11,
            s22,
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
