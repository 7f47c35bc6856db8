//! `cargo xtask compare OUT_A OUT_B`: how two dataset runs differ, mesh by
//! mesh, from their `<stem>.done.json` records.
//!
//! Prints a table of the change in time and in every eval figure and
//! names the meshes that got worse. Exit code 0 even then: timing noise
//! and small figure changes make a hard gate too brittle for everyday use;
//! pass `--fail-on-worse` for a CI gate that exits 1.

use crate::dataset::{read_record, MeshResult, Record};
use anyhow::Context;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const USAGE: &str = "usage: cargo xtask compare OUT_A OUT_B [options]

Compares the records of two `cargo xtask dataset` runs (B against A).

  --tol-deviation X   worse if Appendix B deviation grows by more (default 0.02)
  --tol-inside X      worse if the inside fraction drops by more (default 0.01)
  --tol-dist X        worse if truth mean distance/radius grows by more (default 0.05)
  --tol-coverage X    worse if truth coverage drops by more (default 0.02)
  --fail-on-worse     exit 1 when some mesh got worse (default: exit 0)

A mesh is also worse when it failed in B and not in A. Times are shown,
never judged: they vary with the machine's load.";

/// How much change counts as worse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances {
    /// Largest allowed increase of the Appendix B deviation.
    pub deviation: f64,
    /// Largest allowed decrease of the inside fraction.
    pub inside: f64,
    /// Largest allowed increase of the truth mean distance / radius.
    pub dist: f64,
    /// Largest allowed decrease of the truth coverage.
    pub coverage: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self { deviation: 0.02, inside: 0.01, dist: 0.05, coverage: 0.02 }
    }
}

/// Every record in `dir`, by mesh.
pub fn load(dir: &Path) -> anyhow::Result<BTreeMap<String, Record>> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let p = e?.path();
        if p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.ends_with(".done.json")) {
            if let Some(r) = read_record(&p) {
                out.insert(r.mesh.clone(), r);
            }
        }
    }
    Ok(out)
}

/// Why B is worse than A for one mesh; empty when it is not.
pub fn worse(a: &Record, b: &Record, tol: &Tolerances) -> Vec<String> {
    let mut why = Vec::new();
    if a.ok() && !b.ok() {
        why.push("failed".to_string());
    }
    let (Some(ra), Some(rb)) = (&a.result, &b.result) else {
        return why;
    };
    let mut check = |name: &str, x: Option<f64>, y: Option<f64>, higher_is_worse: bool, t: f64| match (x, y) {
        (Some(x), Some(y)) => {
            let d = if higher_is_worse { y - x } else { x - y };
            if d > t {
                why.push(format!("{name} {x:.3} -> {y:.3}"));
            }
        }
        (Some(_), None) => why.push(format!("{name} lost")),
        _ => {}
    };
    let tr = |r: &MeshResult| r.truth.clone().unwrap_or_default();
    check("deviation", ra.deviation, rb.deviation, true, tol.deviation);
    check("inside", ra.inside_fraction, rb.inside_fraction, false, tol.inside);
    check("truth d/r", tr(ra).mean_dist_r, tr(rb).mean_dist_r, true, tol.dist);
    check("coverage", tr(ra).coverage, tr(rb).coverage, false, tol.coverage);
    why
}

fn delta(x: Option<f64>, y: Option<f64>, scale: f64) -> String {
    match (x, y) {
        (Some(x), Some(y)) => format!("{:+.3}", (y - x) * scale),
        _ => "-".into(),
    }
}

/// The table and the names of the meshes that got worse.
pub fn compare(a: &BTreeMap<String, Record>, b: &BTreeMap<String, Record>, tol: &Tolerances) -> (String, Vec<String>) {
    let mut s = format!(
        "{:<32} {:>14} {:>9} {:>8} {:>10} {:>9} {:>10} {:>10}  verdict\n",
        "mesh", "status", "time A s", "time %", "deviation", "inside %", "truth d/r", "coverage %"
    );
    let mut bad = Vec::new();
    let mut names: Vec<&String> = a.keys().chain(b.keys()).collect();
    names.sort();
    names.dedup();
    for m in names {
        let (ra, rb) = (a.get(m), b.get(m));
        let (Some(ra), Some(rb)) = (ra, rb) else {
            s.push_str(&format!("{m:<32} {:>14}\n", if ra.is_some() { "only in A" } else { "only in B" }));
            continue;
        };
        let time = |r: &Record| r.result.as_ref().map(|x| x.timings.total);
        let pct = match (time(ra), time(rb)) {
            (Some(x), Some(y)) if x > 0.0 => format!("{:+.0}", 100.0 * (y - x) / x),
            _ => "-".into(),
        };
        let get = |r: &Record, f: fn(&MeshResult) -> Option<f64>| r.result.as_ref().and_then(f);
        let why = worse(ra, rb, tol);
        let verdict = if why.is_empty() {
            if !ra.ok() && rb.ok() {
                "fixed".to_string()
            } else {
                "ok".to_string()
            }
        } else {
            bad.push(m.clone());
            format!("WORSE: {}", why.join(", "))
        };
        s.push_str(&format!(
            "{:<32} {:>14} {:>9} {:>8} {:>10} {:>9} {:>10} {:>10}  {}\n",
            m,
            format!("{}->{}", ra.status, rb.status),
            time(ra).map_or("-".into(), |t| format!("{t:.2}")),
            pct,
            delta(get(ra, |x| x.deviation), get(rb, |x| x.deviation), 1.0),
            delta(get(ra, |x| x.inside_fraction), get(rb, |x| x.inside_fraction), 100.0),
            delta(
                get(ra, |x| x.truth.as_ref().and_then(|t| t.mean_dist_r)),
                get(rb, |x| x.truth.as_ref().and_then(|t| t.mean_dist_r)),
                1.0
            ),
            delta(
                get(ra, |x| x.truth.as_ref().and_then(|t| t.coverage)),
                get(rb, |x| x.truth.as_ref().and_then(|t| t.coverage)),
                100.0
            ),
            verdict
        ));
    }
    (s, bad)
}

/// Runs the `compare` command; `Ok(false)` when `--fail-on-worse` was
/// given and some mesh got worse.
pub fn run(args: &[String]) -> anyhow::Result<bool> {
    let mut dirs: Vec<PathBuf> = Vec::new();
    let mut tol = Tolerances::default();
    let mut fail_on_worse = false;
    let mut it = args.iter();
    let usage = |m: String| -> ! {
        eprintln!("error: {m}\n\n{USAGE}");
        std::process::exit(2)
    };
    while let Some(arg) = it.next() {
        let mut num = || -> f64 {
            let v = it.next().unwrap_or_else(|| usage(format!("{arg} needs a value")));
            v.parse().ok().filter(|x: &f64| *x >= 0.0).unwrap_or_else(|| usage(format!("{arg} {v}: not a tolerance")))
        };
        match arg.as_str() {
            "--tol-deviation" => tol.deviation = num(),
            "--tol-inside" => tol.inside = num(),
            "--tol-dist" => tol.dist = num(),
            "--tol-coverage" => tol.coverage = num(),
            "--fail-on-worse" => fail_on_worse = true,
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(true);
            }
            a if a.starts_with('-') => usage(format!("unknown option `{a}`")),
            a => dirs.push(PathBuf::from(a)),
        }
    }
    let [da, db] = &dirs[..] else { usage("expected OUT_A and OUT_B".into()) };
    let (a, b) = (load(da)?, load(db)?);
    let (table, bad) = compare(&a, &b, &tol);
    print!("{table}");
    if bad.is_empty() {
        println!("no mesh got worse ({} in A, {} in B)", a.len(), b.len());
    } else {
        println!("{} mesh(es) got worse: {}", bad.len(), bad.join(", "));
    }
    Ok(!fail_on_worse || bad.is_empty())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::TruthFigures;

    fn rec(mesh: &str, ok: bool, dev: f64, cov: f64) -> Record {
        Record {
            version: 1,
            mesh: mesh.into(),
            stem: mesh.into(),
            status: if ok { "ok" } else { "failed" }.into(),
            error: None,
            mesh_bytes: 0,
            mesh_mtime_ns: None,
            wall_seconds: 1.0,
            result: ok.then(|| MeshResult {
                deviation: Some(dev),
                inside_fraction: Some(1.0),
                truth: Some(TruthFigures { coverage: Some(cov), mean_dist_r: Some(0.1), ..Default::default() }),
                ..Default::default()
            }),
        }
    }

    #[test]
    fn worse_by_figures_and_by_failure() {
        let t = Tolerances::default();
        assert!(worse(&rec("m", true, 0.1, 0.9), &rec("m", true, 0.11, 0.89), &t).is_empty());
        assert_eq!(worse(&rec("m", true, 0.1, 0.9), &rec("m", true, 0.2, 0.9), &t).len(), 1);
        assert_eq!(worse(&rec("m", true, 0.1, 0.9), &rec("m", true, 0.1, 0.5), &t).len(), 1);
        assert_eq!(worse(&rec("m", true, 0.1, 0.9), &rec("m", false, 0.0, 0.0), &t), ["failed"]);
        assert!(worse(&rec("m", false, 0.0, 0.0), &rec("m", true, 0.5, 0.1), &t).is_empty());
    }

    #[test]
    fn table_names_the_worse_meshes() {
        let a: BTreeMap<_, _> = [rec("a", true, 0.1, 0.9), rec("b", true, 0.1, 0.9), rec("c", true, 0.1, 0.9)]
            .into_iter()
            .map(|r| (r.mesh.clone(), r))
            .collect();
        let b: BTreeMap<_, _> = [rec("a", true, 0.1, 0.9), rec("b", true, 0.3, 0.9), rec("d", true, 0.1, 0.9)]
            .into_iter()
            .map(|r| (r.mesh.clone(), r))
            .collect();
        let (table, bad) = compare(&a, &b, &Tolerances::default());
        assert_eq!(bad, ["b"]);
        assert!(table.contains("only in A") && table.contains("only in B") && table.contains("WORSE: deviation"));
    }
}
