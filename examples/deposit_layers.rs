//! Writes the deposit record of a continuum run (every layer's thickness and `phi1`, as
//! little-endian `f64` pairs, column after column, bottom first) to a file, for
//! `benches/deposit_record.py`, which measures how far the record compresses.
//!
//!     cargo run --release --example deposit_layers -- RUN_FILE OUT [--set KEY=VALUE ...]

use std::io::Write;
use std::path::Path;

use anyhow::{bail, Context, Result};
use strata_app::interrupt::Cancel;
use strata_app::progress::Progress;
use strata_app::run::{memory_budget, run_in_memory, Ended, Watch};
use strata_files::config::RunConfig;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [file, out, rest @ ..] = args.as_slice() else {
        bail!("usage: deposit_layers RUN_FILE OUT [--set KEY=VALUE ...]");
    };
    let overrides: Vec<String> = rest
        .iter()
        .filter(|a| a.as_str() != "--set")
        .cloned()
        .collect();
    let config = RunConfig::load(Path::new(file), &overrides)?;
    let watch = Watch {
        progress: Progress::hidden(),
        memory: memory_budget(),
        cancel: &Cancel::new(),
        command: &[],
        live: None,
    };
    let Ended::Continuum { continuum, .. } = run_in_memory(&config, file, watch)?.ended else {
        bail!("{file}: not a continuum run");
    };
    let deposit = continuum.deposit();
    let mut bytes = Vec::with_capacity(16 * deposit.layer_count());
    for i in 0..deposit.cells() {
        for layer in deposit.layers(i) {
            bytes.extend(layer.thickness.to_le_bytes());
            bytes.extend(layer.phi1.to_le_bytes());
        }
    }
    std::fs::File::create(out)
        .and_then(|mut f| f.write_all(&bytes))
        .with_context(|| format!("cannot write {out}"))?;
    println!(
        "{} layers on {} cells -> {out}",
        bytes.len() / 16,
        deposit.cells()
    );
    Ok(())
}
