//! Any bytes as the `.npy` file `strata analyze` reads (`strata_files::fuzzing::analyze_npy`).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| strata_files::fuzzing::analyze_npy(data));
