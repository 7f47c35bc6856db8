//! Running one mesh in a child process (`xtask dataset-one`) and turning
//! what it printed, or how it died, into a [`Record`].

use super::args::{solver_name, DatasetArgs};
use super::discover::Entry;
use super::one::ChildOutput;
use super::record::Record;
use anyhow::Context;
use std::io::Read;
use std::path::Path;
use std::process::{Command, ExitStatus, Stdio};
use std::thread::JoinHandle;
use std::time::Instant;
use wait_timeout::ChildExt;

/// Runs `e` in a child of `exe` with `threads` rayon threads, under the
/// run's `--timeout`. An `Err` is a child that could not be started.
pub fn run_child(exe: &Path, e: &Entry, o: &DatasetArgs, threads: usize) -> anyhow::Result<Record> {
    // Stale outputs of an earlier run would sit beside this run's failure,
    // or pass for a finished mesh after an interruption.
    for p in e.outputs(&o.out).iter().chain([&e.record_path(&o.out)]) {
        match std::fs::remove_file(p) {
            Ok(()) => {}
            Err(err) if err.kind() == std::io::ErrorKind::NotFound => {}
            Err(err) => return Err(err).with_context(|| format!("removing {}", p.display())),
        }
    }
    let stamp = e.stamp();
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
    let out_t = drain(child.stdout.take());
    let err_t = drain(child.stderr.take());
    let (status, timed_out) = match o.timeout {
        None => (child.wait()?, false),
        Some(limit) => match child.wait_timeout(limit)? {
            Some(status) => (status, false),
            None => {
                let _ = child.kill();
                (child.wait()?, true)
            }
        },
    };
    let wall_seconds = t.elapsed().as_secs_f64();
    let stdout = out_t.join().unwrap_or_default();
    let stderr = err_t.join().unwrap_or_default();
    let parsed = stdout.lines().rev().find(|l| !l.trim().is_empty()).and_then(|l| serde_json::from_str(l).ok());
    let error = match &parsed {
        _ if timed_out => Some(format!("timed out after {wall_seconds:.0} s")),
        Some(ChildOutput::Ok(_)) if status.success() => None,
        Some(ChildOutput::Error(msg)) => Some(first_line(msg)),
        _ => {
            let why = describe_exit(status);
            let tail = stderr.lines().rev().map(str::trim).find(|l| !l.is_empty());
            Some(tail.map_or(why.clone(), |t| format!("{why}: {t}")))
        }
    };
    let mut rec = Record::new(e, stamp, error);
    rec.wall_seconds = wall_seconds;
    if let (true, Some(ChildOutput::Ok(m))) = (rec.ok(), parsed) {
        rec.peak_rss_kib = m.peak_rss_kib;
        rec.warnings = m.warnings;
        rec.report = Some(m.report);
        rec.eval = Some(m.eval);
    }
    Ok(rec)
}

/// A thread reading a child's pipe to its end.
fn drain(pipe: Option<impl Read + Send + 'static>) -> JoinHandle<String> {
    std::thread::spawn(move || {
        let mut s = String::new();
        if let Some(mut r) = pipe {
            let _ = r.read_to_string(&mut s);
        }
        s
    })
}

/// The first line of an error message, which is what a table cell can hold.
pub fn first_line(s: &str) -> String {
    s.lines().map(str::trim).find(|l| !l.is_empty()).unwrap_or("unknown error").to_string()
}

fn describe_exit(status: ExitStatus) -> String {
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
