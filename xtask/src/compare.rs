//! `cargo xtask compare OUT_A OUT_B`: how two dataset runs differ, mesh by
//! mesh, from their `<stem>.done.json` records.
//!
//! Prints a table of the change in time and in every eval figure and
//! names the meshes that got worse. Exit code 0 even then: timing noise
//! and small figure changes make a hard gate too brittle for everyday use;
//! pass `--fail-on-worse` for a CI gate that exits 1.

use crate::dataset::record::{read_record, Record};
use anyhow::Context;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// `cargo xtask compare OUT_A OUT_B [options]`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// The first run's OUTDIR
    #[arg(value_name = "OUT_A")]
    pub a: PathBuf,
    /// The second run's OUTDIR, judged against the first
    #[arg(value_name = "OUT_B")]
    pub b: PathBuf,
    /// Worse if Appendix B deviation grows by more
    #[arg(long, value_name = "X", default_value_t = Tolerances::default().deviation, value_parser = tolerance)]
    pub tol_deviation: f64,
    /// Worse if the inside fraction drops by more
    #[arg(long, value_name = "X", default_value_t = Tolerances::default().inside, value_parser = tolerance)]
    pub tol_inside: f64,
    /// Worse if truth mean distance/radius grows by more
    #[arg(long, value_name = "X", default_value_t = Tolerances::default().dist, value_parser = tolerance)]
    pub tol_dist: f64,
    /// Worse if truth coverage drops by more
    #[arg(long, value_name = "X", default_value_t = Tolerances::default().coverage, value_parser = tolerance)]
    pub tol_coverage: f64,
    /// Exit 1 when some mesh got worse [default: exit 0]
    #[arg(long)]
    pub fail_on_worse: bool,
}

/// A tolerance: a number, zero or more.
fn tolerance(s: &str) -> Result<f64, String> {
    s.parse().ok().filter(|x: &f64| *x >= 0.0).ok_or_else(|| "not a tolerance (a number >= 0)".into())
}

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
    if a.report.is_none() || b.report.is_none() {
        return why;
    }
    let mut check = |name: &str, f: fn(&Record) -> Option<f64>, higher_is_worse: bool, t: f64| match (f(a), f(b)) {
        (Some(x), Some(y)) => {
            let d = if higher_is_worse { y - x } else { x - y };
            if d > t {
                why.push(format!("{name} {x:.3} -> {y:.3}"));
            }
        }
        (Some(_), None) => why.push(format!("{name} lost")),
        _ => {}
    };
    check("deviation", Record::deviation, true, tol.deviation);
    check("inside", Record::inside_fraction, false, tol.inside);
    check("truth d/r", Record::truth_mean_dist_r, true, tol.dist);
    check("coverage", Record::truth_coverage, false, tol.coverage);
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
        let pct = match (ra.total_seconds(), rb.total_seconds()) {
            (Some(x), Some(y)) if x > 0.0 => format!("{:+.0}", 100.0 * (y - x) / x),
            _ => "-".into(),
        };
        let d = |f: fn(&Record) -> Option<f64>, scale: f64| delta(f(ra), f(rb), scale);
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
            ra.total_seconds().map_or("-".into(), |t| format!("{t:.2}")),
            pct,
            d(Record::deviation, 1.0),
            d(Record::inside_fraction, 100.0),
            d(Record::truth_mean_dist_r, 1.0),
            d(Record::truth_coverage, 100.0),
            verdict
        ));
    }
    (s, bad)
}

/// Runs the `compare` command; `Ok(false)` when `--fail-on-worse` was
/// given and some mesh got worse.
pub fn run(args: &CompareArgs) -> anyhow::Result<bool> {
    let tol = Tolerances {
        deviation: args.tol_deviation,
        inside: args.tol_inside,
        dist: args.tol_dist,
        coverage: args.tol_coverage,
    };
    let fail_on_worse = args.fail_on_worse;
    let (da, db) = (&args.a, &args.b);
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
    use serde_json::json;

    fn rec(mesh: &str, ok: bool, dev: f64, cov: f64) -> Record {
        let mut r = crate::dataset::record::tests::record(mesh, ok);
        r.mesh = mesh.into();
        if ok {
            r.eval = Some(json!({
                "appendix_b": {"deviation": dev},
                "inside": {"fraction": 1.0},
                "truth": {"coverage": cov, "mean_dist_r": 0.1},
            }));
        }
        r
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
