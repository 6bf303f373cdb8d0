//! Any bytes as a checkpoint, whole or as the sealed middle of one
//! (`strata_files::fuzzing::checkpoint`).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| strata_files::fuzzing::checkpoint(data));
