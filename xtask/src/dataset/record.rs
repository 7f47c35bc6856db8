//! `<stem>.done.json`, the record of one mesh's run: what the summaries and
//! `cargo xtask compare` are built from.
//!
//! The pipeline's report and the evaluation report are kept whole, as the
//! JSON the child wrote, rather than copied field by field: the record
//! follows those types as they change, and the summaries read the few
//! figures they show by JSON pointer through the accessors below (a figure
//! a report no longer has is an empty cell, not a failed run).

use super::discover::Entry;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::Path;

/// Format version of `<stem>.done.json`. Version 1 copied about 25 report
/// fields into a `result`; version 2 keeps `report` and `eval` whole.
pub const RECORD_VERSION: u32 = 2;

/// What a run of one mesh left behind: the line of the summary.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Record {
    /// Format version, [`RECORD_VERSION`].
    pub version: u32,
    /// The mesh, relative to DIR, `/`-separated.
    pub mesh: String,
    /// Output file stem.
    pub stem: String,
    /// `ok` or `failed`.
    pub status: String,
    /// First line of the error, for a failure.
    pub error: Option<String>,
    /// Size of the mesh file when it ran, to notice a changed input.
    pub mesh_bytes: u64,
    /// Modification time of the mesh file, nanoseconds since the epoch.
    pub mesh_mtime_ns: Option<u128>,
    /// Wall time of the child process, seconds.
    pub wall_seconds: f64,
    /// Peak resident memory of the child, KiB (Linux only).
    pub peak_rss_kib: Option<u64>,
    /// Warnings of reading, the pipeline and the truth.
    pub warnings: Vec<String>,
    /// The pipeline's `Report`, verbatim, for a success.
    pub report: Option<Value>,
    /// The `EvalReport`, verbatim, for a success.
    pub eval: Option<Value>,
}

impl Record {
    /// A record of `entry` with no figures: `error` makes it a failure.
    pub fn new(entry: &Entry, stamp: (u64, Option<u128>), error: Option<String>) -> Self {
        Record {
            version: RECORD_VERSION,
            mesh: entry.rel.clone(),
            stem: entry.stem.clone(),
            status: if error.is_none() { "ok" } else { "failed" }.into(),
            error,
            mesh_bytes: stamp.0,
            mesh_mtime_ns: stamp.1,
            wall_seconds: 0.0,
            peak_rss_kib: None,
            warnings: Vec::new(),
            report: None,
            eval: None,
        }
    }

    /// Whether the mesh succeeded.
    pub fn ok(&self) -> bool {
        self.status == "ok"
    }

    /// The value at a JSON pointer whose first token names the report:
    /// `/report/n_vertices`, `/eval/truth/coverage`.
    pub fn at(&self, pointer: &str) -> Option<&Value> {
        let rest = pointer.strip_prefix('/')?;
        let (head, tail) = rest.split_once('/').map_or((rest, ""), |(h, t)| (h, t));
        let root = match head {
            "report" => self.report.as_ref()?,
            "eval" => self.eval.as_ref()?,
            _ => return None,
        };
        if tail.is_empty() {
            Some(root)
        } else {
            root.pointer(&format!("/{tail}"))
        }
    }

    /// A number at a pointer; `None` where missing or null (JSON has no
    /// NaN: a non-finite figure was written as null).
    pub fn f64_at(&self, pointer: &str) -> Option<f64> {
        self.at(pointer)?.as_f64()
    }

    /// An integer at a pointer.
    pub fn i64_at(&self, pointer: &str) -> Option<i64> {
        self.at(pointer)?.as_i64()
    }

    /// A boolean at a pointer.
    pub fn bool_at(&self, pointer: &str) -> Option<bool> {
        self.at(pointer)?.as_bool()
    }

    /// A string at a pointer.
    pub fn str_at(&self, pointer: &str) -> Option<&str> {
        self.at(pointer)?.as_str()
    }

    /// Mesh vertices.
    pub fn vertices(&self) -> Option<i64> {
        self.i64_at("/report/n_vertices")
    }

    /// The pipeline's total time, seconds.
    pub fn total_seconds(&self) -> Option<f64> {
        self.f64_at("/report/timings/total")
    }

    /// Appendix B deviation, `sqrt(mean((e − 1)²))`.
    pub fn deviation(&self) -> Option<f64> {
        self.f64_at("/eval/appendix_b/deviation")
    }

    /// Fraction of skeleton points inside the mesh.
    pub fn inside_fraction(&self) -> Option<f64> {
        self.f64_at("/eval/inside/fraction")
    }

    /// Mean surface-to-skeleton distance over the mesh diagonal.
    pub fn mean_rho_rel(&self) -> Option<f64> {
        let rel = self.f64_at("/eval/appendix_b/mean_rho")? / self.f64_at("/eval/mesh/diagonal")?;
        rel.is_finite().then_some(rel)
    }

    /// Mean distance to the truth over the local radius.
    pub fn truth_mean_dist_r(&self) -> Option<f64> {
        self.f64_at("/eval/truth/mean_dist_r")
    }

    /// Fraction of the truth within half a radius of the skeleton.
    pub fn truth_coverage(&self) -> Option<f64> {
        self.f64_at("/eval/truth/coverage")
    }
}

/// Reads a record; `None` if missing, unreadable or of another format
/// version (such a mesh is redone by `--resume` and left out of the
/// summaries, never the end of the run).
pub fn read_record(path: &Path) -> Option<Record> {
    let text = std::fs::read_to_string(path).ok()?;
    let version = serde_json::from_str::<Value>(&text).ok()?.get("version")?.as_u64()?;
    if version != u64::from(RECORD_VERSION) {
        return None;
    }
    serde_json::from_str(&text).ok()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use serde_json::json;

    /// A record for tests: a success with a few figures, or a failure
    /// whose error needs quoting and escaping.
    pub(crate) fn record(mesh: &str, ok: bool) -> Record {
        let entry = Entry { path: mesh.into(), rel: mesh.into(), stem: mesh.trim_end_matches(".off").into() };
        let mut r = Record::new(&entry, (1, Some(2)), (!ok).then(|| "bad, \"broken\" <file>".into()));
        r.wall_seconds = 1.5;
        if ok {
            r.report = Some(json!({"n_vertices": 10, "fit": {"solver": "pou"}, "timings": {"total": 2.0}}));
            r.eval = Some(json!({
                "mesh": {"diagonal": 2.0, "triangles": 16},
                "appendix_b": {"deviation": 0.25, "mean_rho": 0.5, "rms_e": null},
                "inside": {"fraction": 1.0},
                "truth": {"mean_dist_r": 0.1, "coverage": 0.9},
            }));
        }
        r
    }

    #[test]
    fn figures_are_read_by_pointer() {
        let r = record("a.off", true);
        assert_eq!(r.vertices(), Some(10));
        assert_eq!(r.str_at("/report/fit/solver"), Some("pou"));
        assert_eq!(r.total_seconds(), Some(2.0));
        assert_eq!(r.deviation(), Some(0.25));
        assert_eq!(r.mean_rho_rel(), Some(0.25));
        assert_eq!(r.f64_at("/eval/appendix_b/rms_e"), None, "null is no figure");
        assert_eq!(r.f64_at("/report/no_such_field"), None);
        assert_eq!(r.f64_at("/other/x"), None);
        assert!(r.at("/eval").is_some_and(Value::is_object));
        let failed = record("b.off", false);
        assert_eq!(failed.vertices(), None);
    }

    #[test]
    fn a_record_of_another_version_is_not_read() {
        let dir = std::env::temp_dir().join(format!("xtask-record-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.done.json");
        let r = record("a.off", true);
        std::fs::write(&path, serde_json::to_string(&r).unwrap()).unwrap();
        assert_eq!(read_record(&path), Some(r.clone()));
        let mut old = serde_json::to_value(&r).unwrap();
        old["version"] = json!(1);
        std::fs::write(&path, old.to_string()).unwrap();
        assert_eq!(read_record(&path), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
