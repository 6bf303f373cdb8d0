//! `strata validate`: the report is written whole, links only figures it wrote, counts its
//! checks right and covers every case; its numbers are those of the report committed in
//! docs/ (to the digits it prints, so that another platform's last digit does not fail it);
//! and a rerun of some of its cases gives the same bytes.

use std::path::Path;

use super::common::{scratch, strata, text};

fn validate(out: &Path, only: &[&str]) -> String {
    let mut args = vec!["validate", "--out", out.to_str().unwrap()];
    let only = only.join(",");
    if !only.is_empty() {
        args.extend(["--only", &only]);
    }
    let output = strata(&args);
    assert!(output.status.success(), "{}", text(&output.stderr));
    std::fs::read_to_string(out.join("validation.md")).unwrap()
}

/// The rows of the check tables: `(check, measured, expected, result)`.
fn checks(report: &str) -> Vec<[String; 4]> {
    report
        .lines()
        .filter(|l| l.ends_with("| pass |") || l.ends_with("| **FAIL** |"))
        .map(|l| {
            let cells: Vec<String> = l
                .trim_matches('|')
                .split(" | ")
                .map(|c| c.trim().to_string())
                .collect();
            assert_eq!(cells.len(), 4, "{l}");
            [
                cells[0].clone(),
                cells[1].clone(),
                cells[2].clone(),
                cells[3].clone(),
            ]
        })
        .collect()
}

/// The numbers of a text, each with a unit of the last digit it is printed with, and the
/// text without them (the words between the numbers).
fn numbers(cell: &str) -> (Vec<(f64, f64)>, String) {
    let mut found = Vec::new();
    let mut words = String::new();
    let mut chars = cell.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        let starts_number = c.is_ascii_digit()
            || (c == '-' && chars.peek().is_some_and(|(_, d)| d.is_ascii_digit()));
        if !starts_number {
            words.push(c);
            continue;
        }
        let mut end = i + c.len_utf8();
        let mut exponent = false;
        while let Some(&(j, d)) = chars.peek() {
            let sign = exponent && (d == '-' || d == '+');
            if d.is_ascii_digit() || d == '.' || d == 'e' || sign {
                exponent = d == 'e';
                end = j + d.len_utf8();
                chars.next();
            } else {
                break;
            }
        }
        let literal = cell[i..end].trim_end_matches('.');
        let (mantissa, exponent) = literal.split_once('e').unwrap_or((literal, "0"));
        let decimals = mantissa.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
        let unit = 10f64.powi(exponent.parse::<i32>().unwrap_or(0) - decimals);
        found.push((literal.parse().unwrap_or(f64::NAN), unit));
        words.push('#');
    }
    (found, words)
}

#[test]
fn the_report_is_whole_and_its_numbers_are_the_committed_ones() {
    let dir = scratch("validate");
    let report = validate(&dir, &[]);

    for title in [
        "Fig. 3 and 4",
        "Fig. 5",
        "Fig. 6",
        "Thin flow: the stratification-segregation transition",
        "Thick flow: the stratification-segregation transition",
        "Steady state of a segregating silo",
        "Fig. 7",
        "The kink",
        "Wavelength against the flux, thin and thick flow",
        "Lattice: wavelength against the flux",
    ] {
        assert!(report.contains(&format!("## {title}")), "no case {title}");
    }
    // Every figure it links is there, and nothing else is.
    let linked = |report: &str| -> Vec<String> {
        let mut all: Vec<String> = report
            .match_indices("](validation/")
            .map(|(i, _)| {
                let rest = &report[i + 13..];
                rest[..rest.find(')').unwrap()].to_string()
            })
            .collect();
        all.sort();
        all
    };
    let mut written: Vec<String> = std::fs::read_dir(dir.join("validation"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    written.sort();
    assert_eq!(written, linked(&report));
    // The headline counts the rows of the tables.
    let rows = checks(&report);
    let passed = rows.iter().filter(|r| r[3] == "pass").count();
    assert!(
        report.contains(&format!("**{passed} of {} checks pass.**", rows.len())),
        "{passed} pass of {}",
        rows.len()
    );
    assert!(rows.len() >= 30);
    // No staging folder is left behind.
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 2, "{left:?}");

    // The committed report: the same checks, results and words, and every number within a
    // unit of the last digit it is printed with.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let committed = std::fs::read_to_string(root.join("docs/validation.md")).unwrap();
    let stale =
        "docs/validation.md is out of date: run `cargo run --release -- validate --out docs`";
    let old = checks(&committed);
    assert_eq!(old.len(), rows.len(), "{stale}");
    for (new, old) in rows.iter().zip(&old) {
        assert_eq!(
            (&new[0], &new[2], &new[3]),
            (&old[0], &old[2], &old[3]),
            "{stale}"
        );
        let (new_numbers, new_words) = numbers(&new[1]);
        let (old_numbers, old_words) = numbers(&old[1]);
        assert_eq!(new_words, old_words, "{}: {stale}", new[0]);
        for ((a, _), (b, unit)) in new_numbers.iter().zip(&old_numbers) {
            assert!(
                (a - b).abs() <= 1.01 * unit + 1e-9 * b.abs(),
                "{}: {a} against {b} committed: {stale}",
                new[0]
            );
        }
    }
    assert_eq!(linked(&committed), linked(&report), "{stale}");

    // A rerun of two cases in the same folder: the same bytes for their checks and
    // figures. (The whole report's reproducibility is the comparison above.)
    let figures = |names: &[&str]| -> Vec<Vec<u8>> {
        names
            .iter()
            .map(|n| std::fs::read(dir.join("validation").join(n)).unwrap())
            .collect()
    };
    let kept = ["fig3a.png", "fig4-2.png", "lattice-wavelength.svg"];
    let before = figures(&kept);
    let again = validate(&dir, &["fig3", "lattice-wavelength"]);
    let again_rows = checks(&again);
    assert_eq!(again_rows.len(), 5);
    for row in &again_rows {
        assert!(rows.contains(row), "{row:?} differs on the rerun");
    }
    assert!(before == figures(&kept), "the figures differ between runs");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn numbers_are_read_with_their_digits() {
    let (found, words) = numbers("v_up = 0.260 per step, 2 climbs within -3% of it, 1.5e-14");
    let units: Vec<f64> = found.iter().map(|f| f.1).collect();
    let values: Vec<f64> = found.iter().map(|f| f.0).collect();
    assert_eq!(values, [0.26, 2.0, -3.0, 1.5e-14]);
    for (unit, want) in units.iter().zip([1e-3, 1.0, 1.0, 1e-15]) {
        assert!((unit / want - 1.0).abs() < 1e-9, "{units:?}");
    }
    assert_eq!(words, "v_up = # per step, # climbs within #% of it, #");
}
