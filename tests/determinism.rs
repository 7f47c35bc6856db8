//! The output does not depend on the number of threads or on the run: the
//! real binary, with 1, 2 and 8 threads and twice with 2, writes the same
//! skeleton to `.obj` byte for byte and to `.json` byte for byte up to the
//! `meta` block, whose timings and peak memory legitimately vary (the rest
//! of `meta` must agree too).

mod support;

use serde_json::Value;
use std::process::Command;
use support::{shape_path, TempDir};

/// Runs `rbfskel skeleton` with the scalable solver on a shipped shape.
fn run(shape: &str, threads: usize, out: &std::path::Path) {
    let status = Command::new(env!("CARGO_BIN_EXE_rbfskel"))
        .args(["--quiet", "--threads", &threads.to_string(), "skeleton", "--solver", "pou", "-o"])
        .arg(out)
        .arg(shape_path(shape))
        .status()
        .expect("the binary runs");
    assert!(status.success(), "{shape} with {threads} threads: {status}");
}

/// The JSON file's text before `"meta"`, and `meta` without the fields that
/// measure the run rather than describe its result.
fn split_json(text: &str) -> (&str, Value) {
    let at = text.find("\n  \"meta\": ").expect("meta is written last");
    let mut v: Value = serde_json::from_str(text).expect("valid JSON");
    let mut meta = v["meta"].take();
    if let Some(report) = meta.get_mut("report").and_then(Value::as_object_mut) {
        report.remove("timings");
        // The thread count the run used is a fact about the run, not the
        // result.
        if let Some(resolved) = report.get_mut("resolved").and_then(Value::as_object_mut) {
            resolved.remove("threads");
        }
    }
    if let Some(m) = meta.as_object_mut() {
        m.remove("peak_rss_bytes");
    }
    (&text[..at], meta)
}

#[test]
fn output_is_identical_across_thread_counts_and_runs() {
    let dir = TempDir::new("determinism");
    for shape in ["bent_tube", "genus2"] {
        let mut first: Option<(Vec<u8>, String)> = None;
        for (k, threads) in [1, 2, 8, 2].into_iter().enumerate() {
            let obj = dir.join(&format!("{shape}-{k}.obj"));
            let json = dir.join(&format!("{shape}-{k}.json"));
            run(shape, threads, &obj);
            run(shape, threads, &json);
            let obj = std::fs::read(&obj).expect("obj written");
            let json = std::fs::read_to_string(&json).expect("json written");
            match &first {
                None => first = Some((obj, json)),
                Some((obj0, json0)) => {
                    assert!(obj == *obj0, "{shape}: .obj with {threads} threads (run {k}) differs from 1 thread");
                    let ((data0, meta0), (data, meta)) = (split_json(json0), split_json(&json));
                    assert!(data == data0, "{shape}: .json data with {threads} threads (run {k}) differs");
                    assert_eq!(meta, meta0, "{shape}: .json meta with {threads} threads (run {k}) differs");
                }
            }
        }
    }
}
