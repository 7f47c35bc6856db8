//! `cargo xtask`: shapes, dataset runs, benchmark reports.
fn main() {}
