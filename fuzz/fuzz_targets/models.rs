//! The models on any configuration that validates (`strata_files::fuzzing::models`).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    strata_files::fuzzing::models(data);
});
