//! The bodies of the fuzz targets of `fuzz/` (docs/reliability.md, "Fuzzing"): each takes
//! any bytes and must neither panic nor allocate beyond its input's size. The regression
//! tests run them on every input the fuzzer found (`tests/inputs/fuzzed/`), with the
//! stable toolchain.

use std::path::Path;

use strata_core::analysis::{self, KinkRecord, StepFronts};
use strata_core::continuum::{Continuum, Deposit};
use strata_core::lattice::{Lattice, Pile};
use strata_core::model::Model;

use crate::checkpoint::{self, SavedRun, FORMAT, MAGIC};
use crate::config::{ModelConfig, RunConfig};
use crate::npy::{self, Dtype};
use crate::summary::Summary;
use crate::sweep::Sweep;
use crate::table::Table;

/// Any bytes as a run file, its first line as a `--set` override: validated or refused with
/// an error; a valid one writes itself back and reads back the same.
pub fn run_file(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (first, rest) = text.split_once('\n').unwrap_or((text, ""));
    let _ = RunConfig::parse("fuzz.toml", text, &[]);
    if let Ok(config) = RunConfig::parse("fuzz.toml", rest, &[first.to_string()]) {
        // A valid run writes itself back, and reads back the same.
        let again = RunConfig::parse("resolved.toml", &config.to_toml_string(), &[])
            .expect("a resolved configuration reads back");
        assert_eq!(again.resolved(), config.resolved());
        let _ = config.memory_need();
    }
}

/// Any bytes as a sweep file: expanded and validated, or refused; a valid one reads back from
/// its resolved form as the same sweep.
pub fn sweep_file(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // A base run named by path is looked for in a folder that does not exist.
    let folder = Path::new("/nonexistent-strata-fuzz");
    if let Ok(sweep) = Sweep::parse("fuzz.toml", text, folder) {
        let _ = sweep.check_memory(1 << 30);
        // Its resolved form reads back as the same sweep.
        let again = Sweep::parse("resolved.toml", &sweep.to_toml_string(), folder)
            .expect("a resolved sweep reads back");
        assert_eq!(sweep.difference(&again), None);
    }
}

/// Any bytes as the `.npy` file `strata analyze` reads: a pile (`u1`) or a deposit (`<f4`),
/// analysed as the command does, or refused.
pub fn analyze_npy(data: &[u8]) {
    let Ok(array) = npy::read(&mut &data[..]) else {
        return;
    };
    let [rows, columns] = array.shape[..] else {
        return;
    };
    match array.dtype {
        Dtype::U8 => {
            let species = Pile::species_in(&array.data);
            let pile = Pile::from_raster(rows, columns, &array.data, species);
            let _ = analysis::lattice_findings(&pile, None, 20.0);
        }
        Dtype::F32 => {
            let deposit = Deposit::from_raster(rows, columns, &array.to_f32(), 0.1, 0.01);
            let h: Vec<f64> = (0..columns).map(|i| deposit.thickness(i)).collect();
            let _ = analysis::continuum_findings(&deposit, &h, 0.25, 1.0, 1.0, None);
        }
    }
}

/// Any bytes as a checkpoint, read as `strata resume` reads one: refused with an error, or
/// decoded. The bytes are tried as a whole file, and sealed as the middle of one (the magic
/// and format before them, their checksum after), so that the fuzzer reaches the header,
/// the state and the files behind the checksum. A decoded checkpoint's configuration is
/// validated, and its state decoded as either model's and checked against itself.
pub fn checkpoint(data: &[u8]) {
    let path = Path::new("fuzz/checkpoint.strata");
    let _ = checkpoint::decode(data, path);
    let Ok(saved) = checkpoint::decode(&seal(data), path) else {
        return;
    };
    let _ = RunConfig::parse("the checkpoint's configuration", &saved.header.config, &[]);
    if let Ok(run) = saved.state::<SavedRun<Continuum>>() {
        let _ = run.model.check();
        let _ = run.model.check_record(&run.record);
    }
    if let Ok(run) = saved.state::<SavedRun<Lattice>>() {
        let _ = run.model.check();
        let _ = run.model.check_record(&run.record);
    }
}

/// Any bytes as a table of a run folder (`series.csv`, `profile.csv`), read as `strata
/// analyze` and `strata.load` read one: refused with an error, or a table whose every
/// column has a name and as many numbers as the others.
pub fn table(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(table) = Table::read(text) {
        assert_eq!(table.names.len(), table.columns.len());
        let rows = table.columns[0].len();
        assert!(table.columns.iter().all(|c| c.len() == rows));
        if let Some(kink) = table.kink() {
            assert_eq!(kink.times.len(), kink.fronts.len());
        }
    }
}

/// Any bytes as a `summary.json`, read as `strata analyze` reads one: refused, or a
/// summary that writes itself back and reads back to the same text.
pub fn summary(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(summary) = Summary::from_json(text) {
        let written = summary.to_json_string().expect("a summary writes itself");
        let again = Summary::from_json(&written).expect("a written summary reads back");
        assert_eq!(again.to_json_string().ok(), Some(written));
    }
}

/// A checkpoint file of the middle `middle`: the magic and format before it, the checksum
/// after.
pub fn seal(middle: &[u8]) -> Vec<u8> {
    let mut sealed = MAGIC.to_vec();
    sealed.extend(FORMAT.to_le_bytes());
    sealed.extend(middle);
    sealed.extend(crc32fast::hash(&sealed).to_le_bytes());
    sealed
}

/// Reads the fuzzer's bytes as numbers.
struct Numbers<'a>(&'a [u8]);

impl Numbers<'_> {
    fn byte(&mut self) -> u8 {
        let (first, rest) = self.0.split_first().map_or((0, &[][..]), |(a, b)| (*a, b));
        self.0 = rest;
        first
    }

    fn int(&mut self) -> i64 {
        // Mostly small numbers, sometimes any.
        let tag = self.byte();
        let raw = i64::from_le_bytes(std::array::from_fn(|_| self.byte()));
        if tag.is_multiple_of(4) {
            raw
        } else {
            raw.rem_euclid(i64::from(tag) + 2)
        }
    }

    fn float(&mut self) -> String {
        let tag = self.byte();
        let raw = f64::from_le_bytes(std::array::from_fn(|_| self.byte()));
        match tag % 8 {
            0 => "nan".into(),
            1 => "inf".into(),
            2 => "-inf".into(),
            3 => format!("{raw:?}"),
            _ => format!("{:?}", (self.int() as f64) / 16.0),
        }
    }
}

/// The models on any configuration that validates: a run file whose every value comes from
/// `data` (any integer, any float, NaN and infinities included) is validated as `strata
/// run` does; a valid one that fits in 8 MB runs 300 steps, keeps its grains and a state
/// that fits its parameters, and is analysed. Returns whether a model ran.
pub fn models(data: &[u8]) -> bool {
    let mut n = Numbers(data);
    let thick = if n.byte() % 2 == 0 { "thin" } else { "thick" };
    let wall = if n.byte() % 2 == 0 { "wall" } else { "open" };
    let text =
        if n.byte() % 2 == 0 {
            // Mostly two species (a run of more needs many more valid numbers).
            let species = match n.byte() {
                b @ 192.. => 3 + usize::from(b % 7),
                _ => 2,
            };
            let pouring = if n.byte() % 2 == 0 {
                "packets"
            } else {
                "random"
            };
            let mut text = format!(
                "[lattice]\ncolumns = {}\nregime = \"{thick}\"\nspecies = {species}\n\
                 epsilon = {}\nsubstrate = {}\nboundary = \"{wall}\"\npouring = \"{pouring}\"\n\
                 seed = {}\nslope_noise = {}\n",
                n.int(),
                n.int(),
                n.int(),
                n.int(),
                n.int()
            );
            for a in 1..=species {
                text.push_str(&format!("N{a} = {}\n", n.int()));
                for b in 1..=species {
                    text.push_str(&format!("s{a}{b} = {}\n", n.int()));
                }
            }
            text.push_str(&format!(
                "[stop]\nsteps = {}\n[output]\npictures = false\n",
                n.int()
            ));
            text
        } else {
            format!(
            "[continuum]\nlength = {}\ncells = {}\nregime = \"{thick}\"\nR1_0 = {}\nR2_0 = {}\n\
             epsilon = {}\nv = {}\ntheta11 = {}\ntheta12 = {}\ntheta21 = {}\ntheta22 = {}\n\
             g11 = {}\ng22 = {}\ng12 = {}\ng21 = {}\nboundary = \"{wall}\"\ncourant = {}\n\
             [stop]\ntime = {}\n[output]\npictures = false\n",
            n.float(), n.int(), n.float(), n.float(), n.float(), n.float(), n.float(),
            n.float(), n.float(), n.float(), n.float(), n.float(), n.float(), n.float(),
            n.float(), n.float()
        )
        };
    let Ok(config) = RunConfig::parse("fuzz.toml", &text, &[]) else {
        return false;
    };
    if config.memory_need().refusal(8 << 20).is_some() {
        return false;
    }
    match config.model() {
        ModelConfig::Lattice { params, .. } => {
            if params.columns > 4096 || params.flux() > 1 << 16 {
                return false;
            }
            let mut lattice = Lattice::new(params.clone());
            let mut front = StepFronts::default();
            for _ in 0..300 {
                lattice.step();
                let _ = strata_core::Observer::after_step(&mut front, &lattice);
            }
            let c = lattice.census();
            for s in 0..params.species() {
                assert_eq!(c.poured[s], c.static_[s] + c.rolling[s] + c.outflow[s]);
            }
            lattice.check().expect("the state fits its parameters");
            let flux = params.flux() as f64;
            let _ = analysis::lattice_findings(lattice.pile(), Some(&front), flux);
        }
        ModelConfig::Continuum { params, stop } => {
            if params.cells > 4096 {
                return false;
            }
            let mut model = Continuum::new(params.clone());
            let mut front = KinkRecord::default();
            for _ in 0..300 {
                if model.time() >= stop.time() {
                    break;
                }
                model.step_towards(stop.time());
                let _ = strata_core::Observer::after_step(&mut front, &model);
            }
            model.check().expect("the state fits its parameters");
            let flux = params.r1_0 + params.r2_0;
            let _ = analysis::continuum_findings(
                model.deposit(),
                model.h(),
                model.dx(),
                flux,
                params.v,
                Some(&front),
            );
        }
    }
    true
}
