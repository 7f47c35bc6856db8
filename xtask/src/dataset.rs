//! `cargo xtask dataset DIR -o OUTDIR`: skeletonize, evaluate and draw
//! every mesh of a folder, and summarise the run as CSV, Markdown and a
//! sortable HTML page.
//!
//! Each mesh runs in a child process (this same binary, `xtask
//! dataset-one`), for three reasons: a crash or an out-of-memory kill takes
//! only that mesh down; the child's peak memory (`VmHWM`) is that mesh's
//! alone, even with several meshes in parallel; and no separate `rbfskel`
//! binary has to be built or found.
//!
//! Every file is written to a temporary name and renamed into place, and a
//! mesh's `<stem>.done.json` record is written last, so an interrupted run
//! leaves either a complete mesh (record present) or one `--resume` redoes.
//! The summaries are rebuilt from the records, so they also cover meshes
//! finished by earlier runs or by other shards writing into the same
//! OUTDIR.

use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};
use rbfskel_pipeline::{self as pipeline, NoProgress, Params, Solver};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

const USAGE: &str = "usage: cargo xtask dataset DIR -o OUTDIR [options]

Skeletonizes every mesh under DIR (.obj .ply .off .stl, recursively, in
sorted order) with the default parameters, evaluates it (against
<name>.truth.json beside it when there is one) and writes into OUTDIR:
<stem>.obj, <stem>.json (skeleton + params, report, eval), <stem>.png,
<stem>.done.json (the record, written last), summary.csv, summary.md and
report.html.

  -o, --out OUTDIR   output directory (created if missing)
  --resume           skip meshes whose record says ok and whose outputs exist
  --shard I/N        only meshes whose index in the sorted list is I mod N
  --jobs N           meshes in parallel (default 2, fewer if memory is short)
  --solver S         auto, dense or pou (default auto, as `rbfskel skeleton`)
  --size N           picture size in pixels (default 800)
  --timeout SECS     give up on a mesh after SECS seconds (default: never)

Exit code: 0 when every mesh of this run succeeded, 1 when some failed,
2 for bad arguments.";

/// Memory assumed per running mesh when choosing the default `--jobs`: the
/// dense solver's matrix at its `auto` limit is 0.3 GB, and scans of a few
/// hundred thousand vertices with the scalable field stay well under 2 GiB.
const MEMORY_PER_JOB: u64 = 2 << 30;

/// Extensions read as meshes.
const MESH_EXTENSIONS: [&str; 4] = ["obj", "ply", "off", "stl"];

/// Format version of `<stem>.done.json`.
const RECORD_VERSION: u32 = 1;

/// What a run of one mesh left behind: the line of the summary.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Record {
    /// Format version.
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
    /// The figures, for a success.
    pub result: Option<MeshResult>,
}

impl Record {
    /// Whether the mesh succeeded.
    pub fn ok(&self) -> bool {
        self.status == "ok"
    }
}

/// Stage times of the pipeline, seconds, as it reports them.
pub use rbfskel_pipeline::Timings as StageTimes;

/// The figures of one successful mesh. Non-finite values are stored as
/// `None`: JSON has no NaN.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct MeshResult {
    /// Mesh vertices.
    pub vertices: usize,
    /// Mesh triangles.
    pub triangles: usize,
    /// RBF constraints.
    pub constraints: usize,
    /// Solver used.
    pub solver: String,
    /// RBF radius, cube units.
    pub rbf_radius: f64,
    /// Stage times.
    pub timings: StageTimes,
    /// Peak resident memory of the child, KiB (Linux only).
    pub peak_rss_kib: Option<u64>,
    /// Skeleton nodes.
    pub nodes: usize,
    /// Skeleton edges.
    pub edges: usize,
    /// Skeleton components.
    pub components: usize,
    /// Skeleton loops.
    pub loops: usize,
    /// Mesh components.
    pub mesh_components: usize,
    /// Mesh genus.
    pub mesh_genus: i64,
    /// Whether the mesh is closed.
    pub mesh_closed: bool,
    /// Skeleton components == mesh components.
    pub components_match: bool,
    /// Skeleton loops == mesh genus.
    pub loops_match: bool,
    /// Appendix B deviation, `sqrt(mean((e − 1)²))`.
    pub deviation: Option<f64>,
    /// Appendix B `sqrt(mean(e²))`, the paper's figure.
    pub rms_e: Option<f64>,
    /// Mean surface-to-skeleton distance over the mesh diagonal.
    pub mean_rho_rel: Option<f64>,
    /// Fraction of skeleton points inside the mesh.
    pub inside_fraction: Option<f64>,
    /// Ground-truth figures, when a truth file was beside the mesh.
    pub truth: Option<TruthFigures>,
    /// Warnings of reading, the pipeline and the truth.
    pub warnings: Vec<String>,
}

/// The ground-truth comparison of one mesh.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct TruthFigures {
    /// Mean distance to the truth over the local radius.
    pub mean_dist_r: Option<f64>,
    /// Largest such ratio.
    pub max_dist_r: Option<f64>,
    /// Fraction of the truth within half a radius of the skeleton.
    pub coverage: Option<f64>,
    /// Components as the truth's.
    pub components_match: Option<bool>,
    /// Loops as the truth's.
    pub loops_match: Option<bool>,
}

/// What the child prints on its standard output, one JSON line.
#[derive(Debug, Serialize, Deserialize)]
enum ChildOutput {
    Ok(Box<MeshResult>),
    Error(String),
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

fn usage_error(msg: &str) -> ! {
    eprintln!("error: {msg}\n\n{USAGE}");
    std::process::exit(2);
}

struct Options {
    dir: PathBuf,
    out: PathBuf,
    resume: bool,
    shard: (usize, usize),
    jobs: Option<usize>,
    solver: Solver,
    size: u32,
    timeout: Option<Duration>,
}

/// The CLI's solver names (and `sparse`, pou's alias); shared with
/// `quality`.
pub(crate) fn parse_solver(s: &str) -> Option<Solver> {
    match s {
        "auto" => Some(Solver::Auto),
        "dense" => Some(Solver::Dense),
        "pou" | "sparse" => Some(Solver::Pou),
        "csrbf" => Some(Solver::Csrbf),
        _ => None,
    }
}

fn solver_name(s: Solver) -> &'static str {
    match s {
        Solver::Auto => "auto",
        Solver::Dense => "dense",
        Solver::Pou => "pou",
        Solver::Csrbf => "csrbf",
    }
}

/// Parses `I/N` with `I < N`.
pub fn parse_shard(s: &str) -> Option<(usize, usize)> {
    let (i, n) = s.split_once('/')?;
    let (i, n) = (i.trim().parse().ok()?, n.trim().parse().ok()?);
    (n >= 1 && i < n).then_some((i, n))
}

fn parse(args: &[String]) -> Options {
    let mut dir = None;
    let mut out = None;
    let mut o = Options {
        dir: PathBuf::new(),
        out: PathBuf::new(),
        resume: false,
        shard: (0, 1),
        jobs: None,
        solver: Solver::Auto,
        size: 800,
        timeout: None,
    };
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        let mut value = || it.next().cloned().unwrap_or_else(|| usage_error(&format!("{arg} needs a value")));
        match arg.as_str() {
            "-o" | "--out" => out = Some(PathBuf::from(value())),
            "--resume" => o.resume = true,
            "--shard" => {
                let v = value();
                o.shard =
                    parse_shard(&v).unwrap_or_else(|| usage_error(&format!("--shard {v}: expected I/N with I < N")));
            }
            "--jobs" => {
                let v = value();
                o.jobs = Some(
                    v.parse()
                        .ok()
                        .filter(|&n| n >= 1)
                        .unwrap_or_else(|| usage_error(&format!("--jobs {v}: not a count"))),
                );
            }
            "--solver" => {
                let v = value();
                o.solver = parse_solver(&v)
                    .unwrap_or_else(|| usage_error(&format!("--solver {v}: auto, dense, pou or csrbf")));
            }
            "--size" => {
                let v = value();
                o.size =
                    v.parse().ok().filter(|n| (16..=rbfskel_render::MAX_SIZE).contains(n)).unwrap_or_else(|| {
                        usage_error(&format!("--size {v}: 16 to {} pixels", rbfskel_render::MAX_SIZE))
                    });
            }
            "--timeout" => {
                let v = value();
                let s: f64 = v
                    .parse()
                    .ok()
                    .filter(|s: &f64| *s > 0.0 && s.is_finite())
                    .unwrap_or_else(|| usage_error(&format!("--timeout {v}: seconds")));
                o.timeout = Some(Duration::from_secs_f64(s));
            }
            "-h" | "--help" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            a if a.starts_with('-') => usage_error(&format!("unknown option `{a}`")),
            a => {
                if dir.replace(PathBuf::from(a)).is_some() {
                    usage_error("more than one DIR");
                }
            }
        }
    }
    o.dir = dir.unwrap_or_else(|| usage_error("DIR is missing"));
    o.out = out.unwrap_or_else(|| usage_error("-o OUTDIR is missing"));
    if !o.dir.is_dir() {
        usage_error(&format!("{} is not a directory", o.dir.display()));
    }
    o
}

/// A mesh of the dataset.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    /// Full path.
    pub path: PathBuf,
    /// Relative to DIR, `/`-separated.
    pub rel: String,
    /// Output stem, unique in the dataset.
    pub stem: String,
}

fn is_mesh(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| MESH_EXTENSIONS.iter().any(|m| m.eq_ignore_ascii_case(e)))
}

/// Every mesh under `dir`, sorted by relative path, skipping hidden names,
/// directory symlinks (they may loop) and `exclude` (the output directory,
/// whose skeleton `.obj` files would otherwise be taken for meshes on the
/// next run).
pub fn find_meshes(dir: &Path, exclude: Option<&Path>) -> anyhow::Result<Vec<Entry>> {
    let exclude = exclude.and_then(|e| e.canonicalize().ok());
    let mut found = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        if exclude.as_deref().is_some_and(|e| d.canonicalize().ok().as_deref() == Some(e)) {
            continue;
        }
        for entry in std::fs::read_dir(&d).with_context(|| format!("reading {}", d.display()))? {
            let entry = entry.with_context(|| format!("reading {}", d.display()))?;
            let name = entry.file_name();
            if name.to_string_lossy().starts_with('.') {
                continue;
            }
            let path = entry.path();
            let ft = entry.file_type()?;
            if ft.is_dir() {
                stack.push(path);
            } else if (ft.is_file() || (ft.is_symlink() && path.is_file())) && is_mesh(&path) {
                found.push(path);
            }
        }
    }
    let mut entries: Vec<(String, PathBuf)> = found
        .into_iter()
        .map(|p| {
            let rel = p.strip_prefix(dir).unwrap_or(&p);
            let rel = rel.components().map(|c| c.as_os_str().to_string_lossy()).collect::<Vec<_>>().join("/");
            (rel, p)
        })
        .collect();
    entries.sort();
    let stems = unique_stems(&entries.iter().map(|(r, _)| r.as_str()).collect::<Vec<_>>());
    Ok(entries.into_iter().zip(stems).map(|((rel, path), stem)| Entry { path, rel, stem }).collect())
}

/// Output stems for relative paths: the file stem where it is unique, else
/// the relative path without extension (`a/b.off` → `a__b`), else with it
/// (`a__b_off`). Which rule applies depends on the whole list, so adding a
/// same-named mesh elsewhere renames both.
pub fn unique_stems(rels: &[&str]) -> Vec<String> {
    let split = |r: &str| -> (String, String, String) {
        let (dir, file) = r.rsplit_once('/').map_or(("", r), |(d, f)| (d, f));
        let (stem, ext) = file.rsplit_once('.').map_or((file, ""), |(s, e)| (s, e));
        (dir.replace('/', "__"), stem.to_string(), ext.to_string())
    };
    let level = |r: &str, k: usize| -> String {
        let (dir, stem, ext) = split(r);
        let with_dir = if dir.is_empty() { stem.clone() } else { format!("{dir}__{stem}") };
        match k {
            0 => stem,
            1 => with_dir,
            _ => format!("{with_dir}_{ext}"),
        }
    };
    let mut out: Vec<String> = Vec::with_capacity(rels.len());
    let counts = |k: usize| {
        let mut c: HashMap<String, usize> = HashMap::new();
        for r in rels {
            *c.entry(level(r, k)).or_default() += 1;
        }
        c
    };
    let (c0, c1) = (counts(0), counts(1));
    for r in rels {
        let s0 = level(r, 0);
        out.push(if c0[&s0] == 1 {
            s0
        } else if c1[&level(r, 1)] == 1 {
            level(r, 1)
        } else {
            level(r, 2)
        });
    }
    out
}

fn output_files(out: &Path, stem: &str) -> [PathBuf; 3] {
    ["obj", "json", "png"].map(|e| out.join(format!("{stem}.{e}")))
}

fn record_path(out: &Path, stem: &str) -> PathBuf {
    out.join(format!("{stem}.done.json"))
}

fn mesh_stamp(path: &Path) -> (u64, Option<u128>) {
    match std::fs::metadata(path) {
        Ok(m) => (
            m.len(),
            m.modified().ok().and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok()).map(|d| d.as_nanos()),
        ),
        Err(_) => (0, None),
    }
}

/// Reads a record; `None` if missing or unreadable (an unreadable record
/// means the mesh is redone, never that the run stops).
pub fn read_record(path: &Path) -> Option<Record> {
    let text = std::fs::read_to_string(path).ok()?;
    serde_json::from_str(&text).ok()
}

fn write_text(path: &Path, text: &str) -> anyhow::Result<()> {
    rbfskel_mesh::write_atomic(path, |w| w.write_all(text.as_bytes()))
        .with_context(|| format!("writing {}", path.display()))
}

/// Whether `e` is finished: an ok record for the same mesh file and all its
/// outputs present.
fn is_done(out: &Path, e: &Entry) -> bool {
    let Some(r) = read_record(&record_path(out, &e.stem)) else {
        return false;
    };
    let (bytes, mtime) = mesh_stamp(&e.path);
    r.ok()
        && r.mesh == e.rel
        && r.mesh_bytes == bytes
        && r.mesh_mtime_ns == mtime
        && output_files(out, &e.stem).iter().all(|p| p.is_file())
}

fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Runs the `dataset` command; `Ok(true)` when every mesh of the run
/// succeeded.
pub fn run(args: &[String]) -> anyhow::Result<bool> {
    let o = parse(args);
    std::fs::create_dir_all(&o.out).with_context(|| format!("creating {}", o.out.display()))?;
    let all = find_meshes(&o.dir, Some(&o.out))?;
    let selected: Vec<&Entry> =
        all.iter().enumerate().filter(|(i, _)| i % o.shard.1 == o.shard.0).map(|(_, e)| e).collect();
    let (skipped, todo): (Vec<&Entry>, Vec<&Entry>) = selected.iter().partition(|e| o.resume && is_done(&o.out, e));
    let jobs = match o.jobs {
        Some(j) => j,
        None => {
            let by_memory = available_memory().map_or(2, |m| (m / MEMORY_PER_JOB).max(1) as usize);
            if by_memory < 2 {
                eprintln!(
                    "note: running one mesh at a time: less than {} GiB of memory is free",
                    2 * (MEMORY_PER_JOB >> 30)
                );
            }
            2.min(by_memory)
        }
    }
    .min(todo.len().max(1));
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = (cores / jobs).max(1);
    println!(
        "{} meshes in {}{}: {} to run, {} already done; {} at a time, {} thread(s) each",
        selected.len(),
        o.dir.display(),
        if o.shard.1 > 1 { format!(" (shard {}/{})", o.shard.0, o.shard.1) } else { String::new() },
        todo.len(),
        skipped.len(),
        jobs,
        threads
    );

    let exe = std::env::current_exe().context("finding the xtask binary to run meshes in")?;
    let bar = ProgressBar::new(todo.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} meshes {elapsed_precise} eta {eta} {msg}")
            .expect("static template")
            .progress_chars("=> "),
    );
    let next = AtomicUsize::new(0);
    let (tx, rx) = mpsc::channel::<(usize, Record)>();
    let mut failed = 0;
    let mut ok = 0;
    std::thread::scope(|s| -> anyhow::Result<()> {
        let mut workers = Vec::new();
        for _ in 0..jobs {
            let tx = tx.clone();
            let (todo, next, exe, o) = (&todo, &next, &exe, &o);
            workers.push(s.spawn(move || -> anyhow::Result<()> {
                loop {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(e) = todo.get(k) else { return Ok(()) };
                    // Even a mesh that could not be started is a row, not the end of
                    // the run.
                    let rec = run_child(exe, e, o, threads).unwrap_or_else(|err| {
                        let (mesh_bytes, mesh_mtime_ns) = mesh_stamp(&e.path);
                        Record {
                            version: RECORD_VERSION,
                            mesh: e.rel.clone(),
                            stem: e.stem.clone(),
                            status: "failed".into(),
                            error: Some(first_line(&format!("{err:#}"))),
                            mesh_bytes,
                            mesh_mtime_ns,
                            wall_seconds: 0.0,
                            result: None,
                        }
                    });
                    write_text(&record_path(&o.out, &e.stem), &serde_json::to_string_pretty(&rec)?)?;
                    if tx.send((k, rec)).is_err() {
                        return Ok(());
                    }
                }
            }));
        }
        drop(tx);
        for (_, rec) in rx {
            bar.inc(1);
            let line = mesh_line(&rec);
            if rec.ok() {
                ok += 1;
            } else {
                failed += 1;
            }
            bar.suspend(|| println!("{line}"));
        }
        for w in workers {
            w.join().map_err(|_| anyhow::anyhow!("a worker thread panicked"))??;
        }
        Ok(())
    })?;
    bar.finish_and_clear();

    let records: Vec<Record> = all.iter().filter_map(|e| read_record(&record_path(&o.out, &e.stem))).collect();
    write_text(&o.out.join("summary.csv"), &summary_csv(&records))?;
    write_text(&o.out.join("summary.md"), &summary_md(&records))?;
    write_text(&o.out.join("report.html"), &report_html(&records))?;
    println!(
        "{} meshes: {ok} ok, {failed} failed, {} skipped; summary of {} meshes in {}",
        selected.len(),
        skipped.len(),
        records.len(),
        o.out.join("summary.csv").display()
    );
    Ok(failed == 0)
}

fn mesh_line(r: &Record) -> String {
    match (&r.result, &r.error) {
        (Some(m), _) if r.ok() => format!(
            "ok      {}  {} vertices  {:.1} s  {} MiB  deviation {}  inside {}",
            r.mesh,
            m.vertices,
            r.wall_seconds,
            m.peak_rss_kib.map_or("?".into(), |k| (k / 1024).to_string()),
            m.deviation.map_or("-".into(), |d| format!("{d:.3}")),
            m.inside_fraction.map_or("-".into(), |f| format!("{:.1}%", 100.0 * f)),
        ),
        (_, e) => format!("failed  {}: {}", r.mesh, e.as_deref().unwrap_or("unknown error")),
    }
}

/// The first line of an error message, which is what a table cell can hold.
fn first_line(s: &str) -> String {
    s.lines().map(str::trim).find(|l| !l.is_empty()).unwrap_or("unknown error").to_string()
}

fn run_child(exe: &Path, e: &Entry, o: &Options, threads: usize) -> anyhow::Result<Record> {
    // Stale outputs of an earlier run would sit beside this run's failure,
    // or pass for a finished mesh after an interruption.
    for p in output_files(&o.out, &e.stem).iter().chain([&record_path(&o.out, &e.stem)]) {
        match std::fs::remove_file(p) {
            Ok(()) => {}
            Err(err) if err.kind() == std::io::ErrorKind::NotFound => {}
            Err(err) => return Err(err).with_context(|| format!("removing {}", p.display())),
        }
    }
    let (mesh_bytes, mesh_mtime_ns) = mesh_stamp(&e.path);
    let mut cmd = Command::new(exe);
    cmd.arg("dataset-one")
        .arg(&e.path)
        .arg(&o.out)
        .arg(&e.stem)
        .arg(solver_name(o.solver))
        .arg(o.size.to_string())
        .env("RAYON_NUM_THREADS", threads.to_string())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let t = Instant::now();
    let mut child = cmd.spawn().with_context(|| format!("starting {}", exe.display()))?;
    // Read both pipes while waiting: a child filling a pipe nobody reads
    // would block forever.
    let drain = |r: Option<Box<dyn Read + Send>>| {
        std::thread::spawn(move || {
            let mut s = String::new();
            if let Some(mut r) = r {
                let _ = r.read_to_string(&mut s);
            }
            s
        })
    };
    let out_t = drain(child.stdout.take().map(|r| Box::new(r) as Box<dyn Read + Send>));
    let err_t = drain(child.stderr.take().map(|r| Box::new(r) as Box<dyn Read + Send>));
    let mut timed_out = false;
    let status = loop {
        if let Some(s) = child.try_wait()? {
            break s;
        }
        if o.timeout.is_some_and(|lim| t.elapsed() > lim) {
            let _ = child.kill();
            timed_out = true;
            break child.wait()?;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let wall_seconds = t.elapsed().as_secs_f64();
    let stdout = out_t.join().unwrap_or_default();
    let stderr = err_t.join().unwrap_or_default();
    let parsed = stdout.lines().rev().find(|l| !l.trim().is_empty()).and_then(|l| serde_json::from_str(l).ok());
    let (result, error) = match parsed {
        _ if timed_out => (None, Some(format!("timed out after {:.0} s", wall_seconds))),
        Some(ChildOutput::Ok(m)) if status.success() => (Some(*m), None),
        Some(ChildOutput::Error(msg)) => (None, Some(first_line(&msg))),
        _ => {
            let why = describe_exit(status);
            let tail = stderr.lines().rev().map(str::trim).find(|l| !l.is_empty());
            (None, Some(tail.map_or(why.clone(), |t| format!("{why}: {t}"))))
        }
    };
    Ok(Record {
        version: RECORD_VERSION,
        mesh: e.rel.clone(),
        stem: e.stem.clone(),
        status: if result.is_some() { "ok" } else { "failed" }.into(),
        error,
        mesh_bytes,
        mesh_mtime_ns,
        wall_seconds,
        result,
    })
}

fn describe_exit(status: std::process::ExitStatus) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(sig) = status.signal() {
            return if sig == 9 {
                "killed by signal 9 (out of memory?)".into()
            } else {
                format!("killed by signal {sig}")
            };
        }
    }
    match status.code() {
        Some(c) => format!("exit status {c}"),
        None => "ended abnormally".into(),
    }
}

/// Peak resident memory of this process, KiB, from `/proc/self/status`.
fn peak_rss_kib() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = text.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// The hidden `dataset-one MESH OUTDIR STEM SOLVER SIZE` command: one mesh,
/// in the child process. Prints one [`ChildOutput`] JSON line; exit code 1
/// on failure.
pub fn run_one(args: &[String]) -> anyhow::Result<()> {
    let [mesh, out, stem, solver, size] = args else {
        bail!("usage: xtask dataset-one MESH OUTDIR STEM SOLVER SIZE (internal, run by `dataset`)");
    };
    let solver = parse_solver(solver).context("bad solver")?;
    let size: u32 = size.parse().context("bad size")?;
    let (mesh, out) = (PathBuf::from(mesh), PathBuf::from(out));
    let result = std::panic::catch_unwind(|| one(&mesh, &out, stem, solver, size));
    let output = match result {
        Ok(Ok(r)) => ChildOutput::Ok(Box::new(r)),
        Ok(Err(e)) => ChildOutput::Error(format!("{e:#}")),
        Err(p) => {
            let msg = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".into());
            ChildOutput::Error(format!("panic: {msg}"))
        }
    };
    let failed = matches!(output, ChildOutput::Error(_));
    println!("{}", serde_json::to_string(&output)?);
    if failed {
        std::process::exit(1);
    }
    Ok(())
}

fn one(mesh_path: &Path, out: &Path, stem: &str, solver: Solver, size: u32) -> anyhow::Result<MeshResult> {
    let (mesh, read_warnings) = rbfskel_mesh::read(mesh_path)?;
    let mut warnings: Vec<String> = read_warnings.into_iter().map(|w| w.0).collect();
    let params = Params { solver, ..Default::default() };
    let run = pipeline::run(&mesh, &params, &NoProgress)?;
    warnings.extend(run.report.warnings.iter().cloned());
    let truth_path = mesh_path.with_file_name(format!(
        "{}.truth.json",
        mesh_path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
    ));
    let truth = if truth_path.is_file() {
        match rbfskel_eval::Truth::load(&truth_path) {
            Ok(t) => Some(t),
            Err(e) => {
                warnings.push(format!("truth not used: {e}"));
                None
            }
        }
    } else {
        None
    };
    let skel = &run.skeleton;
    let eval = rbfskel_eval::evaluate(&mesh, skel, rbfskel_eval::EvalParams::default(), truth.as_ref());
    let [obj, json, png] = output_files(out, stem);
    rbfskel_skeleton::io::write(skel, &serde_json::Value::Null, &obj)?;
    let meta = serde_json::json!({
        "input": mesh_path.display().to_string(),
        "params": params,
        "report": run.report,
        "stats": skel.stats(),
        "eval": eval,
    });
    rbfskel_skeleton::io::write(skel, &meta, &json)?;
    let pic = rbfskel_render::render(
        &mesh,
        skel,
        &rbfskel_render::RenderOptions { width: size, height: size, ..Default::default() },
    );
    rbfskel_render::save_png(&png, &pic).with_context(|| format!("writing {}", png.display()))?;
    let r = &run.report;
    let t = &r.timings;
    let b = eval.appendix_b.as_ref();
    let topo = &eval.topology;
    Ok(MeshResult {
        vertices: r.n_vertices,
        triangles: mesh.triangles().len(),
        constraints: r.n_constraints,
        solver: r.solver.to_string(),
        rbf_radius: r.rbf_radius,
        timings: StageTimes {
            constraints: t.constraints,
            rbf_radius: t.rbf_radius,
            construction: t.construction,
            shrinking: t.shrinking,
            skeleton_construction: t.skeleton_construction,
            total: t.total,
        },
        peak_rss_kib: peak_rss_kib(),
        nodes: topo.skeleton.nodes,
        edges: topo.skeleton.edges,
        components: topo.skeleton.components,
        loops: topo.skeleton.loops,
        mesh_components: topo.mesh_components,
        mesh_genus: topo.mesh_genus,
        mesh_closed: topo.mesh_closed,
        components_match: topo.components_match,
        loops_match: topo.loops_match,
        deviation: b.and_then(|b| finite(b.deviation)),
        rms_e: b.and_then(|b| finite(b.rms_e)),
        mean_rho_rel: b.and_then(|b| finite(b.mean_rho / eval.mesh.diagonal)),
        inside_fraction: eval.inside.as_ref().and_then(|i| finite(i.fraction)),
        truth: eval.truth.as_ref().map(|t| TruthFigures {
            mean_dist_r: finite(t.mean_dist_r),
            max_dist_r: finite(t.max_dist_r),
            coverage: finite(t.coverage),
            components_match: t.components_match,
            loops_match: t.loops_match,
        }),
        warnings,
    })
}

// ---------------------------------------------------------------------------
// Summaries.

/// One column of the summaries: header, and the cell of a record (`None`
/// for an empty cell).
struct Column {
    name: &'static str,
    /// Shown in summary.md and report.html (the CSV has every column).
    brief: bool,
    cell: fn(&Record) -> Option<String>,
}

fn f3(x: Option<f64>) -> Option<String> {
    x.map(|x| format!("{x:.3}"))
}
fn f4(x: Option<f64>) -> Option<String> {
    x.map(|x| format!("{x:.4}"))
}
fn pct(x: Option<f64>) -> Option<String> {
    x.map(|x| format!("{:.1}", 100.0 * x))
}
fn yn(b: bool) -> String {
    if b { "yes" } else { "no" }.into()
}
fn res(r: &Record) -> Option<&MeshResult> {
    r.result.as_ref()
}
fn truth(r: &Record) -> Option<&TruthFigures> {
    res(r).and_then(|m| m.truth.as_ref())
}

const COLUMNS: &[Column] = &[
    Column { name: "mesh", brief: true, cell: |r| Some(r.mesh.clone()) },
    Column { name: "status", brief: true, cell: |r| Some(r.status.clone()) },
    Column { name: "error", brief: false, cell: |r| r.error.clone() },
    Column { name: "vertices", brief: true, cell: |r| res(r).map(|m| m.vertices.to_string()) },
    Column { name: "triangles", brief: false, cell: |r| res(r).map(|m| m.triangles.to_string()) },
    Column { name: "constraints", brief: true, cell: |r| res(r).map(|m| m.constraints.to_string()) },
    Column { name: "solver", brief: true, cell: |r| res(r).map(|m| m.solver.clone()) },
    Column { name: "rbf_radius", brief: true, cell: |r| f4(res(r).map(|m| m.rbf_radius)) },
    Column { name: "t_constraints_s", brief: false, cell: |r| f3(res(r).map(|m| m.timings.constraints)) },
    Column { name: "t_rbf_radius_s", brief: false, cell: |r| f3(res(r).map(|m| m.timings.rbf_radius)) },
    Column { name: "t_construction_s", brief: true, cell: |r| f3(res(r).map(|m| m.timings.construction)) },
    Column { name: "t_shrinking_s", brief: true, cell: |r| f3(res(r).map(|m| m.timings.shrinking)) },
    Column { name: "t_skeleton_s", brief: true, cell: |r| f3(res(r).map(|m| m.timings.skeleton_construction)) },
    Column { name: "t_total_s", brief: true, cell: |r| f3(res(r).map(|m| m.timings.total)) },
    Column { name: "wall_s", brief: false, cell: |r| Some(format!("{:.3}", r.wall_seconds)) },
    Column {
        name: "peak_rss_mib",
        brief: true,
        cell: |r| res(r).and_then(|m| m.peak_rss_kib).map(|k| format!("{:.1}", k as f64 / 1024.0)),
    },
    Column { name: "nodes", brief: false, cell: |r| res(r).map(|m| m.nodes.to_string()) },
    Column { name: "edges", brief: false, cell: |r| res(r).map(|m| m.edges.to_string()) },
    Column { name: "components", brief: true, cell: |r| res(r).map(|m| m.components.to_string()) },
    Column { name: "mesh_components", brief: true, cell: |r| res(r).map(|m| m.mesh_components.to_string()) },
    Column { name: "loops", brief: true, cell: |r| res(r).map(|m| m.loops.to_string()) },
    Column { name: "mesh_genus", brief: true, cell: |r| res(r).map(|m| m.mesh_genus.to_string()) },
    Column { name: "mesh_closed", brief: false, cell: |r| res(r).map(|m| yn(m.mesh_closed)) },
    Column { name: "components_match", brief: false, cell: |r| res(r).map(|m| yn(m.components_match)) },
    Column { name: "loops_match", brief: false, cell: |r| res(r).map(|m| yn(m.loops_match)) },
    Column { name: "deviation", brief: true, cell: |r| f4(res(r).and_then(|m| m.deviation)) },
    Column { name: "rms_e", brief: false, cell: |r| f4(res(r).and_then(|m| m.rms_e)) },
    Column { name: "mean_rho_rel", brief: false, cell: |r| f4(res(r).and_then(|m| m.mean_rho_rel)) },
    Column { name: "inside_pct", brief: true, cell: |r| pct(res(r).and_then(|m| m.inside_fraction)) },
    Column { name: "truth_mean_dist_r", brief: true, cell: |r| f4(truth(r).and_then(|t| t.mean_dist_r)) },
    Column { name: "truth_max_dist_r", brief: false, cell: |r| f4(truth(r).and_then(|t| t.max_dist_r)) },
    Column { name: "truth_coverage_pct", brief: true, cell: |r| pct(truth(r).and_then(|t| t.coverage)) },
    Column {
        name: "truth_components_match",
        brief: false,
        cell: |r| truth(r).and_then(|t| t.components_match).map(yn),
    },
    Column { name: "truth_loops_match", brief: false, cell: |r| truth(r).and_then(|t| t.loops_match).map(yn) },
    Column { name: "warnings", brief: false, cell: |r| res(r).map(|m| m.warnings.join("; ")) },
];

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `summary.csv`: one row per record, every column.
pub fn summary_csv(records: &[Record]) -> String {
    let mut s = COLUMNS.iter().map(|c| c.name).collect::<Vec<_>>().join(",");
    s.push('\n');
    for r in records {
        let row: Vec<String> = COLUMNS.iter().map(|c| csv_field(&(c.cell)(r).unwrap_or_default())).collect();
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// `summary.md`: the brief columns as a table, then the failures with
/// their errors.
pub fn summary_md(records: &[Record]) -> String {
    let cols: Vec<&Column> = COLUMNS.iter().filter(|c| c.brief).collect();
    let n_ok = records.iter().filter(|r| r.ok()).count();
    let mut s = format!("# Dataset run\n\n{} meshes: {} ok, {} failed.\n\n", records.len(), n_ok, records.len() - n_ok);
    let _ = writeln!(s, "| {} |", cols.iter().map(|c| c.name).collect::<Vec<_>>().join(" | "));
    let _ = writeln!(s, "|{}", cols.iter().map(|_| "---|").collect::<String>());
    for r in records {
        let cells: Vec<String> = cols.iter().map(|c| md_cell(&(c.cell)(r).unwrap_or_else(|| "-".into()))).collect();
        let _ = writeln!(s, "| {} |", cells.join(" | "));
    }
    let failures: Vec<&Record> = records.iter().filter(|r| !r.ok()).collect();
    if !failures.is_empty() {
        s.push_str("\n## Failures\n\n");
        for r in failures {
            let _ = writeln!(s, "- `{}`: {}", r.mesh, md_cell(r.error.as_deref().unwrap_or("unknown error")));
        }
    }
    s.push_str(
        "\nTimes in seconds (the pipeline's stages); peak memory is the child process's VmHWM; deviation is \
         Appendix B's sqrt(mean((e-1)^2)); inside is the percentage of skeleton points inside the mesh; truth \
         columns compare with `<name>.truth.json` when present (distance over local radius, coverage within \
         half a radius).\n",
    );
    s
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Escapes a file name for a relative URL: the stem can hold spaces or `#`.
fn url_escape(s: &str) -> String {
    let mut o = String::new();
    for b in s.bytes() {
        if b.is_ascii_alphanumeric() || b"-_.~".contains(&b) {
            o.push(b as char);
        } else {
            let _ = write!(o, "%{b:02X}");
        }
    }
    o
}

const SORT_JS: &str = r#"
for (const th of document.querySelectorAll('th')) {
  th.addEventListener('click', () => {
    const col = th.cellIndex, body = th.closest('table').tBodies[0];
    const asc = th.dataset.dir !== 'asc';
    for (const h of th.parentNode.cells) delete h.dataset.dir;
    th.dataset.dir = asc ? 'asc' : 'desc';
    const key = r => { const t = r.cells[col].dataset.v; return t === '' ? null : (isNaN(Number(t)) ? t : Number(t)); };
    const rows = [...body.rows].sort((a, b) => {
      const x = key(a), y = key(b);
      if (x === null || y === null) return (x === null) - (y === null);
      const c = (typeof x === 'number' && typeof y === 'number') ? x - y : String(x).localeCompare(String(y));
      return asc ? c : -c;
    });
    for (const r of rows) body.appendChild(r);
  });
}
"#;

/// `report.html`: the brief columns, sortable by clicking a header, each
/// mesh's picture beside its row (relative links to the PNGs next to the
/// page), no external resources.
pub fn report_html(records: &[Record]) -> String {
    let cols: Vec<&Column> = COLUMNS.iter().filter(|c| c.brief).collect();
    let n_ok = records.iter().filter(|r| r.ok()).count();
    let mut s = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>rbfskel dataset run</title>\n<style>\n\
         body{font-family:sans-serif;margin:1.5em}table{border-collapse:collapse}\n\
         th,td{border:1px solid #ccc;padding:3px 6px;text-align:right;vertical-align:middle}\n\
         td:first-child,td:nth-child(2),td:nth-child(3){text-align:left}\n\
         th{background:#eee;cursor:pointer;position:sticky;top:0;user-select:none}\n\
         th[data-dir=asc]::after{content:' \\25B2'}th[data-dir=desc]::after{content:' \\25BC'}\n\
         tr.failed td{background:#fdd}img{width:160px;height:160px;display:block}\n</style></head><body>\n",
    );
    let _ = writeln!(
        s,
        "<h1>Dataset run</h1>\n<p>{} meshes: {} ok, {} failed. Click a header to sort.</p>",
        records.len(),
        n_ok,
        records.len() - n_ok
    );
    s.push_str("<table><thead><tr><th>picture</th>");
    for c in &cols {
        let _ = write!(s, "<th>{}</th>", html_escape(c.name));
    }
    s.push_str("<th>error</th></tr></thead><tbody>\n");
    for r in records {
        let _ = write!(s, "<tr{}>", if r.ok() { "" } else { " class=\"failed\"" });
        let png = format!("{}.png", r.stem);
        if r.ok() {
            let u = url_escape(&png);
            let _ = write!(s, "<td data-v=\"\"><a href=\"{u}\"><img src=\"{u}\" loading=\"lazy\" alt=\"\"></a></td>");
        } else {
            s.push_str("<td data-v=\"\"></td>");
        }
        for c in &cols {
            let v = (c.cell)(r).unwrap_or_default();
            let e = html_escape(&v);
            let _ = write!(s, "<td data-v=\"{e}\">{}</td>", if v.is_empty() { "-" } else { &e });
        }
        let err = html_escape(r.error.as_deref().unwrap_or(""));
        let _ = write!(s, "<td data-v=\"{err}\">{err}</td>");
        s.push_str("</tr>\n");
    }
    s.push_str("</tbody></table>\n<p>Times in seconds; peak memory in MiB (the child process's VmHWM).</p>\n<script>");
    s.push_str(SORT_JS);
    s.push_str("</script>\n</body></html>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stems_are_unique_and_short_where_possible() {
        let rels = ["a.off", "b/a.off", "b/a.obj", "c.stl", "d/e/f.ply"];
        assert_eq!(unique_stems(&rels), ["a", "b__a_off", "b__a_obj", "c", "f"]);
        assert_eq!(unique_stems(&["x/m.off", "y/m.off"]), ["x__m", "y__m"]);
    }

    #[test]
    fn shards_parse() {
        assert_eq!(parse_shard("0/2"), Some((0, 2)));
        assert_eq!(parse_shard("1/2"), Some((1, 2)));
        assert_eq!(parse_shard("2/2"), None);
        assert_eq!(parse_shard("0/0"), None);
        assert_eq!(parse_shard("x"), None);
    }

    #[test]
    fn csv_quotes_only_when_needed() {
        assert_eq!(csv_field("plain"), "plain");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
    }

    #[test]
    fn find_meshes_skips_outdir_hidden_and_other_files() {
        let dir = std::env::temp_dir().join(format!("xtask-find-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        for p in ["m.off", "sub/n.OBJ", "sub/.hidden.off", "notes.txt", "m.truth.json", "out/skel.obj"] {
            let p = dir.join(p);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(&p, "x").unwrap();
        }
        let found = find_meshes(&dir, Some(&dir.join("out"))).unwrap();
        let rels: Vec<&str> = found.iter().map(|e| e.rel.as_str()).collect();
        assert_eq!(rels, ["m.off", "sub/n.OBJ"]);
        assert_eq!(found[1].stem, "n");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn record(mesh: &str, ok: bool) -> Record {
        Record {
            version: RECORD_VERSION,
            mesh: mesh.into(),
            stem: mesh.trim_end_matches(".off").into(),
            status: if ok { "ok" } else { "failed" }.into(),
            error: (!ok).then(|| "bad, \"broken\" <file>".into()),
            mesh_bytes: 1,
            mesh_mtime_ns: Some(2),
            wall_seconds: 1.5,
            result: ok.then(|| MeshResult { vertices: 10, deviation: Some(0.25), ..Default::default() }),
        }
    }

    #[test]
    fn summaries_hold_every_record() {
        let recs = [record("a.off", true), record("b.off", false)];
        let csv = summary_csv(&recs);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 3);
        assert!(lines[1].starts_with("a.off,ok,,10,"));
        assert!(lines[2].starts_with("b.off,failed,\"bad, \"\"broken\"\" <file>\","));
        let md = summary_md(&recs);
        assert!(md.contains("| a.off | ok | 10 |") && md.contains("## Failures"));
        let html = report_html(&recs);
        assert!(html.contains("<img src=\"a.png\"") && !html.contains("b.png"));
        assert!(html.contains("&lt;file&gt;") && html.contains("<script>"));
        assert!(!html.contains("http"), "self-contained");
        let back: Record = serde_json::from_str(&serde_json::to_string(&recs[0]).unwrap()).unwrap();
        assert_eq!(back, recs[0]);
    }
}
