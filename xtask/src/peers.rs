//! `cargo xtask bench --peers`: rbfskel beside CGAL's mean-curvature-flow
//! skeleton (issue 15, item 3). Both run as whole processes on the same
//! files (the shipped shapes at their shipped size, then the armadillo
//! levels of `cargo xtask bench`), alternating so that a change in the
//! machine's load falls on both; each run's wall time, CPU time (user + sys)
//! and peak RSS come from `wait4`, so they cover everything the process did,
//! threads included. The CGAL driver is `xtask/peers/cgal_mcf.cpp`, compiled
//! here when Debian's CGAL and Eigen headers are installed.

use crate::bench::BenchArgs;
use anyhow::Context;
use rbfskel_eval::{compare_truth, Truth, TruthReport};
use std::fmt::Write as _;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// What installs the headers the driver needs (Debian 12 ships CGAL 5.5).
pub const APT_LINE: &str = "apt-get update && apt-get install -y libcgal-dev libeigen3-dev";

/// One finished process's cost, as the kernel accounted it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Usage {
    /// Wall time from spawn to exit, seconds.
    pub wall: f64,
    /// User plus system CPU time of the process and its threads, seconds.
    pub cpu: f64,
    /// Peak resident set size, bytes.
    pub peak_bytes: u64,
}

/// How one run ended.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Outcome {
    /// Exited with status 0.
    Done(Usage),
    /// Exited otherwise or was killed: the status and the last line of its
    /// stderr.
    Failed(String),
    /// Still running after the timeout (seconds) and killed.
    TimedOut(f64),
}

/// `cargo xtask peer-run` (hidden): one measured run, from a fresh process.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Seconds before the run is killed
    #[arg(long)]
    pub timeout: f64,
    /// Where the run's stdout and stderr go (`.out`, `.err`)
    #[arg(long)]
    pub log: PathBuf,
    /// The program and its arguments
    #[arg(last = true, required = true)]
    pub command: Vec<String>,
}

/// Runs [`RunArgs::command`] under [`measure`] and prints its [`Outcome`]
/// as one JSON line.
pub fn run_one(args: &RunArgs) -> anyhow::Result<()> {
    let mut cmd = Command::new(&args.command[0]);
    cmd.args(&args.command[1..]);
    let outcome = measure(&mut cmd, Duration::from_secs_f64(args.timeout), &args.log)?;
    println!("{}", serde_json::to_string(&outcome)?);
    Ok(())
}

/// [`measure`] from a fresh `xtask peer-run` process. A child's peak RSS
/// starts at its parent's: the kernel counts the spawning process's
/// high-water mark, which for this process, having held the subdivided
/// armadillo, would be the floor of every figure; a fresh process's is a
/// few MiB (the table's header gives it).
pub fn measure_fresh(
    program: &Path,
    args: &[&std::ffi::OsStr],
    timeout: Duration,
    log: &Path,
) -> anyhow::Result<Outcome> {
    let out = Command::new(std::env::current_exe()?)
        .arg("peer-run")
        .arg("--timeout")
        .arg(timeout.as_secs_f64().to_string())
        .arg("--log")
        .arg(log)
        .arg("--")
        .arg(program)
        .args(args)
        .stderr(Stdio::inherit())
        .output()?;
    let text = String::from_utf8_lossy(&out.stdout);
    match text.lines().last().and_then(|l| serde_json::from_str(l).ok()) {
        Some(outcome) => Ok(outcome),
        None => Ok(Outcome::Failed(format!("peer-run {}: {}", out.status, text.trim()))),
    }
}

/// Runs `cmd` to its end or to `timeout`, with its stdout and stderr in
/// `log` (`.out` and `.err` beside each other), and measures it.
pub fn measure(cmd: &mut Command, timeout: Duration, log: &Path) -> anyhow::Result<Outcome> {
    let err_path = log.with_extension("err");
    let out = File::create(log.with_extension("out"))?;
    let err = File::create(&err_path)?;
    let start = Instant::now();
    let mut child = cmd.stdin(Stdio::null()).stdout(out).stderr(err).spawn().with_context(|| format!("{cmd:?}"))?;
    let pid = child.id();
    // Polled rather than blocked on, so the timeout needs no second thread
    // that could kill a pid already reaped and reused; a millisecond is
    // below the noise of any run measured here.
    let (status, usage, timed_out) = loop {
        if let Some((status, usage)) = wait4(pid, false)? {
            break (status, usage, false);
        }
        if start.elapsed() > timeout {
            child.kill()?;
            let (status, usage) = wait4(pid, true)?.context("wait4 after kill")?;
            break (status, usage, true);
        }
        std::thread::sleep(Duration::from_millis(1));
    };
    let usage = Usage { wall: start.elapsed().as_secs_f64(), ..usage };
    Ok(if timed_out {
        Outcome::TimedOut(timeout.as_secs_f64())
    } else if status.success() {
        Outcome::Done(usage)
    } else {
        let text = std::fs::read_to_string(&err_path).unwrap_or_default();
        let last = text.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("no message");
        Outcome::Failed(format!("{status}: {}", last.trim()))
    })
}

/// `wait4` on one child: `None` while it runs (unless `block`), else its
/// status and usage (wall left at 0). std's `Child::wait` drops the
/// rusage, which is the only per-process CPU and peak-memory figure.
#[allow(unsafe_code)]
fn wait4(pid: u32, block: bool) -> anyhow::Result<Option<(ExitStatus, Usage)>> {
    use std::os::unix::process::ExitStatusExt;
    let mut status = 0;
    // SAFETY: rusage is plain integers, so all-zero is a valid value, and
    // wait4 writes only into the two locals passed to it.
    let (got, ru) = unsafe {
        let mut ru: libc::rusage = std::mem::zeroed();
        let got = libc::wait4(pid as libc::pid_t, &mut status, if block { 0 } else { libc::WNOHANG }, &mut ru);
        (got, ru)
    };
    match got {
        0 => Ok(None),
        -1 => Err(std::io::Error::last_os_error()).context("wait4"),
        _ => {
            let secs = |t: libc::timeval| t.tv_sec as f64 + 1e-6 * t.tv_usec as f64;
            // Linux reports ru_maxrss in KiB.
            let usage =
                Usage { wall: 0.0, cpu: secs(ru.ru_utime) + secs(ru.ru_stime), peak_bytes: ru.ru_maxrss as u64 * 1024 };
            Ok(Some((ExitStatus::from_raw(status), usage)))
        }
    }
}

/// The driver's last stdout line, `cgal_mcf key=value ...`: its own view of
/// the run (the process figures come from [`measure`]).
#[derive(Clone, Debug, PartialEq)]
pub struct DriverLine {
    /// CGAL's version string.
    pub version: String,
    /// Vertices of the mesh CGAL read (after its soup repair).
    pub vertices: usize,
    /// Seconds in the skeletonization itself (contraction and conversion).
    pub skeleton_s: f64,
    /// Seconds from the driver's start to the skeleton written.
    pub wall_s: f64,
}

/// Parses the driver's line out of its whole stdout; `None` when it is
/// missing or malformed (a driver that crashed after writing part of it).
pub fn parse_driver_line(stdout: &str) -> Option<DriverLine> {
    let line = stdout.lines().rev().find(|l| l.starts_with("cgal_mcf "))?;
    let value = |key: &str| line.split_whitespace().find_map(|kv| kv.strip_prefix(key)?.strip_prefix('='));
    Some(DriverLine {
        version: value("version")?.to_string(),
        vertices: value("vertices")?.parse().ok()?,
        skeleton_s: value("skeleton_s")?.parse().ok()?,
        wall_s: value("wall_s")?.parse().ok()?,
    })
}

/// Median of the values (mean of the middle two for an even count); NaN
/// for none.
pub fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// `a / b` for the table: two decimals, or "–" when either side is missing
/// or the quotient would mean nothing.
pub fn ratio(a: Option<f64>, b: Option<f64>) -> String {
    match (a, b) {
        (Some(a), Some(b)) if a.is_finite() && b.is_finite() && b > 0.0 => format!("{:.2}", a / b),
        _ => "–".to_string(),
    }
}

/// One tool's runs on one mesh.
#[derive(Clone, Debug, Default)]
pub struct Runs {
    /// The successful runs.
    pub done: Vec<Usage>,
    /// Why a run did not finish, if one did not (the rest are skipped).
    pub problem: Option<String>,
    /// Whether that run was stopped at the timeout.
    pub timed_out: bool,
}

impl Runs {
    /// Records a run's outcome.
    pub fn push(&mut self, outcome: Outcome) {
        match outcome {
            Outcome::Done(u) => self.done.push(u),
            Outcome::Failed(why) => self.problem = Some(format!("failed ({why})")),
            Outcome::TimedOut(s) => {
                self.problem = Some(format!("timed out after {s:.0} s"));
                self.timed_out = true;
            }
        }
    }

    /// Medians of wall, CPU and peak MiB; `None` unless every run succeeded.
    pub fn medians(&self) -> Option<[f64; 3]> {
        if self.problem.is_some() || self.done.is_empty() {
            return None;
        }
        let of = |f: fn(&Usage) -> f64| median(&self.done.iter().map(f).collect::<Vec<_>>());
        Some([of(|u| u.wall), of(|u| u.cpu), of(|u| u.peak_bytes as f64 / (1u64 << 20) as f64)])
    }
}

/// The table row of one mesh: both tools' medians and the ratios
/// rbfskel / CGAL; a CGAL that did not run or did not finish says why in
/// its cells.
pub fn timing_row(mesh: &str, vertices: &str, ours: &Runs, cgal: &Runs, cgal_note: Option<&str>) -> String {
    let (o, c) = (ours.medians(), cgal.medians());
    let cell = |m: Option<[f64; 3]>, runs: &Runs, k: usize, note: Option<&str>| match (m, &runs.problem, note) {
        (Some(m), _, _) => format!("{:.2}", m[k]),
        (None, Some(p), _) => p.clone(),
        (None, None, Some(n)) => n.to_string(),
        (None, None, None) => "–".to_string(),
    };
    let mut row = format!("| {mesh} | {vertices} |");
    for k in 0..3 {
        let _ = write!(
            row,
            " {} | {} | {} |",
            cell(o, ours, k, None),
            cell(c, cgal, k, cgal_note),
            ratio(o.map(|m| m[k]), c.map(|m| m[k]))
        );
    }
    row
}

/// The timing table's header.
pub const TIMING_HEADER: &str = "| mesh | vertices | rbfskel wall s | CGAL wall s | wall ratio | rbfskel CPU s | CGAL CPU s | CPU ratio | rbfskel peak MiB | CGAL peak MiB | peak ratio |\n|---|---|---|---|---|---|---|---|---|---|---|";

/// The quality table's header.
pub const QUALITY_HEADER: &str = "| mesh | mean d/r rbfskel | mean d/r CGAL | max d/r rbfskel | max d/r CGAL | coverage rbfskel | coverage CGAL | leaves rbfskel / CGAL / truth | loops | components |\n|---|---|---|---|---|---|---|---|---|---|";

/// One quality row: both skeletons against the truth, "–" for a tool
/// without a skeleton.
pub fn quality_row(mesh: &str, ours: Option<&TruthReport>, cgal: Option<&TruthReport>) -> String {
    let num = |r: Option<&TruthReport>, f: fn(&TruthReport) -> f64, pct: bool| {
        r.map_or("–".to_string(), |r| if pct { format!("{:.1}%", 100.0 * f(r)) } else { format!("{:.3}", f(r)) })
    };
    let count = |f: fn(&TruthReport) -> (usize, Option<usize>)| {
        let s = |r: Option<&TruthReport>| r.map_or("–".to_string(), |r| f(r).0.to_string());
        let truth = ours.or(cgal).and_then(|r| f(r).1).map_or("?".to_string(), |t| t.to_string());
        format!("{} / {} / {}", s(ours), s(cgal), truth)
    };
    format!(
        "| {mesh} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
        num(ours, |r| r.mean_dist_r, false),
        num(cgal, |r| r.mean_dist_r, false),
        num(ours, |r| r.max_dist_r, false),
        num(cgal, |r| r.max_dist_r, false),
        num(ours, |r| r.coverage, true),
        num(cgal, |r| r.coverage, true),
        count(|r| (r.skeleton_stats.leaves, r.truth_leaves)),
        count(|r| (r.skeleton_stats.loops, r.truth_loops)),
        count(|r| (r.skeleton_stats.components, r.truth_components)),
    )
}

/// The compiled driver, rebuilt only when the source is newer; `None`
/// (after saying so) when the headers are not installed.
fn cgal_driver(root: &Path) -> anyhow::Result<Option<PathBuf>> {
    // A header the driver includes from each, rather than the folders:
    // an empty or partial folder is not an installation.
    let missing: Vec<&str> =
        ["/usr/include/CGAL/Mean_curvature_flow_skeletonization.h", "/usr/include/eigen3/Eigen/Sparse"]
            .into_iter()
            .filter(|h| !Path::new(h).is_file())
            .collect();
    if !missing.is_empty() {
        println!(
            "CGAL is not installed (no {}): running rbfskel alone; for the comparison: {APT_LINE}",
            missing.join(", ")
        );
        return Ok(None);
    }
    let src = root.join("xtask/peers/cgal_mcf.cpp");
    let dir = root.join("target/bench/peers");
    std::fs::create_dir_all(&dir)?;
    let bin = dir.join("cgal_mcf");
    let modified = |p: &Path| std::fs::metadata(p).and_then(|m| m.modified());
    let fresh = matches!((modified(&bin), modified(&src)), (Ok(b), Ok(s)) if b >= s);
    if !fresh {
        eprintln!("compiling {} (about a minute: CGAL is all templates)", src.display());
        let out = Command::new(std::env::var("CXX").unwrap_or_else(|_| "g++".into()))
            .args(["-O2", "-std=c++17", "-DNDEBUG", "-I/usr/include/eigen3"])
            .arg(&src)
            .arg("-o")
            .arg(&bin)
            .args(["-lgmp", "-lmpfr"])
            .output()
            .context("running g++ (is build-essential installed?)")?;
        anyhow::ensure!(
            out.status.success(),
            "compiling the CGAL driver failed:\n{}",
            String::from_utf8_lossy(&out.stderr).lines().take(30).collect::<Vec<_>>().join("\n")
        );
    }
    Ok(Some(bin))
}

/// One benchmark mesh: its label, file, and truth when it has one.
struct Case {
    label: String,
    input: PathBuf,
    truth: Option<PathBuf>,
    /// Armadillo levels grow: once CGAL times out on one, the larger ones
    /// are not tried (each would cost the whole timeout).
    grows: bool,
}

/// Runs the peer benchmark and prints the tables (also written to
/// `target/bench/peers.md`).
pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    let root = crate::workspace_root();
    let driver = cgal_driver(&root)?;
    let bin = crate::bench::rbfskel_binary(&root)?;
    let mut shapes: Vec<PathBuf> =
        std::fs::read_dir(root.join("data/shapes"))?.map(|e| e.map(|e| e.path())).collect::<Result<_, _>>()?;
    shapes.retain(|p| !args.no_shapes && p.extension().is_some_and(|e| e == "off"));
    shapes.sort();
    let mut cases: Vec<Case> = shapes
        .into_iter()
        .map(|p| {
            let truth = p.with_extension("truth.json");
            let label = p.file_name().map_or(String::new(), |n| n.to_string_lossy().into_owned());
            Case { label, truth: truth.exists().then_some(truth), input: p, grows: false }
        })
        .collect();
    for (level, input) in crate::bench::armadillo_inputs(&root, args.levels)?.into_iter().enumerate() {
        cases.push(Case { label: format!("armadillo level {level}"), input, truth: None, grows: true });
    }
    let work = root.join("target/bench/peers");
    std::fs::create_dir_all(&work)?;
    let timeout = Duration::from_secs_f64(args.peer_timeout);
    let flags = crate::bench::rbfskel_flags(args);
    let mut rows = Vec::new();
    let mut quality = Vec::new();
    let mut version = None;
    // Why CGAL is not run on the larger armadillo levels, once it has not
    // finished a smaller one in time.
    let mut cgal_skip: Option<String> = None;
    for case in &cases {
        let stem = case.input.file_stem().map_or("mesh".into(), |s| s.to_string_lossy().into_owned());
        let (ours_out, cgal_out) = (work.join(format!("{stem}.rbfskel.obj")), work.join(format!("{stem}.cgal.obj")));
        let mesh = rbfskel_mesh::read(&case.input)?.0;
        let (mut ours, mut cgal) = (Runs::default(), Runs::default());
        let cgal_note = if driver.is_none() {
            Some("not installed".to_string())
        } else if case.grows {
            cgal_skip.clone()
        } else {
            None
        };
        // The driver's own figures, to show what of CGAL's process time is
        // the flow itself, and its vertex count, to show both tools read
        // the same mesh.
        let mut lines = Vec::new();
        for i in 0..args.repeat {
            if ours.problem.is_none() {
                let mut argv = vec!["skeleton".as_ref(), case.input.as_os_str(), "-o".as_ref(), ours_out.as_os_str()];
                argv.extend(flags.iter().map(std::ffi::OsStr::new));
                ours.push(measure_fresh(&bin, &argv, timeout, &work.join(format!("{stem}.rbfskel.log")))?);
            }
            if let (Some(driver), None, None) = (&driver, &cgal.problem, &cgal_note) {
                let log = work.join(format!("{stem}.cgal.log"));
                let outcome = measure_fresh(driver, &[case.input.as_os_str(), cgal_out.as_os_str()], timeout, &log)?;
                if matches!(outcome, Outcome::Done(_)) {
                    lines.extend(parse_driver_line(&std::fs::read_to_string(log.with_extension("out"))?));
                }
                cgal.push(outcome);
            }
            let secs = |r: &Runs| r.done.last().map_or("–".to_string(), |u| format!("{:.2} s", u.wall));
            let own = lines
                .last()
                .map_or(String::new(), |d| format!(" (its own: {:.2} s, the flow {:.2} s)", d.wall_s, d.skeleton_s));
            eprintln!("{} {}/{}: rbfskel {}, CGAL {}{own}", case.label, i + 1, args.repeat, secs(&ours), secs(&cgal));
        }
        version = version.or_else(|| lines.first().map(|d| d.version.clone()));
        if case.grows && cgal.timed_out {
            cgal_skip = Some(format!("skipped (timed out on {})", case.label));
        }
        let vertices = match lines.first() {
            Some(d) if d.vertices != mesh.n_vertices() => format!("{} (CGAL read {})", mesh.n_vertices(), d.vertices),
            _ => mesh.n_vertices().to_string(),
        };
        rows.push(timing_row(&case.label, &vertices, &ours, &cgal, cgal_note.as_deref()));
        println!("{}", rows.last().expect("pushed"));
        if let Some(truth_path) = &case.truth {
            let truth = Truth::from_json(&std::fs::read_to_string(truth_path)?)
                .map_err(|e| anyhow::anyhow!("{}: {}", truth_path.display(), e.0))?;
            // The last run's skeleton: a failed run leaves none, or an old
            // one, which must not be scored.
            let score = |runs: &Runs, path: &Path| -> anyhow::Result<Option<TruthReport>> {
                if runs.medians().is_none() {
                    return Ok(None);
                }
                Ok(Some(compare_truth(&rbfskel_skeleton::io::read(path)?, &truth)))
            };
            quality.push(quality_row(
                &case.label,
                score(&ours, &ours_out)?.as_ref(),
                score(&cgal, &cgal_out)?.as_ref(),
            ));
        }
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let floor = match measure_fresh(Path::new("true"), &[], timeout, &work.join("true.log"))? {
        Outcome::Done(u) => format!("{:.1}", u.peak_bytes as f64 / (1u64 << 20) as f64),
        o => format!("? ({o:?})"),
    };
    let peer = match (&driver, &version) {
        (None, _) => format!("alone (CGAL is not installed: {APT_LINE})"),
        (Some(_), v) => format!(
            "beside CGAL {} mean curvature flow (default parameters)",
            v.as_deref().unwrap_or("(no run finished)")
        ),
    };
    let mut text = format!(
        "rbfskel `skeleton {}` {peer}, whole processes on {cores} cores, median of {} alternating runs; ratios are rbfskel / CGAL; a process that exits at once peaks at {floor} MiB here.\n\n{TIMING_HEADER}\n{}\n",
        flags.join(" "),
        args.repeat,
        rows.join("\n")
    );
    if !quality.is_empty() {
        let _ = write!(
            text,
            "\nAgainst the truth (distances in local radii; coverage: truth within half a radius of the skeleton):\n\n{QUALITY_HEADER}\n{}\n",
            quality.join("\n")
        );
    }
    println!("\n{text}");
    std::fs::write(root.join("target/bench/peers.md"), &text)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn driver_line_is_read_from_the_last_matching_line() {
        let out = "noise\ncgal_mcf version=5.5.1 vertices=2500 nodes=364 edges=363 read_s=0.05 skeleton_s=0.5273 write_s=0.0006 wall_s=0.5837\n";
        let d = parse_driver_line(out).unwrap();
        assert_eq!(d, DriverLine { version: "5.5.1".into(), vertices: 2500, skeleton_s: 0.5273, wall_s: 0.5837 });
        assert_eq!(parse_driver_line("cgal_mcf version=5.5 vertices=12 wall_s=1"), None, "skeleton_s missing");
        assert_eq!(parse_driver_line("cgal_mcf version=5.5 vertices=x skeleton_s=1 wall_s=1"), None);
        assert_eq!(parse_driver_line(""), None);
        // A key that is a prefix of another is not taken for it.
        let d = parse_driver_line("cgal_mcf version=1 vertices=3 skeleton_s=2 wall_s=4 wall_s_extra=9").unwrap();
        assert_eq!(d.wall_s, 4.0);
    }

    #[test]
    fn median_and_ratio() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert_eq!(median(&[7.0]), 7.0);
        assert!(median(&[]).is_nan());
        assert_eq!(ratio(Some(1.0), Some(4.0)), "0.25");
        assert_eq!(ratio(Some(1.0), None), "–");
        assert_eq!(ratio(None, Some(1.0)), "–");
        assert_eq!(ratio(Some(1.0), Some(0.0)), "–");
    }

    #[test]
    fn a_failed_or_timed_out_peer_is_a_cell_not_a_number() {
        let u = |wall, cpu, mib: u64| Usage { wall, cpu, peak_bytes: mib << 20 };
        let mut ours = Runs::default();
        for x in [u(2.0, 3.0, 100), u(1.0, 2.0, 300), u(3.0, 4.0, 200)] {
            ours.push(Outcome::Done(x));
        }
        assert_eq!(ours.medians(), Some([2.0, 3.0, 200.0]));
        let mut cgal = Runs::default();
        cgal.push(Outcome::Done(u(4.0, 6.0, 400)));
        assert_eq!(
            timing_row("m", "10", &ours, &cgal, None),
            "| m | 10 | 2.00 | 4.00 | 0.50 | 3.00 | 6.00 | 0.50 | 200.00 | 400.00 | 0.50 |"
        );
        cgal.push(Outcome::TimedOut(900.0));
        assert_eq!(cgal.medians(), None, "one unfinished run voids the medians");
        let row = timing_row("m", "10", &ours, &cgal, None);
        assert!(row.contains("| 2.00 | timed out after 900 s | – |"), "{row}");
        let row = timing_row("m", "10", &ours, &Runs::default(), Some("not installed"));
        assert!(row.contains("| not installed | – |"), "{row}");
    }

    #[test]
    fn outcome_survives_the_launcher_line() {
        for o in [
            Outcome::Done(Usage { wall: 1.5, cpu: 2.25, peak_bytes: 123 << 20 }),
            Outcome::Failed("exit status: 1: no mesh".into()),
            Outcome::TimedOut(900.0),
        ] {
            assert_eq!(serde_json::from_str::<Outcome>(&serde_json::to_string(&o).unwrap()).unwrap(), o);
        }
    }

    #[test]
    fn measure_reports_exit_failure_and_timeout() {
        let dir = std::env::temp_dir().join(format!("xtask-peers-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let log = dir.join("run.log");
        let sh = |script: &str| {
            let mut c = Command::new("sh");
            c.args(["-c", script]);
            c
        };
        match measure(&mut sh("i=0; while [ $i -lt 20000 ]; do i=$((i+1)); done"), Duration::from_secs(60), &log)
            .unwrap()
        {
            Outcome::Done(u) => assert!(u.wall > 0.0 && u.cpu > 0.0 && u.peak_bytes > 0, "{u:?}"),
            o => panic!("{o:?}"),
        }
        let failed = measure(&mut sh("echo first >&2; echo why >&2; exit 3"), Duration::from_secs(60), &log).unwrap();
        assert_eq!(failed, Outcome::Failed("exit status: 3: why".into()));
        let t = Instant::now();
        let slow = measure(&mut sh("exec sleep 30"), Duration::from_millis(200), &log).unwrap();
        assert_eq!(slow, Outcome::TimedOut(0.2));
        assert!(t.elapsed() < Duration::from_secs(10));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
