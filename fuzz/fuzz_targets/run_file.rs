//! Any bytes as a run file (`strata_files::fuzzing::run_file`).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| strata_files::fuzzing::run_file(data));
