//! Records the commit the binary is built from, and whether the source differed from it,
//! for the provenance of every `summary.json` (`STRATA_COMMIT`, `STRATA_MODIFIED`). Without
//! git or outside a repository (a source archive), the commit is "unknown".

use std::process::Command;

/// The repository's root, from this crate's folder (`crates/strata-app`).
const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .args(args)
        .current_dir(ROOT)
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let commit = git(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into());
    // Tracked files changed, or files git does not ignore added, in what is built.
    let modified = git(&[
        "status",
        "--porcelain",
        "--untracked-files=normal",
        "--",
        "Cargo.toml",
        "Cargo.lock",
        "src",
        "crates",
    ])
    .map_or("unknown".into(), |status| (!status.is_empty()).to_string());
    println!("cargo:rustc-env=STRATA_COMMIT={commit}");
    println!("cargo:rustc-env=STRATA_MODIFIED={modified}");
    // Built again when the commit moves or the sources change.
    if let Some(git_dir) = git(&["rev-parse", "--absolute-git-dir"]) {
        for path in ["HEAD", "index", "refs"] {
            println!("cargo:rerun-if-changed={git_dir}/{path}");
        }
    }
    for path in ["Cargo.toml", "Cargo.lock", "src", "crates"] {
        println!("cargo:rerun-if-changed={ROOT}/{path}");
    }
}
