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
//!
//! This module is the orchestration; [`args`] parses the command line,
//! [`discover`] finds the meshes, `child` runs one in a child process and
//! `one` is what that child does, [`record`] is the per-mesh record and
//! [`summary`] writes the summaries.

pub mod args;
mod child;
pub mod discover;
mod one;
pub mod record;
pub mod summary;

pub use args::{DatasetArgs, OneArgs};
pub use one::run_one;

use anyhow::Context;
use discover::Entry;
use indicatif::{ProgressBar, ProgressStyle};
use record::{read_record, Record};
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;

/// Memory assumed per running mesh when choosing the default `--jobs`: the
/// dense solver's matrix at its `auto` limit is 0.3 GB, and scans of a few
/// hundred thousand vertices with the scalable field stay well under 2 GiB.
const MEMORY_PER_JOB: u64 = 2 << 30;

fn write_text(path: &Path, text: &str) -> anyhow::Result<()> {
    rbfskel_mesh::write_atomic(path, |w| w.write_all(text.as_bytes()))
        .with_context(|| format!("writing {}", path.display()))
}

/// [`write_text`] for a file that processes on other machines may be
/// writing at the same moment (the summaries, by concurrent shards into a
/// shared OUTDIR): the temporary name also carries the host name and the
/// time, since process ids repeat across machines (every pod of a
/// Kubernetes job may be pid 1).
fn write_shared(path: &Path, text: &str) -> anyhow::Result<()> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::env::var("HOSTNAME"))
        .unwrap_or_default()
        .trim()
        .replace(|c: char| !c.is_ascii_alphanumeric() && c != '-', "_");
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
    let tmp = path.with_file_name(format!(".{name}.tmp-{host}-{}-{nanos}", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(text.as_bytes())?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.with_context(|| format!("writing {}", path.display()))
}

/// Rebuilds summary.csv, summary.md and report.html from the records of
/// `all` in `out`; the records summarised.
///
/// Shards running at the same time into one OUTDIR each do this at their
/// end, and one could replace a newer summary with its older view. So the
/// records are read again after writing, and the summaries rewritten until
/// no record changed in between: the last shard to write then leaves a
/// summary of every record there is.
fn write_summaries(all: &[Entry], out: &Path) -> anyhow::Result<Vec<Record>> {
    let read = || -> anyhow::Result<(Vec<Record>, String)> {
        let records: Vec<Record> = all.iter().filter_map(|e| read_record(&e.record_path(out))).collect();
        let csv = summary::summary_csv(&records)?;
        Ok((records, csv))
    };
    let (mut records, mut csv) = read()?;
    for _ in 0..100 {
        write_shared(&out.join("summary.csv"), &csv)?;
        write_shared(&out.join("summary.md"), &summary::summary_md(&records))?;
        write_shared(&out.join("report.html"), &summary::report_html(&records))?;
        let (again, again_csv) = read()?;
        if again_csv == csv {
            break;
        }
        (records, csv) = (again, again_csv);
    }
    Ok(records)
}

/// `--summary-only`: the summaries rebuilt, nothing run; `Ok(true)` when
/// every mesh of DIR has an ok record.
fn summary_only(o: &DatasetArgs) -> anyhow::Result<bool> {
    anyhow::ensure!(o.out.is_dir(), "{}: not a directory", o.out.display());
    let all = discover::find_meshes(&o.dir, Some(&o.out))?;
    let records = write_summaries(&all, &o.out)?;
    let ok = records.iter().filter(|r| r.ok()).count();
    let recorded: std::collections::HashSet<&str> = records.iter().map(|r| r.stem.as_str()).collect();
    let missing: Vec<&str> =
        all.iter().filter(|e| !recorded.contains(e.stem.as_str())).map(|e| e.rel.as_str()).collect();
    println!(
        "{} meshes in {}: {ok} ok, {} failed, {} without a record; summary in {}",
        all.len(),
        o.dir.display(),
        records.len() - ok,
        missing.len(),
        o.out.join("summary.csv").display()
    );
    if !missing.is_empty() {
        const SHOWN: usize = 20;
        let more = if missing.len() > SHOWN { format!(" and {} more", missing.len() - SHOWN) } else { String::new() };
        println!("no record yet: {}{more}", missing[..missing.len().min(SHOWN)].join(", "));
    }
    Ok(ok == all.len())
}

/// Whether `e` is finished: an ok record of this format version for the
/// same mesh file, and all its outputs present.
fn is_done(out: &Path, e: &Entry) -> bool {
    let Some(r) = read_record(&e.record_path(out)) else {
        return false;
    };
    let (bytes, mtime) = e.stamp();
    r.ok()
        && r.mesh == e.rel
        && r.mesh_bytes == bytes
        && r.mesh_mtime_ns == mtime
        && e.outputs(out).iter().all(|p| p.is_file())
}

/// `--jobs`, or 2 (fewer if memory is short); never more than `todo`.
fn job_count(jobs: Option<usize>, todo: usize) -> usize {
    let jobs = jobs.unwrap_or_else(|| {
        let by_memory =
            rbfskel_pipeline::system::available_memory_bytes().map_or(2, |m| (m / MEMORY_PER_JOB).max(1) as usize);
        if by_memory < 2 {
            eprintln!(
                "note: running one mesh at a time: less than {} GiB of memory is free",
                2 * (MEMORY_PER_JOB >> 30)
            );
        }
        2.min(by_memory)
    });
    jobs.min(todo.max(1))
}

/// Runs the `dataset` command; `Ok(true)` when every mesh of the run
/// succeeded.
pub fn run(o: &DatasetArgs) -> anyhow::Result<bool> {
    if o.summary_only {
        return summary_only(o);
    }
    std::fs::create_dir_all(&o.out).with_context(|| format!("creating {}", o.out.display()))?;
    let all = discover::find_meshes(&o.dir, Some(&o.out))?;
    let (shard, shards) = o.shard;
    let selected: Vec<&Entry> = all.iter().enumerate().filter(|(i, _)| i % shards == shard).map(|(_, e)| e).collect();
    let (skipped, todo): (Vec<&Entry>, Vec<&Entry>) = selected.iter().partition(|e| o.resume && is_done(&o.out, e));
    let jobs = job_count(o.jobs, todo.len());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = (cores / jobs).max(1);
    println!(
        "{} meshes in {}{}: {} to run, {} already done; {} at a time, {} thread(s) each",
        selected.len(),
        o.dir.display(),
        if shards > 1 { format!(" (shard {shard}/{shards})") } else { String::new() },
        todo.len(),
        skipped.len(),
        jobs,
        threads
    );
    let (ok, failed) = run_all(&todo, o, jobs, threads)?;

    let records = write_summaries(&all, &o.out)?;
    println!(
        "{} meshes: {ok} ok, {failed} failed, {} skipped; summary of {} meshes in {}",
        selected.len(),
        skipped.len(),
        records.len(),
        o.out.join("summary.csv").display()
    );
    Ok(failed == 0)
}

/// Runs `todo`, `jobs` children at a time, writing each record as it
/// comes and printing its line; the counts of ok and failed meshes.
fn run_all(todo: &[&Entry], o: &DatasetArgs, jobs: usize, threads: usize) -> anyhow::Result<(usize, usize)> {
    let exe = std::env::current_exe().context("finding the xtask binary to run meshes in")?;
    let bar = ProgressBar::new(todo.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} meshes {elapsed_precise} eta {eta} {msg}")
            .expect("static template")
            .progress_chars("=> "),
    );
    let next = AtomicUsize::new(0);
    let (tx, rx) = mpsc::channel::<Record>();
    let (mut ok, mut failed) = (0, 0);
    std::thread::scope(|s| -> anyhow::Result<()> {
        let mut workers = Vec::new();
        for _ in 0..jobs {
            let tx = tx.clone();
            let (next, exe) = (&next, &exe);
            workers.push(s.spawn(move || -> anyhow::Result<()> {
                while let Some(e) = todo.get(next.fetch_add(1, Ordering::SeqCst)) {
                    // Even a mesh that could not be started is a row, not the
                    // end of the run.
                    let rec = child::run_child(exe, e, o, threads)
                        .unwrap_or_else(|err| Record::new(e, e.stamp(), Some(child::first_line(&format!("{err:#}")))));
                    write_text(&e.record_path(&o.out), &serde_json::to_string_pretty(&rec)?)?;
                    if tx.send(rec).is_err() {
                        break;
                    }
                }
                Ok(())
            }));
        }
        drop(tx);
        for rec in rx {
            bar.inc(1);
            if rec.ok() {
                ok += 1;
            } else {
                failed += 1;
            }
            bar.suspend(|| println!("{}", mesh_line(&rec)));
        }
        for w in workers {
            w.join().map_err(|_| anyhow::anyhow!("a worker thread panicked"))??;
        }
        Ok(())
    })?;
    bar.finish_and_clear();
    Ok((ok, failed))
}

/// The line printed when a mesh finishes.
fn mesh_line(r: &Record) -> String {
    if !r.ok() {
        return format!("failed  {}: {}", r.mesh, r.error.as_deref().unwrap_or("unknown error"));
    }
    format!(
        "ok      {}  {} vertices  {:.1} s  {} MiB  deviation {}  inside {}",
        r.mesh,
        r.vertices().map_or("?".into(), |v| v.to_string()),
        r.wall_seconds,
        r.peak_rss_kib.map_or("?".into(), |k| (k / 1024).to_string()),
        r.deviation().map_or("-".into(), |d| format!("{d:.3}")),
        r.inside_fraction().map_or("-".into(), |f| format!("{:.1}%", 100.0 * f)),
    )
}
