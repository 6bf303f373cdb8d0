//! Any bytes as a table of a run folder, `series.csv` or `profile.csv`
//! (`strata_files::fuzzing::table`).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| strata_files::fuzzing::table(data));
