//! The whole pipeline on tiny meshes decoded from the bytes: see
//! `rbfskel_fuzz::check_pipeline`.
#![no_main]

use std::sync::Once;

static ONE_THREAD: Once = Once::new();

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    // One worker: the fuzzer is meant to use a single core, and the meshes
    // are too small to gain from more.
    ONE_THREAD.call_once(|| {
        let _ = rayon::ThreadPoolBuilder::new().num_threads(1).build_global();
    });
    rbfskel_fuzz::check_pipeline(data);
});
