//! Any bytes as a `summary.json` (`strata_files::fuzzing::summary`).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| strata_files::fuzzing::summary(data));
