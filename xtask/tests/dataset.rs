//! `cargo xtask dataset` end to end on shipped shapes (scalable solver,
//! small pictures, so each mesh takes about a second).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn shapes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/shapes")
}

/// A fresh folder under the system temp dir, unique per test.
fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("xtask-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn copy_shape(name: &str, to: &Path) {
    for f in [format!("{name}.off"), format!("{name}.truth.json")] {
        std::fs::copy(shapes().join(&f), to.join(&f)).unwrap();
    }
}

fn dataset(dir: &Path, out: &Path, extra: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .arg("dataset")
        .arg(dir)
        .arg("-o")
        .arg(out)
        .args(["--solver", "pou", "--size", "160"])
        .args(extra)
        .output()
        .unwrap();
    eprintln!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    out
}

/// The summary rows as (mesh, status, error) plus the header.
fn summary(out: &Path) -> Vec<(String, String, String)> {
    let text = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let mut lines = text.lines();
    assert!(lines.next().unwrap().starts_with("mesh,status,error,"));
    lines
        .map(|l| {
            // Mesh names here have no commas; an error may, quoted.
            let mut f = l.splitn(3, ',');
            let (m, s, rest) = (f.next().unwrap(), f.next().unwrap(), f.next().unwrap_or(""));
            let err = if let Some(q) = rest.strip_prefix('"') {
                q.split("\",").next().unwrap()
            } else {
                rest.split(',').next().unwrap()
            };
            (m.to_string(), s.to_string(), err.to_string())
        })
        .collect()
}

#[test]
fn a_corrupt_mesh_gives_one_failure_row_and_exit_code_1() {
    let dir = temp("corrupt");
    let out = dir.join("out");
    copy_shape("capsule", &dir);
    copy_shape("torus", &dir);
    std::fs::write(dir.join("broken.off"), "OFF\n3 1 0\n0 0 0\n1 0\n").unwrap();
    let run = dataset(&dir, &out, &["--jobs", "2"]);
    assert_eq!(run.status.code(), Some(1), "some mesh failed");
    let rows = summary(&out);
    assert_eq!(rows.len(), 3, "{rows:?}");
    let failed: Vec<_> = rows.iter().filter(|r| r.1 == "failed").collect();
    assert_eq!(failed.len(), 1, "{rows:?}");
    assert_eq!(failed[0].0, "broken.off");
    assert!(failed[0].2.contains("broken.off") && !failed[0].2.is_empty(), "the error: {:?}", failed[0].2);
    for ok in ["capsule", "torus"] {
        assert!(rows.iter().any(|r| r.0 == format!("{ok}.off") && r.1 == "ok"), "{ok}: {rows:?}");
        for ext in ["obj", "json", "png", "done.json"] {
            assert!(out.join(format!("{ok}.{ext}")).is_file(), "{ok}.{ext}");
        }
        // The skeleton JSON carries the run's report and its evaluation.
        let (_, meta) = rbfskel_skeleton::io::read_with_meta(&out.join(format!("{ok}.json"))).unwrap();
        assert!(meta["report"]["timings"]["total"].is_number() && meta["eval"]["truth"].is_object());
    }
    assert!(!out.join("broken.obj").exists() && out.join("broken.done.json").is_file());
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("<img src=\"capsule.png\"") && html.contains("<script>"));
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("## Failures") && md.contains("broken.off"));
    // No temporary files are left behind.
    let stray: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect();
    assert!(stray.is_empty(), "{stray:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn resume_redoes_only_the_unfinished_mesh() {
    let dir = temp("resume");
    let out = temp("resume-out");
    copy_shape("capsule", &dir);
    copy_shape("torus", &dir);
    let first = dataset(&dir, &out, &[]);
    assert_eq!(first.status.code(), Some(0));
    let mtime = |p: &Path| std::fs::metadata(p).unwrap().modified().unwrap();
    let capsule_done = out.join("capsule.done.json");
    let before = mtime(&capsule_done);
    // An interrupted run: the torus's picture and record never got written.
    std::fs::remove_file(out.join("torus.png")).unwrap();
    std::fs::remove_file(out.join("torus.done.json")).unwrap();
    std::fs::remove_file(out.join("summary.csv")).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(20));

    let second = dataset(&dir, &out, &["--resume"]);
    assert_eq!(second.status.code(), Some(0));
    let stdout = String::from_utf8_lossy(&second.stdout);
    assert!(stdout.contains("1 ok, 0 failed, 1 skipped"), "{stdout}");
    assert_eq!(mtime(&capsule_done), before, "the finished mesh is not redone");
    assert!(out.join("torus.png").is_file() && out.join("torus.done.json").is_file());
    let rows = summary(&out);
    assert_eq!(
        rows.iter().map(|r| (r.0.as_str(), r.1.as_str())).collect::<Vec<_>>(),
        [("capsule.off", "ok"), ("torus.off", "ok")]
    );

    // A shard takes every other mesh of the sorted list.
    let third = dataset(&dir, &out, &["--resume", "--shard", "1/2"]);
    assert!(String::from_utf8_lossy(&third.stdout).contains("1 meshes: 0 ok, 0 failed, 1 skipped"));

    // Comparing a run with itself finds nothing worse.
    let cmp = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .arg("compare")
        .arg(&out)
        .arg(&out)
        .arg("--fail-on-worse")
        .output()
        .unwrap();
    assert_eq!(cmp.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&cmp.stdout).contains("no mesh got worse"));
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
}
