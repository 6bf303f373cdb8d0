//! `strata validate`: the report is written whole, links only figures it wrote, counts its
//! checks right, covers every case of the issue, is the same byte for byte when rerun, and
//! is the one committed in docs/.

use std::path::Path;

use super::common::{strata, text};

fn validate(out: &Path) -> String {
    let output = strata(&["validate", "--out", out.to_str().unwrap()]);
    assert!(output.status.success(), "{}", text(&output.stderr));
    std::fs::read_to_string(out.join("validation.md")).unwrap()
}

#[test]
fn the_report_is_whole_consistent_and_reproducible() {
    let dir = std::env::temp_dir().join(format!("strata-test-{}-validate", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let report = validate(&dir);

    for title in [
        "Fig. 3 and 4",
        "Fig. 5",
        "Fig. 6",
        "Thin flow: the stratification-segregation transition",
        "Steady state of a segregating silo",
        "Fig. 7",
        "The kink",
        "Wavelength against the flux, thin and thick flow",
        "Lattice: wavelength against the flux",
    ] {
        assert!(report.contains(&format!("## {title}")), "no case {title}");
    }
    // Every figure it links is there, and nothing else is.
    let linked: Vec<&str> = report
        .match_indices("](validation/")
        .map(|(i, _)| {
            let rest = &report[i + 13..];
            &rest[..rest.find(')').unwrap()]
        })
        .collect();
    let mut written: Vec<String> = std::fs::read_dir(dir.join("validation"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    written.sort();
    let mut wanted: Vec<String> = linked.iter().map(|s| s.to_string()).collect();
    wanted.sort();
    assert_eq!(written, wanted);
    // The headline counts the rows of the tables.
    let rows = |word: &str| report.lines().filter(|l| l.ends_with(word)).count();
    let (passed, failed) = (rows("| pass |"), rows("| **FAIL** |"));
    assert!(
        report.contains(&format!("**{passed} of {} checks pass.**", passed + failed)),
        "{passed} pass, {failed} fail"
    );
    assert!(passed + failed >= 30);
    // No staging folder is left behind.
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 2, "{left:?}");

    // Rerun over the old one: the same report and figures.
    let figures = |d: &Path| -> Vec<(String, Vec<u8>)> {
        let mut all: Vec<_> = std::fs::read_dir(d.join("validation"))
            .unwrap()
            .map(|e| {
                let e = e.unwrap();
                (
                    e.file_name().to_string_lossy().into_owned(),
                    std::fs::read(e.path()).unwrap(),
                )
            })
            .collect();
        all.sort();
        all
    };
    let before = figures(&dir);
    assert_eq!(validate(&dir), report);
    assert!(before == figures(&dir), "the figures differ between runs");

    // The committed report is the one the code writes now.
    let committed =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/validation.md"))
            .unwrap();
    assert!(
        committed == report,
        "docs/validation.md is out of date: run `cargo run --release -- validate`"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
