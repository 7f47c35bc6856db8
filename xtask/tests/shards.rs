//! Shards of `cargo xtask dataset` run at the same time into one folder,
//! as the jobs of a cluster array would (docs/cluster.md), and one of them
//! killed mid-run and resumed.
#![cfg(unix)]

use std::collections::BTreeMap;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant, SystemTime};

const SHARDS: usize = 3;

/// A fresh folder under the system temp dir, unique per test.
fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("xtask-shards-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Twelve meshes of 2500 vertices (a few tenths of a second each with the
/// scalable solver): the shipped shapes, four of them twice under another
/// name. Their stems, in the sorted order the shards divide.
fn meshes(dir: &Path) -> Vec<String> {
    let shapes = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/shapes");
    let names = ["bent_tube", "capsule", "genus2", "hand", "noisy_quadruped", "octopus", "quadruped", "torus"];
    let mut stems = Vec::new();
    for (i, name) in names.iter().enumerate() {
        for copy in if i < 4 { &["", "_b"][..] } else { &[""][..] } {
            let stem = format!("{name}{copy}");
            std::fs::copy(shapes.join(format!("{name}.off")), dir.join(format!("{stem}.off"))).unwrap();
            stems.push(stem);
        }
    }
    stems.sort();
    stems
}

/// `xtask dataset DIR -o OUT --jobs 1 ...extra`, not yet waited for.
fn dataset(dir: &Path, out: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_xtask"));
    c.arg("dataset").arg(dir).arg("-o").arg(out).args(["--solver", "pou", "--size", "96", "--jobs", "1"]).args(extra);
    c
}

/// `xtask dataset DIR -o OUT --summary-only`, which takes no other option.
fn summary_only(dir: &Path, out: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_xtask"));
    c.arg("dataset").arg(dir).arg("-o").arg(out).arg("--summary-only");
    c
}

fn shard(dir: &Path, out: &Path, i: usize, extra: &[&str]) -> Child {
    dataset(dir, out, &[&["--shard", &format!("{i}/{SHARDS}")], extra].concat())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn finish(c: Child) -> Output {
    let o = c.wait_with_output().unwrap();
    eprintln!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    o
}

fn run(mut c: Command) -> Output {
    finish(c.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap())
}

/// Polls `f` every few milliseconds until it holds; panics after two
/// minutes (a loaded CI machine is slow, but not that slow).
fn wait_for(what: &str, mut f: impl FnMut() -> bool) {
    let t = Instant::now();
    while !f() {
        assert!(t.elapsed() < Duration::from_secs(120), "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn record(out: &Path, stem: &str) -> PathBuf {
    out.join(format!("{stem}.done.json"))
}

/// The summary's mesh column, in its order.
fn summary_meshes(out: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let mut lines = text.lines();
    assert!(lines.next().unwrap().starts_with("mesh,status,"));
    lines
        .map(|l| {
            let mut f = l.split(',');
            let (mesh, status) = (f.next().unwrap(), f.next().unwrap());
            assert_eq!(status, "ok", "{l}");
            mesh.to_string()
        })
        .collect()
}

/// Every mesh is in the summary exactly once, and every record is whole
/// and says ok.
fn check_complete(out: &Path, stems: &[String]) {
    let want: Vec<String> = stems.iter().map(|s| format!("{s}.off")).collect();
    assert_eq!(summary_meshes(out), want, "the summary lists every mesh once");
    for s in stems {
        let text = std::fs::read_to_string(record(out, s)).unwrap();
        let r: serde_json::Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{s}: torn record: {e}"));
        assert_eq!(r["status"], "ok", "{s}: {text}");
        assert_eq!(r["mesh"], format!("{s}.off"));
        for ext in ["obj", "json", "png"] {
            assert!(out.join(format!("{s}.{ext}")).is_file(), "{s}.{ext}");
        }
    }
}

#[test]
fn concurrent_shards_share_one_folder_and_a_killed_shard_resumes() {
    let dir = temp("meshes");
    let stems = meshes(&dir);

    // Three shards at once into one folder: when the last one exits, the
    // summary covers every mesh.
    let together = temp("together");
    let out = together.as_path();
    let children: Vec<Child> = (0..SHARDS).map(|i| shard(&dir, out, i, &[])).collect();
    for c in children {
        assert_eq!(finish(c).status.code(), Some(0));
    }
    check_complete(out, &stems);
    let stray: Vec<_> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect();
    assert!(stray.is_empty(), "temporary files left: {stray:?}");
    // --summary-only rebuilds the same summary and runs nothing.
    std::fs::remove_file(out.join("summary.csv")).unwrap();
    let again = run(summary_only(&dir, out));
    assert_eq!(again.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&again.stdout).contains("12 ok, 0 failed, 0 without a record"));
    check_complete(out, &stems);

    // Again, but shard 0 dies (with its mesh's child, as when a node goes
    // down) once it has recorded its first mesh.
    let out = temp("killed");
    let mine: Vec<&String> = stems.iter().step_by(SHARDS).collect();
    let mut victim = dataset(&dir, &out, &["--shard", &format!("0/{SHARDS}")])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .process_group(0)
        .spawn()
        .unwrap();
    let others: Vec<Child> = (1..SHARDS).map(|i| shard(&dir, &out, i, &[])).collect();
    wait_for("shard 0's first record", || mine.iter().any(|s| record(&out, s).is_file()));
    let killed = Command::new("kill").args(["-KILL", "--", &format!("-{}", victim.id())]).status().unwrap();
    assert!(killed.success());
    let _ = victim.kill();
    victim.wait().unwrap();
    for c in others {
        assert_eq!(finish(c).status.code(), Some(0));
    }
    type Seen = (String, SystemTime);
    let done: BTreeMap<&str, Seen> = mine
        .iter()
        .filter_map(|s| {
            let p = record(&out, s);
            let text = std::fs::read_to_string(&p).ok()?;
            Some((s.as_str(), (text, std::fs::metadata(&p).unwrap().modified().unwrap())))
        })
        .collect();
    assert!(!done.is_empty());
    assert!(done.len() < mine.len(), "shard 0 finished before it could be killed; the test needs slower meshes");
    let left = mine.len() - done.len();
    let summary = run(summary_only(&dir, &out));
    assert_eq!(summary.status.code(), Some(1), "meshes are missing");
    assert!(String::from_utf8_lossy(&summary.stdout).contains(&format!("{left} without a record")));

    let resumed = run(dataset(&dir, &out, &["--shard", &format!("0/{SHARDS}"), "--resume"]));
    assert_eq!(resumed.status.code(), Some(0));
    let stdout = String::from_utf8_lossy(&resumed.stdout);
    assert!(stdout.contains(&format!("{left} ok, 0 failed, {} skipped", done.len())), "{stdout}");
    for (s, (text, mtime)) in &done {
        let p = record(&out, s);
        assert_eq!(&std::fs::read_to_string(&p).unwrap(), text, "{s} was redone");
        assert_eq!(&std::fs::metadata(&p).unwrap().modified().unwrap(), mtime, "{s} was redone");
    }
    check_complete(&out, &stems);

    for d in [&dir, &out, &together] {
        std::fs::remove_dir_all(d).unwrap();
    }
}
