//! Any bytes as a sweep file (`strata_files::fuzzing::sweep_file`).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| strata_files::fuzzing::sweep_file(data));
