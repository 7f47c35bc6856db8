//! The command line's exit codes and error messages: 0 on success, 2 on bad
//! input or usage, 1 on a runtime failure, each failure with a one-line
//! message on stderr naming the file (or the flag) at fault.

mod support;

use std::path::Path;
use std::process::{Command, Output};
use support::{shape_path, TempDir};

/// Runs the binary with `args`.
fn rbfskel(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rbfskel")).args(args).output().expect("the binary runs")
}

/// `rbfskel --quiet skeleton INPUT -o OUTPUT EXTRA...`.
fn skeleton(input: &Path, output: &Path, extra: &[&str]) -> Output {
    let mut args: Vec<&std::ffi::OsStr> = vec!["--quiet".as_ref(), "skeleton".as_ref(), input.as_os_str()];
    args.extend(["-o".as_ref(), output.as_os_str()]);
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    rbfskel(&args)
}

/// Asserts the exit code and a single stderr line containing every word.
fn assert_fails(out: &Output, code: i32, words: &[&str]) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(code), "stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "expected one line on stderr, got: {err:?}");
    for w in words {
        assert!(err.contains(w), "{w:?} not in {err:?}");
    }
    err
}

#[test]
fn cli_exit_code_0_on_success() {
    let dir = TempDir::new("cli");
    let out_path = dir.join("capsule.obj");
    let out = skeleton(&shape_path("capsule"), &out_path, &["--solver", "pou"]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::metadata(&out_path).expect("output written").len() > 0);
    assert_eq!(dir.files(), ["capsule.obj"], "nothing but the output is left behind");
}

#[test]
fn cli_exit_code_2_on_missing_input() {
    let dir = TempDir::new("cli");
    let input = dir.join("no-such-mesh.off");
    let out = skeleton(&input, &dir.join("s.obj"), &[]);
    assert_fails(&out, 2, &["no-such-mesh.off", "not found"]);
}

#[test]
fn cli_exit_code_2_on_empty_input() {
    let dir = TempDir::new("cli");
    let input = dir.join("empty.obj");
    std::fs::write(&input, b"").expect("writes");
    let out = skeleton(&input, &dir.join("s.obj"), &[]);
    assert_fails(&out, 2, &["empty.obj", "empty"]);
}

#[test]
fn cli_exit_code_2_on_malformed_input() {
    let dir = TempDir::new("cli");
    let input = dir.join("bad.off");
    std::fs::write(&input, "OFF\n3 1 0\n0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n").expect("writes");
    let out = skeleton(&input, &dir.join("s.obj"), &[]);
    assert_fails(&out, 2, &["bad.off", "line 4"]);
}

#[test]
fn cli_exit_code_2_on_unknown_input_extension() {
    let dir = TempDir::new("cli");
    let input = dir.join("mesh.xyz");
    std::fs::write(&input, "1 2 3\n").expect("writes");
    let out = skeleton(&input, &dir.join("s.obj"), &[]);
    assert_fails(&out, 2, &["mesh.xyz", "extension"]);
}

#[test]
fn cli_exit_code_2_on_bad_flag_value() {
    let dir = TempDir::new("cli");
    let out = skeleton(&shape_path("capsule"), &dir.join("s.obj"), &["--lambda-surf", "0"]);
    assert_fails(&out, 2, &["--lambda-surf"]);
    assert!(dir.files().is_empty());
    // An unparsable size is refused by the argument parser, also with 2.
    let out = skeleton(&shape_path("capsule"), &dir.join("s.obj"), &["--max-memory", "lots"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--max-memory"));
}

#[test]
fn cli_exit_code_2_on_an_open_sheet() {
    // A flat square sheet of 40×40 cells: a surface that bounds nothing.
    let dir = TempDir::new("cli");
    let n = 40;
    let mut off = format!("OFF\n{} {} 0\n", (n + 1) * (n + 1), 2 * n * n);
    for j in 0..=n {
        for i in 0..=n {
            off += &format!("{} {} 0\n", i as f64 / n as f64, j as f64 / n as f64);
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            off += &format!("3 {} {} {}\n3 {} {} {}\n", a, a + 1, a + n + 2, a, a + n + 2, a + n + 1);
        }
    }
    let input = dir.join("sheet.off");
    std::fs::write(&input, off).expect("writes");
    let out = skeleton(&input, &dir.join("s.obj"), &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    let last = err.trim_end().lines().last().unwrap_or_default();
    assert!(
        last.starts_with("rbfskel: error:") && last.contains("sheet.off") && last.contains("encloses no volume"),
        "{err}"
    );
    assert_eq!(dir.files(), ["sheet.off"], "no output for a refused input");
}

#[test]
fn cli_exit_code_1_on_runtime_failure() {
    let dir = TempDir::new("cli");
    let out = skeleton(&shape_path("capsule"), &dir.join("s.json"), &["--solver", "dense", "--max-memory", "1MB"]);
    let err = assert_fails(&out, 1, &["capsule.off", "dense", "--max-memory", "--solver pou"]);
    assert!(err.contains("5000 constraints"), "{err}");
}

#[test]
fn cli_max_memory_lets_auto_fall_back_to_the_scalable_solver() {
    // Under 64 MiB the 200 MiB matrix is not kept: `auto` keeps the paper's
    // field, its products summed without it, and says nothing.
    let dir = TempDir::new("cli");
    let out = skeleton(&shape_path("capsule"), &dir.join("m.json"), &["--max-memory", "64MiB"]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("m.json")).expect("written")).expect("json");
    assert_eq!(v["meta"]["report"]["fit"]["solver"], "fmm");
    assert_eq!(v["meta"]["report"]["fit"]["details"]["stored"], false);
    assert_eq!(v["meta"]["warnings"].as_array().map(Vec::len), Some(0));
    // Under 24 MiB not even the solver's blocks fit: `auto` takes pou.
    let out = skeleton(&shape_path("capsule"), &dir.join("s.json"), &["--max-memory", "24MiB"]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("s.json")).expect("written")).expect("json");
    assert_eq!(v["meta"]["report"]["fit"]["solver"], "pou");
    assert_eq!(v["meta"]["params"]["max_memory_bytes"], 24 << 20);
    // Not silently: a warning on stderr despite --quiet, in the JSON, and
    // a failure under --strict, which then writes nothing.
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("warning") && err.contains("memory limit"), "{err}");
    let warnings = v["meta"]["warnings"].as_array().expect("warnings listed");
    assert!(warnings.iter().any(|w| w.as_str().is_some_and(|w| w.contains("memory limit"))), "{warnings:?}");
    let strict = dir.join("strict.json");
    let out = skeleton(&shape_path("capsule"), &strict, &["--max-memory", "24MiB", "--strict"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--strict"));
    assert!(!strict.exists());
}

#[test]
fn cli_failed_run_leaves_no_output_and_no_temp_file() {
    let dir = TempDir::new("cli");
    // Stopped before fitting.
    let out = skeleton(&shape_path("capsule"), &dir.join("s.json"), &["--solver", "dense", "--max-memory", "1MB"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(dir.files().is_empty(), "left behind: {:?}", dir.files());
    // Refused by --strict: SWC cuts the torus's loop, a warning. A previous
    // file of that name stays as it was; without --strict it is replaced
    // by the spanning tree.
    let swc = dir.join("torus.swc");
    std::fs::write(&swc, "old").expect("writes");
    let out = skeleton(&shape_path("torus"), &swc, &["--solver", "pou", "--strict"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("loop edge(s) cut"));
    assert_eq!(dir.files(), ["torus.swc"], "no temporary file is left");
    assert_eq!(std::fs::read_to_string(&swc).expect("reads"), "old");
    let out = skeleton(&shape_path("torus"), &swc, &["--solver", "pou"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(std::fs::read_to_string(&swc).expect("reads").contains("# cut: 1 loop edge"));
}

#[test]
fn cli_refuses_an_unusable_output_before_any_work() {
    let dir = TempDir::new("cli");
    // The output is the input: the mesh would be replaced by its skeleton.
    let mesh = dir.join("in.obj");
    let (capsule, _) = rbfskel_mesh::read(&shape_path("capsule")).expect("reads");
    rbfskel_mesh::write_obj(&capsule, &mesh).expect("writes");
    let before = std::fs::read(&mesh).expect("reads");
    for output in [mesh.clone(), dir.join(".").join("in.obj")] {
        let out = skeleton(&mesh, &output, &["--solver", "pou"]);
        assert_fails(&out, 2, &["in.obj", "input"]);
        assert_eq!(std::fs::read(&mesh).expect("reads"), before, "the input is untouched");
    }
    // A folder that does not exist, and a folder as the output. The input
    // does not exist either: the output is judged first, before reading.
    let out = skeleton(Path::new("no-such.off"), &dir.join("missing/s.obj"), &[]);
    assert_fails(&out, 2, &["missing/s.obj"]);
    std::fs::create_dir(dir.join("sub.obj")).expect("mkdir");
    let out = skeleton(&mesh, &dir.join("sub.obj"), &[]);
    assert_fails(&out, 2, &["sub.obj", "folder"]);
    let mut files = dir.files();
    files.sort();
    assert_eq!(files, ["in.obj", "sub.obj"], "nothing written");
}

/// The `[default: X]` of each flag in `--help` output.
fn help_defaults(help: &str) -> std::collections::HashMap<String, String> {
    let mut out = std::collections::HashMap::new();
    for line in help.lines() {
        let Some(flag) = line.split_whitespace().find(|w| w.starts_with("--")) else { continue };
        if let Some(i) = line.find("[default: ") {
            let rest = &line[i + 10..];
            out.insert(flag.trim_end_matches(',').to_string(), rest[..rest.find(']').unwrap()].to_string());
        }
    }
    out
}

#[test]
fn cli_help_defaults_are_the_library_defaults() {
    let out = rbfskel(&["skeleton".as_ref(), "--help".as_ref()]);
    assert_eq!(out.status.code(), Some(0));
    let d = help_defaults(&String::from_utf8_lossy(&out.stdout));
    let p = rbfskel_pipeline::Params::default();
    let num = |flag: &str| -> f64 {
        d.get(flag).unwrap_or_else(|| panic!("{flag} has no default in {d:?}")).parse().unwrap()
    };
    assert_eq!(d["--solver"], p.fit.solver.name());
    assert_eq!(num("--lambda-surf"), p.fit.lambda.surf);
    assert_eq!(num("--lambda-ex"), p.fit.lambda.ex);
    assert_eq!(num("--offset"), p.fit.constraints.offset);
    assert_eq!(num("--step"), p.shrink.step);
    assert_eq!(num("--refinements"), f64::from(p.shrink.refinements));
    assert_eq!(num("--max-steps"), p.shrink.max_steps as f64);
    assert_eq!(num("--max-turn"), p.shrink.max_turn);
    assert_eq!(num("--snake-alpha"), p.snake.alpha);
    assert_eq!(num("--snake-beta"), p.snake.beta);
    assert_eq!(num("--snake-gamma"), p.snake.gamma);
    assert_eq!(num("--spur-factor"), p.prune.spur_factor);
    assert_eq!(num("--pou-spacing"), p.fit.sample_spacing);
    assert_eq!(num("--csrbf-support"), p.fit.csrbf.support);
    // The switches are off by default, so the library's stages are on.
    assert!(p.prune.enabled && p.centre.enabled && p.centre.clusters && p.centre.flat);
    assert_eq!((p.fit.rbf_radius, p.cluster_range, p.max_memory_bytes), (None, None, None));
}

#[test]
fn cli_refuses_bad_numbers_by_flag_before_reading() {
    let dir = TempDir::new("cli");
    for (flag, value) in [
        ("--snake-gamma", "nan"),
        ("--snake-beta", "inf"),
        ("--snake-alpha", "-5"),
        ("--spur-factor", "-3"),
        ("--step", "-0.02"),
        ("--max-turn", "200"),
    ] {
        let arg = format!("{flag}={value}");
        let out = skeleton(Path::new("no-such-mesh.off"), &dir.join("s.obj"), &[&arg]);
        // Refused by the check, not by the argument parser and not by
        // reading the (missing) mesh.
        let err = assert_fails(&out, 2, &[flag]);
        assert!(!err.contains("no-such-mesh"), "{err}");
    }
    assert!(dir.files().is_empty());
}

#[test]
fn cli_vertex_map_has_one_entry_per_vertex_of_the_file() {
    // The capsule as OBJ with a duplicate of vertex 10 in the middle of the
    // file (used by the faces after it in place of 10) and an unreferenced
    // vertex at the end: the map follows the file's own numbering.
    let dir = TempDir::new("cli");
    let (capsule, _) = rbfskel_mesh::read(&shape_path("capsule")).expect("reads");
    let pos = capsule.positions();
    let mid = pos.len() / 2;
    let mut obj = String::new();
    let file_index = |v: usize| if v < mid { v } else { v + 1 };
    for (i, p) in pos.iter().enumerate() {
        if i == mid {
            obj += &format!("v {} {} {}\n", pos[10].x, pos[10].y, pos[10].z);
        }
        obj += &format!("v {} {} {}\n", p.x, p.y, p.z);
    }
    obj += "v 5 5 5\n";
    let n_tris = capsule.triangles().len();
    for (k, t) in capsule.triangles().iter().enumerate() {
        let f = t.map(|v| if v == 10 && k > n_tris / 2 { mid + 1 } else { file_index(v as usize) + 1 });
        obj += &format!("f {} {} {}\n", f[0], f[1], f[2]);
    }
    let input = dir.join("dup.obj");
    std::fs::write(&input, obj).expect("writes");
    let output = dir.join("dup.json");
    let out = skeleton(&input, &output, &["--solver", "pou"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let (skel, _) = rbfskel_skeleton::io::read_with_meta(&output).expect("reads");
    assert_eq!(skel.correspondence.len(), pos.len() + 2, "one entry per vertex of the file");
    assert_eq!(skel.correspondence[mid], skel.correspondence[file_index(10)], "a duplicate shares its twin's node");
    assert_eq!(skel.correspondence[pos.len() + 1], None, "the vertex on no face maps nowhere");
    // Every other vertex maps to a node near it: within the capsule's
    // diameter, so an off-by-one after the duplicate would show.
    for (v, p) in pos.iter().enumerate() {
        let node = skel.correspondence[file_index(v)].expect("every surface vertex has a node");
        let d = (skel.nodes[node as usize] - *p).length();
        assert!(d < 0.35, "vertex {v} maps to a node {d} away");
    }
}

#[test]
fn cli_caps_threads_and_names_an_impossible_memory_size() {
    let dir = TempDir::new("cli");
    let out = rbfskel(&[
        "--threads".as_ref(),
        "100000".as_ref(),
        "--quiet".as_ref(),
        "skeleton".as_ref(),
        shape_path("capsule").as_os_str(),
        "-o".as_ref(),
        dir.join("s.json").as_os_str(),
        "--solver".as_ref(),
        "pou".as_ref(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.contains("--threads 100000: using"), "{err}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("s.json")).unwrap()).unwrap();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as u64;
    assert!(v["meta"]["report"]["resolved"]["threads"].as_u64().unwrap() <= 4 * cores);
    let out = skeleton(&shape_path("capsule"), &dir.join("t.obj"), &["--max-memory", "99999999T"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("more than any machine has"));
}
