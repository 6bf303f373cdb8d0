//! The example sweeps of examples/sweeps run, and what they show kept in docs/sweeps.md.

use std::path::Path;

use super::sweep::{path, root, scratch, sweep_ok};

/// The rows of a `sweep.csv`, each a map from column to field.
fn table(folder: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let text = std::fs::read_to_string(folder.join("sweep.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|line| {
            header
                .iter()
                .cloned()
                .zip(line.split(',').map(String::from))
                .collect()
        })
        .collect()
}

/// A number of a row (`None` where the field is empty).
fn number(row: &std::collections::HashMap<String, String>, column: &str) -> Option<f64> {
    row[column].parse().ok()
}

/// `values` grouped by their text, in first-seen order, the first place named by `name`:
/// "-0.05 at g = 0, -0.15 at 0.01 and 0.02, and -0.2 at 0.05".
fn grouped(values: &[(String, f64)], name: &str) -> String {
    let mut groups: Vec<(String, Vec<f64>)> = Vec::new();
    for (value, at) in values {
        match groups.iter_mut().find(|(v, _)| v == value) {
            Some((_, ats)) => ats.push(*at),
            None => groups.push((value.clone(), vec![*at])),
        }
    }
    let and = |ats: &[f64]| listed(&ats.iter().map(f64::to_string).collect::<Vec<_>>());
    let parts: Vec<String> = groups
        .iter()
        .enumerate()
        .map(|(k, (value, ats))| {
            let name = if k == 0 { name } else { "" };
            format!("{value} at {name}{}", and(ats))
        })
        .collect();
    match &parts[..] {
        [one] => one.clone(),
        [init @ .., last] => format!("{}, and {last}", init.join(", ")),
        [] => String::new(),
    }
}

/// "a", "a and b", "a, b and c".
fn listed(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} and {last}", init.join(", ")),
    }
}

/// A bullet of markdown, `- ` and `text`, wrapped at 92 columns as the docs are.
fn bullet(text: &str) -> String {
    let mut out = String::from("-");
    let mut width = 1;
    for word in text.split_whitespace() {
        if width + 1 + word.len() > 92 {
            out += "\n ";
            width = 1;
        }
        out += " ";
        out += word;
        width += 1 + word.len();
    }
    out + "\n"
}

/// What the example sweeps show, written from their `sweep.csv`s: the section of
/// docs/sweeps.md between its markers. The words that are not numbers are claims, and are
/// checked here.
fn what_the_examples_show(dir: &Path) -> String {
    let run = |name: &str| {
        let out = dir.join(name);
        sweep_ok(&[
            &path(&root().join(format!("examples/sweeps/{name}.toml"))),
            "--out",
            &path(&out),
        ]);
        table(&out)
    };
    let mut text = String::new();

    // The lattice phase diagram: stratified exactly where s22 > s11, with a climbing kink.
    let phase = run("lattice-phase");
    let at = |r: &std::collections::HashMap<String, String>| {
        (
            number(r, "lattice.s11").unwrap(),
            number(r, "lattice.s22").unwrap(),
        )
    };
    for r in &phase {
        let (s11, s22) = at(r);
        let expected = if s22 > s11 {
            "stratified"
        } else {
            "segregated"
        };
        assert_eq!(
            r["verdict"], expected,
            "lattice-phase at s11 = {s11}, s22 = {s22}"
        );
        assert_eq!(number(r, "kink_speed").is_some(), s22 > s11);
    }
    let mut climbs: Vec<(f64, (f64, f64))> = phase
        .iter()
        .filter_map(|r| Some((number(r, "kink_speed")?, at(r))))
        .collect();
    climbs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (slow, fast) = (climbs[0], climbs[climbs.len() - 1]);
    text += &bullet(&format!(
        "**Lattice phase diagram.** Stratified exactly where `s22 > s11` (the large grains \
         the rougher ones, Fig. 3a), segregated on and below the diagonal (Fig. 3b), as \
         section II of the paper finds; a kink climbs exactly where the pile is stratified, \
         at {:.3} (s11 = {}, s22 = {}) to {:.3} (s11 = {}, s22 = {}) columns per step.",
        slow.0, slow.1 .0, slow.1 .1, fast.0, fast.1 .0, fast.1 .1
    ));

    // The continuum thin flow: segregated below delta_c, layered above, with a kink.
    let thin = run("continuum-thin-phase");
    let mut gs: Vec<f64> = thin.iter().map(|r| number(r, "g").unwrap()).collect();
    gs.sort_by(f64::total_cmp);
    gs.dedup();
    let mut first_layered = Vec::new();
    let mut first_stratified = Vec::new();
    let mut exceptions = Vec::new();
    for &g in &gs {
        let mut points: Vec<(f64, &str, bool)> = thin
            .iter()
            .filter(|r| number(r, "g") == Some(g))
            .map(|r| {
                let layered = matches!(r["verdict"].as_str(), "banded" | "stratified");
                assert!(layered || r["verdict"] == "segregated", "{r:?}");
                assert_eq!(number(r, "kink_speed").is_some(), layered, "{r:?}");
                (number(r, "delta").unwrap(), r["verdict"].as_str(), layered)
            })
            .collect();
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        let k = points.iter().position(|p| p.2).unwrap();
        assert!(points[k..].iter().all(|p| p.2), "g = {g}: {points:?}");
        first_layered.push((points[k].0.to_string(), g));
        // At a rate where no point of the scan is stratified, the layers stay banded.
        let Some(s) = points.iter().position(|p| p.1 == "stratified") else {
            first_stratified.push(("none of the scan (banded only)".to_string(), g));
            continue;
        };
        first_stratified.push((points[s].0.to_string(), g));
        for p in points[s..].iter().filter(|p| p.1 != "stratified") {
            exceptions.push(format!("g = {g}, delta = {}, which is {}", p.0, p.1));
        }
    }
    // delta_c below 0 with cross-amplification, and further from 0 the larger the rate.
    let deltas: Vec<f64> = first_layered.iter().map(|d| d.0.parse().unwrap()).collect();
    assert!(deltas[1..].iter().all(|&d| d < 0.0) && deltas.windows(2).all(|w| w[1] <= w[0]));
    let at_zero = if deltas[0] == 0.0 {
        "this grid finds it there".to_string()
    } else {
        format!("this grid at {}", deltas[0])
    };
    let but = if exceptions.is_empty() {
        String::new()
    } else {
        format!(
            " (every point above it stratified but {})",
            exceptions.join(", ")
        )
    };
    text += &bullet(&format!(
        "**Continuum thin flow.** Segregated below a threshold `delta_c`, layered above \
         it: the first layered delta (steps of 0.05) is {}, so `delta_c < 0` with \
         cross-amplification and moving away from 0 as the rate grows, as the paper says \
         (section IV.C); without it the paper puts the threshold at delta = 0, {at_zero}. \
         Just above `delta_c` the layers lie in a band of the middle of the slope only \
         (`banded`, as in Fig. 6b, docs/analysis.md); the band covers at least half the \
         pile (`stratified`) from a delta on that is {}{but}. The kink climbs at every \
         layered point and at no segregated one; no point is mixed.",
        grouped(&first_layered, "g = "),
        grouped(&first_stratified, "g = ")
    ));

    // The lattice wavelength, linear in the flux, and the kink's speed.
    let wavelength = run("lattice-wavelength");
    let points: Vec<(f64, f64)> = wavelength
        .iter()
        .map(|r| (number(r, "N").unwrap(), number(r, "wavelength").unwrap()))
        .collect();
    let line = strata_core::analysis::fit_line(&points).unwrap();
    let speeds: Vec<f64> = wavelength
        .iter()
        .map(|r| number(r, "kink_speed").unwrap())
        .collect();
    let (low, high) = speeds
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &s| (a.min(s), b.max(s)));
    assert!(high < 1.1 * low, "kink speeds {speeds:?}");
    text += &bullet(&format!(
        "**Lattice wavelength.** `wavelength = {:.3} N + {:.3}`, R^2 = {:.4} (the fit of \
         `wavelength-vs-N.svg`; docs/analysis.md fits the same runs); the kink climbs at \
         about {:.2} columns per step whatever the flux ({low:.3} to {high:.3} for N = 3 to \
         20).",
        line.slope,
        line.intercept,
        line.r2,
        (low + high) / 2.0
    ));

    // Noise: stratified up to a slope noise that falls as the flux grows.
    let noise = run("lattice-noise");
    let mut ns: Vec<f64> = noise.iter().map(|r| number(r, "N").unwrap()).collect();
    ns.sort_by(f64::total_cmp);
    ns.dedup();
    let mut outlived = Vec::new();
    for &n in &ns {
        let mut points: Vec<(f64, bool)> = noise
            .iter()
            .filter(|r| number(r, "N") == Some(n))
            .map(|r| {
                assert!(matches!(r["verdict"].as_str(), "stratified" | "segregated"));
                (
                    number(r, "lattice.slope_noise").unwrap(),
                    r["verdict"] == "stratified",
                )
            })
            .collect();
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        let k = points.iter().position(|p| !p.1).unwrap_or(points.len());
        assert!(
            k > 0 && points[k..].iter().all(|p| !p.1),
            "N = {n}: {points:?}"
        );
        outlived.push((points[k - 1].0, n));
    }
    assert!(outlived.windows(2).all(|w| w[1].0 < w[0].0), "{outlived:?}");
    let stratified = noise
        .iter()
        .filter(|r| r["verdict"] == "stratified")
        .count();
    let list: Vec<String> = outlived
        .iter()
        .map(|(q, n)| format!("{q} at N = {n}"))
        .collect();
    text += &bullet(&format!(
        "**Noise.** A random stream of rough grains stays stratified up to `slope_noise` \
         {}, and segregates beyond: the more grains a step pours, the less noise the \
         layers outlive ({stratified} of the {} points stratified; docs/validation.md, \
         \"Noisy pouring\").",
        listed(&list),
        noise.len()
    ));
    text
}

/// The numbers docs/sweeps.md quotes from the example sweeps are those the sweeps give:
/// the section between its markers is written by [`what_the_examples_show`]
/// (`STRATA_UPDATE_DOCS=1` rewrites it). About 13 s of one core, most of it the continuum
/// sweep's 90 points.
#[test]
fn the_example_sweeps_show_what_docs_sweeps_md_says() {
    let dir = scratch("examples");
    let fresh = what_the_examples_show(&dir);
    super::common::keep_section(
        "docs/sweeps.md",
        "what the examples show",
        &fresh,
        "cargo test --release --test it example_sweeps",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
