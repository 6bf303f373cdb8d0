//! The measurements of the analysis against the physics the paper states: Fig. 3a is
//! stratified and Fig. 3b segregated; the lattice turns from segregation to stratification
//! as s22 - s11 turns positive; the layer-pair thickness is linear in the flux. And
//! `strata analyze` of saved piles: piles that do not exist, its short form, lone deposits.

use std::path::PathBuf;

use serde_json::Value;
use strata_core::analysis::{self, Verdict};
use strata_core::lattice::{Lattice, LatticeParams, LatticeSpec, LatticeStop};
use strata_files::config::{ModelConfig, RunConfig};
use strata_files::npy::{self, Dtype};

use super::common::{fig3a, fig3b, scratch, strata, text};

fn lattice(params: LatticeParams, max_height: u32) -> analysis::Analysis {
    let mut model = Lattice::new(params);
    let stop = LatticeStop::new(Some(max_height), None).unwrap();
    model.run(&stop, &mut ());
    analysis::of_pile(model.pile())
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
    assert!(r2 >= 0.99, "R^2 = {r2} for {points:?}");
    assert!(sxy / sxx > 0.0);
    let says = format!(
        "`lambda = {slope:.2} N + {:.1}`, R^2 = {r2:.4}",
        my - slope * mx
    );
    assert!(
        super::common::doc_says("docs/analysis.md", &says),
        "docs/analysis.md should say {says}"
    );
}

fn continuum(example: &str, cells: usize) -> analysis::Analysis {
    continuum_set(example, &[format!("continuum.cells={cells}")])
}

/// The analysis of a continuum example run with `--set` overrides.
fn continuum_set(example: &str, overrides: &[String]) -> analysis::Analysis {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(example);
    let config = RunConfig::load(&path, overrides).unwrap();
    let ModelConfig::Continuum { params, stop } = config.into_model() else {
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

    // The bands the README gives, on the examples' 400 cells; without cross-amplification
    // Fig. 6b segregates.
    let fig6b = continuum("examples/fig6b.toml", 400);
    for (a, figure) in [(&fine, "Fig. 6a"), (&fig6b, "Fig. 6b")] {
        let band = a.profile.layered_band.unwrap();
        let says = format!("({} to {} of `L`)", band.from, band.to);
        assert!(
            super::common::doc_says("README.md", &says),
            "README.md should give {figure}'s band as {says}"
        );
    }
    let plain = ["continuum.g12=0", "continuum.g21=0"].map(String::from);
    let plain = continuum_set("examples/fig6b.toml", &plain);
    assert_eq!(plain.verdict, Verdict::Segregated, "{plain:?}");
}

#[test]
fn a_segregated_thin_flow_silo_is_not_read_as_layers() {
    // The steady state of eq. (36, steady-up)/down lays films whose phi1 wobbles by about 0.1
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
        let measured = analysis::of_pile(model.pile()).layering.wavelength;
        let off = (kink.predicted_wavelength - measured).abs() / measured;
        assert!(
            off < 0.1,
            "N = {n}: predicted {} measured {measured}",
            kink.predicted_wavelength
        );
    }
}

/// Three species: examples/ternary.toml lays triplets small, medium, large from the bottom
/// (the validation report checks the same run against eq. (48, conser); a short run of it, with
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

/// A `.npy` file of `dtype` (`|u1` or `<f4`) and `shape` holding `data`, in `dir`.
fn npy_file(
    dir: &std::path::Path,
    name: &str,
    dtype: Dtype,
    shape: [usize; 2],
    data: &[u8],
) -> PathBuf {
    let path = dir.join(name);
    let mut bytes = npy::header(dtype, &shape);
    bytes.extend_from_slice(data);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// Piles that do not exist (no cell, no grain, no deposit, codes no cell has) are refused
/// with what is wrong, by the core (an error type the Python module can map) and by
/// `strata analyze`, which exits 1 without a verdict; they used to read "mixed".
#[test]
fn piles_that_do_not_exist_are_refused_not_read_as_mixed() {
    use analysis::RasterError;
    let pile = |rows, columns, cells: &[u8], species| {
        analysis::pile_of_raster(rows, columns, cells, species).map(|_| ())
    };
    assert_eq!(pile(0, 0, &[], None), Err(RasterError::NoGrains));
    assert_eq!(pile(4, 3, &[0; 12], None), Err(RasterError::NoGrains));
    // Substrate alone holds no grain either.
    assert_eq!(pile(1, 3, &[3; 3], Some(2)), Err(RasterError::NoGrains));
    let codes = pile(1, 3, &[7, 9, 8], Some(2)).unwrap_err();
    assert_eq!(
        codes.to_string(),
        "codes 7..9 lie outside the 2 species (0 empty, 1..K species, K+1 substrate)"
    );
    // Alone, a raster has as many species as its largest code says, up to 9.
    assert_eq!(pile(1, 3, &[7, 9, 8], None), Ok(()));
    let alone = pile(1, 2, &[1, 200], None).unwrap_err();
    assert_eq!(
        alone.to_string(),
        "code 200 lies outside the 9 species a pile may hold (0 empty, 1..K species, K+1 \
         substrate)"
    );
    // Grains above an empty bottom row: each column is read up to its first empty cell.
    let floating = pile(2, 2, &[0, 0, 1, 2], None).unwrap_err();
    assert!(floating.to_string().contains("upside down"), "{floating}");

    let deposit = |rows, cells, phi1: &[f32]| {
        analysis::deposit_of_raster(rows, cells, phi1, 1.0, 0.01).map(|_| ())
    };
    let none = deposit(2, 2, &[f32::NAN; 4]).unwrap_err();
    assert_eq!(none.to_string(), "the deposit holds no finite value");
    assert_eq!(deposit(0, 0, &[]), Err(RasterError::NoDeposit));
    assert!(matches!(
        deposit(2, 1, &[f32::NAN, 0.5]),
        Err(RasterError::Floating { .. })
    ));
    assert_eq!(deposit(2, 1, &[0.5, f32::NAN]), Ok(()));

    // The command line: the message, exit status 1, no panic; the library's error is the
    // core's type, for the Python module to map.
    let dir = scratch("no-pile");
    let nan: Vec<u8> = [f32::NAN; 6].iter().flat_map(|x| x.to_le_bytes()).collect();
    let cases = [
        (
            npy_file(&dir, "empty.npy", Dtype::U8, [0, 0], &[]),
            "empty.npy: the pile is empty: no grains",
        ),
        (
            npy_file(&dir, "zeros.npy", Dtype::U8, [2, 3], &[0; 6]),
            "zeros.npy: the pile is empty: no grains",
        ),
        (
            npy_file(&dir, "nan.npy", Dtype::F32, [2, 3], &nan),
            "nan.npy: the deposit holds no finite value",
        ),
        (
            npy_file(&dir, "codes.npy", Dtype::U8, [1, 3], &[20, 30, 40]),
            "codes 20..40 lie outside the 9 species a pile may hold",
        ),
    ];
    for (path, message) in &cases {
        let result = strata(&["analyze", path.to_str().unwrap()]);
        let stderr = text(&result.stderr);
        assert_eq!(result.status.code(), Some(1), "{stderr}");
        assert!(
            stderr.starts_with("strata: error: ") && stderr.contains(message),
            "expected {message:?} in {stderr}"
        );
        assert!(result.stdout.is_empty() && !stderr.contains("panicked"));
        let error = strata_app::analyze::analyze(path).unwrap_err();
        assert!(error.downcast_ref::<RasterError>().is_some(), "{error:#}");
    }
    let array = npy::Array {
        dtype: Dtype::U8,
        shape: vec![0, 0],
        data: Vec::new(),
    };
    let error = strata_app::analyze::analyze_array(&array).unwrap_err();
    assert_eq!(
        error.downcast_ref::<RasterError>(),
        Some(&RasterError::NoGrains)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Runs `examples/NAME.toml` without pictures into `dir/NAME`, with `--set` overrides.
fn run_example(dir: &std::path::Path, name: &str, set: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let config = format!("examples/{name}.toml");
    let mut args = vec!["run", &config, "--out", out.to_str().unwrap()];
    args.extend(["--set", "output.pictures=false"]);
    for s in set {
        args.extend(["--set", s]);
    }
    let result = strata(&args);
    assert!(result.status.success(), "{}", text(&result.stderr));
    out
}

/// `strata analyze` in short for a reader: the verdict, the wavelength, the layers, the
/// kink speed and the band, each on its line, with units; to a pipe, and with `--json`,
/// the JSON as before.
#[test]
fn analyze_reads_in_short_for_a_reader_and_as_json_for_scripts() {
    let dir = scratch("analyze-short");
    let run = run_example(&dir, "fig3a", &[]);
    let short = strata_app::analyze::report(&run, None).unwrap().human();
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    let lines: Vec<&str> = short.lines().collect();
    assert_eq!(lines.len(), 6, "{short}");
    assert!(
        lines[0].ends_with(&format!(
            "summary.json (the run's own analysis): {} (lattice)",
            summary["verdict"].as_str().unwrap()
        )),
        "{short}"
    );
    let wavelength = summary["wavelength"].as_f64().unwrap();
    assert_eq!(
        lines[1],
        format!("  wavelength   {wavelength:.2} grains, vertically"),
        "{short}"
    );
    let pairs = summary["layer_pairs"].as_f64().unwrap();
    assert_eq!(
        lines[2],
        format!("  layers       {pairs:.3} layer pairs per vertical")
    );
    let speed = summary["kink_speed"].as_f64().unwrap();
    assert_eq!(
        lines[3],
        format!("  kink speed   {speed:.4} columns a step")
    );
    let band = &summary["analysis"]["layered_band"];
    assert_eq!(
        lines[4],
        format!(
            "  band         layered from {} to {} of L",
            band["from"].as_f64().unwrap(),
            band["to"].as_f64().unwrap()
        )
    );

    // A pipe gets the JSON, as it always did, and so does --json.
    for args in [vec!["analyze"], vec!["analyze", "--json"]] {
        let result = strata(&[&args[..], &[run.to_str().unwrap()]].concat());
        assert!(result.status.success(), "{}", text(&result.stderr));
        let json: Value = serde_json::from_slice(&result.stdout).unwrap();
        assert_eq!(json["verdict"], summary["verdict"]);
        assert_eq!(json["analysis"], summary["analysis"]);
    }

    // A segregated pile: no wavelength, no band; a pile alone: no kink measured.
    let run = run_example(&dir, "fig3b", &[]);
    let alone = dir.join("alone");
    std::fs::create_dir(&alone).unwrap();
    std::fs::copy(run.join("pile.npy"), alone.join("pile.npy")).unwrap();
    let short = strata_app::analyze::report(&alone.join("pile.npy"), None)
        .unwrap()
        .human();
    assert!(short.contains(": segregated (lattice)\n"), "{short}");
    assert!(
        short.contains("  wavelength   none (no complete layer pairs)\n"),
        "{short}"
    );
    assert!(short.contains("  kink speed   not measured"), "{short}");
    assert!(short.contains("  band         none\n"), "{short}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A lone copy of a deposit.npy, given its run's cells (`--dx`, `--dz`) and inflow
/// (`--inflow`), reads as the deposit.npy in its run folder reads; without them it is
/// measured in cells and rows, and says so.
#[test]
fn a_lone_deposit_given_its_cells_reads_as_in_its_run_folder() {
    let dir = scratch("lone-deposit");
    let run = run_example(&dir, "fig6a", &[]);
    let alone = dir.join("alone");
    std::fs::create_dir(&alone).unwrap();
    std::fs::copy(run.join("deposit.npy"), alone.join("deposit.npy")).unwrap();
    let analyze = |args: &[&str]| -> Value {
        let result = strata(&[&["analyze"], args].concat());
        assert!(result.status.success(), "{}", text(&result.stderr));
        serde_json::from_slice(&result.stdout).unwrap()
    };
    let deposit = alone.join("deposit.npy");
    let deposit = deposit.to_str().unwrap();
    let in_folder = analyze(&[run.join("deposit.npy").to_str().unwrap()]);
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
    let config: toml::Table = toml::from_str(&config).unwrap();
    let c = &config["continuum"];
    let dx = c["length"].as_float().unwrap() / c["cells"].as_integer().unwrap() as f64;
    let dz = c["deposit_dz"].as_float().unwrap();
    let inflow = c["R1_0"].as_float().unwrap() + c["R2_0"].as_float().unwrap();
    let (dx, dz, inflow) = (dx.to_string(), dz.to_string(), inflow.to_string());
    let given = analyze(&["--dx", &dx, "--dz", &dz, "--inflow", &inflow, deposit]);
    assert_eq!(given["resolution"]["source"], "--dx and --dz");
    assert_eq!(given["resolution"]["dx"], in_folder["resolution"]["dx"]);
    for key in ["verdict", "wavelength", "layer_pairs"] {
        assert_eq!(given[key], in_folder[key], "{key}");
    }
    let pile = |report: &Value| {
        let mut analysis = report["analysis"].clone();
        analysis.as_object_mut().unwrap().remove("kink");
        analysis
    };
    assert_eq!(pile(&given), pile(&in_folder));

    let assumed = analyze(&[deposit]);
    assert!(assumed["resolution"]["source"]
        .as_str()
        .unwrap()
        .starts_with("assumed"));
    let cells_only = analyze(&["--dx", &dx, "--dz", &dz, deposit]);
    // The numbers docs/analysis.md quotes.
    let read = |r: &Value| {
        (
            r["wavelength"].as_f64().unwrap(),
            r["layer_pairs"].as_f64().unwrap(),
        )
    };
    let (assumed, cells_only, given) = (read(&assumed), read(&cells_only), read(&given));
    let says = format!(
        "Fig. 6a's deposit alone reads a wavelength of {:.1} (rows) and {:.2} pairs; at its \
         cells (`--dx {dx} --dz {dz}`) {:.2} and {:.2}, its thin layers still counted; with \
         its inflow too (`--inflow {inflow}`) {:.2} and {:.2}, the numbers of",
        assumed.0, assumed.1, cells_only.0, cells_only.1, given.0, given.1
    );
    assert!(
        super::common::doc_says("docs/analysis.md", &says),
        "docs/analysis.md should say: {says}"
    );

    // Beside a summary, a lattice pile, a length that is none: refused.
    for (args, message) in [
        (
            vec!["--dx", "1", "--dz", "1", run.to_str().unwrap()],
            "the run's summary.json gives its cells",
        ),
        (vec!["--dx", "0", "--dz", "1", deposit], "positive lengths"),
        (vec!["--dx", "1", deposit], "--dz"),
    ] {
        let result = strata(&[&["analyze"], &args[..]].concat());
        let stderr = text(&result.stderr);
        assert_ne!(result.status.code(), Some(0), "{stderr}");
        assert!(stderr.contains(message), "{message:?}: {stderr}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
