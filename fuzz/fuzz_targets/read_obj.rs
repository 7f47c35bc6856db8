//! The obj reader on arbitrary bytes: see `rbfskel_fuzz::check_read`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| rbfskel_fuzz::check_read(data, "obj"));
