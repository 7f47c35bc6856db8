//! Round trips through every skeleton format, SWC's refusal of loops, and
//! errors (never panics) on malformed files.

use glam::DVec3;
use rbfskel_skeleton::io::{read, read_with_meta, write, Format, SkeletonIoErrorKind};
use rbfskel_skeleton::Skeleton;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// A scratch directory unique to this process and test, removed on drop.
struct Scratch(PathBuf);
impl Scratch {
    fn new(name: &str) -> Self {
        let d = std::env::temp_dir().join(format!("rbfskel-skel-io-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Scratch(d)
    }
    fn path(&self, f: &str) -> PathBuf {
        self.0.join(f)
    }
    fn files(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}
impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A forest: a Y (junction at node 2, the widest) plus a separate
/// two-node stick and an isolated node, with coordinates that are not
/// short decimals so that precision loss would show.
fn forest() -> Skeleton {
    let nodes = vec![
        DVec3::new(0.1, 0.2, 0.3),
        DVec3::new(1.0 / 3.0, -2.0 / 7.0, 1e-9),
        DVec3::new(0.5, 0.5, 0.5),
        DVec3::new(0.9, 0.1, -0.25),
        DVec3::new(0.6, 1.2, 0.7),
        DVec3::new(-3.0, 4.0, 5.0),
        DVec3::new(-3.0, 4.5, 5.0),
        DVec3::new(7.0, 7.0, 7.0),
    ];
    Skeleton {
        nodes,
        edges: vec![[0, 1], [1, 2], [2, 3], [2, 4], [5, 6]],
        radius: vec![0.05, 0.1, 0.3, 0.07, 0.02, 0.2, 0.25, 0.01],
        is_maximum: vec![true, false, true, false, true, false, false, true],
        correspondence: vec![Some(0), None, Some(2), Some(7), Some(4), None],
    }
}

fn with_loop() -> Skeleton {
    let mut s = forest();
    s.edges.push([0, 3]);
    s.edges.sort();
    s
}

#[test]
fn json_keeps_everything_and_meta() {
    let d = Scratch::new("json");
    let p = d.path("s.json");
    let meta = serde_json::json!({"params": {"c": 0.5, "name": "x"}, "timings": [1.5, 2.0], "stats": null});
    let s = with_loop();
    write(&s, &meta, &p).unwrap();
    let (back, m) = read_with_meta(&p).unwrap();
    assert_eq!(back, s);
    assert_eq!(m, meta);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    assert_eq!(v["format"], "rbfskel-skeleton");
    assert_eq!(v["version"], 1);
    assert_eq!(v["nodes"].as_array().unwrap().len(), 8);
    assert_eq!(v["edges"][0], serde_json::json!([0, 1]));
    assert_eq!(v["correspondence"][1], serde_json::Value::Null);
    // Only the final file is left: the temporary sibling was renamed.
    assert_eq!(d.files(), vec!["s.json"]);
}

#[test]
fn json_of_an_empty_skeleton() {
    let d = Scratch::new("json-empty");
    let p = d.path("e.json");
    write(&Skeleton::default(), &serde_json::Value::Null, &p).unwrap();
    assert_eq!(read(&p).unwrap(), Skeleton::default());
}

#[test]
fn obj_keeps_nodes_and_edges() {
    let d = Scratch::new("obj");
    let p = d.path("s.obj");
    let s = with_loop();
    write(&s, &serde_json::Value::Null, &p).unwrap();
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.starts_with('#'));
    assert!(text.contains("\nl 1 2\n"));
    let back = read(&p).unwrap();
    assert_eq!(back.nodes, s.nodes);
    assert_eq!(back.edges, s.edges);
    assert!(back.radius.is_empty() && back.is_maximum.is_empty() && back.correspondence.is_empty());
}

#[test]
fn ply_keeps_nodes_edges_and_radius() {
    let d = Scratch::new("ply");
    let p = d.path("s.ply");
    let s = with_loop();
    write(&s, &serde_json::Value::Null, &p).unwrap();
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.contains("element vertex 8\n"));
    assert!(text.contains("property double radius\n"));
    assert!(text.contains("element edge 6\nproperty int vertex1\nproperty int vertex2\n"));
    let back = read(&p).unwrap();
    assert_eq!(back.nodes, s.nodes);
    assert_eq!(back.edges, s.edges);
    assert_eq!(back.radius, s.radius);
    assert!(back.is_maximum.is_empty() && back.correspondence.is_empty());

    // Without radii the property is left out and nothing is invented.
    let mut nr = s.clone();
    nr.radius.clear();
    write(&nr, &serde_json::Value::Null, &p).unwrap();
    assert!(!std::fs::read_to_string(&p).unwrap().contains("radius"));
    assert!(read(&p).unwrap().radius.is_empty());
}

#[test]
fn ply_from_another_tool_with_extra_elements() {
    let d = Scratch::new("ply-other");
    let p = d.path("m.ply");
    let text = "ply\nformat ascii 1.0\ncomment made elsewhere\nelement vertex 3\nproperty float x\nproperty float y\n\
                property float z\nproperty uchar red\nelement face 1\nproperty list uchar int vertex_indices\n\
                element edge 2\nproperty int vertex2\nproperty int vertex1\nend_header\n\
                0 0 0 255\n1 0 0 0\n0 1 0 9\n3 0 1 2\n1 0\n2 1\n";
    std::fs::write(&p, text).unwrap();
    let s = read(&p).unwrap();
    assert_eq!(s.nodes.len(), 3);
    assert_eq!(s.edges, vec![[0, 1], [1, 2]]);
    assert!(s.radius.is_empty());
}

/// SWC renumbers nodes breadth-first, so compare through positions, which
/// are distinct and written exactly.
#[test]
fn swc_keeps_nodes_edges_radius_up_to_order() {
    let d = Scratch::new("swc");
    let p = d.path("s.swc");
    let s = forest();
    write(&s, &serde_json::Value::Null, &p).unwrap();
    let back = read(&p).unwrap();
    assert_eq!(back.nodes.len(), s.nodes.len());
    let map: Vec<usize> =
        back.nodes.iter().map(|q| s.nodes.iter().position(|p| p == q).expect("node kept exactly")).collect();
    let edges = |sk: &Skeleton, m: &dyn Fn(u32) -> usize| -> BTreeSet<(usize, usize)> {
        sk.edges
            .iter()
            .map(|e| {
                let (a, b) = (m(e[0]), m(e[1]));
                (a.min(b), a.max(b))
            })
            .collect()
    };
    assert_eq!(edges(&back, &|i| map[i as usize]), edges(&s, &|i| i as usize));
    for (i, &orig) in map.iter().enumerate() {
        assert_eq!(back.radius[i], s.radius[orig]);
    }
    assert!(back.is_maximum.is_empty() && back.correspondence.is_empty());

    // Roots are the widest node of each component; parents precede children.
    let text = std::fs::read_to_string(&p).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split_whitespace().map(|t| t.parse().unwrap()).collect())
        .collect();
    let roots: Vec<usize> = rows.iter().filter(|r| r[6] == -1.0).map(|r| map[r[0] as usize - 1]).collect();
    assert_eq!(roots, vec![2, 6, 7]);
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r[0], (k + 1) as f64);
        assert_eq!(r[1], 0.0);
        assert!(r[6] == -1.0 || r[6] < r[0], "parent {} after child {}", r[6], r[0]);
    }
}

#[test]
fn swc_without_radii_reads_back_without_radii() {
    let d = Scratch::new("swc-nr");
    let p = d.path("s.swc");
    let mut s = forest();
    s.radius.clear();
    write(&s, &serde_json::Value::Null, &p).unwrap();
    let back = read(&p).unwrap();
    assert!(back.radius.is_empty());
    assert_eq!(back.nodes.len(), 8);
    assert_eq!(back.edges.len(), 5);
}

#[test]
fn swc_writes_a_loop_as_its_spanning_tree_and_lists_the_cut() {
    let d = Scratch::new("swc-loop");
    let p = d.path("s.swc");
    let s = with_loop();
    assert_eq!(rbfskel_skeleton::io::swc::loops_cut(&s), 1);
    write(&s, &serde_json::Value::Null, &p).unwrap();
    let text = std::fs::read_to_string(&p).unwrap();
    let cut = text.lines().find(|l| l.starts_with("# cut: 1 loop edge")).expect("the cut edge is listed");
    let back = read(&p).unwrap();
    assert_eq!(back.nodes.len(), s.nodes.len());
    assert_eq!(back.edges.len(), s.edges.len() - 1, "one edge cut");
    assert_eq!(back.stats().loops, 0);
    // The listed pair, added back, restores the loop.
    let pair: Vec<usize> =
        cut.rsplit(' ').next().unwrap().split('-').map(|x| x.parse::<usize>().unwrap() - 1).collect();
    let mut restored = back.clone();
    restored.edges.push([pair[0] as u32, pair[1] as u32]);
    assert_eq!(restored.stats().loops, 1);
}

#[test]
fn swc_from_another_tool() {
    let d = Scratch::new("swc-other");
    let p = d.path("n.swc");
    // Non-contiguous ids, a child before its parent, a type-1 soma.
    std::fs::write(&p, "# neuron\n10 1 0 0 0 2.5 -1\n30 3 2 0 0 0.5 20\n20 3 1 0 0 1 10\n\n").unwrap();
    let s = read(&p).unwrap();
    assert_eq!(s.nodes, vec![DVec3::ZERO, DVec3::new(2.0, 0.0, 0.0), DVec3::X]);
    assert_eq!(s.edges, vec![[0, 2], [1, 2]]);
    assert_eq!(s.radius, vec![2.5, 0.5, 1.0]);
}

#[test]
fn obj_polylines_negative_indices_and_normalisation() {
    let d = Scratch::new("obj-read");
    let p = d.path("x.obj");
    let text = "# hi\no skel\nv 0 0 0\nv 1 0 0\nvn 0 0 1\nv 2 0 0\nv 3 0 0 1.0\nl 1 2 3 4\nl -1 -2\nl 2 1\n\
                l 3 3\nf 1 2 3\nl 1/1 4/2\n";
    std::fs::write(&p, text).unwrap();
    let s = read(&p).unwrap();
    assert_eq!(s.nodes.len(), 4);
    assert_eq!(s.edges, vec![[0, 1], [0, 3], [1, 2], [2, 3]]);
}

#[test]
fn every_format_round_trips_what_it_keeps() {
    let d = Scratch::new("all");
    let s = forest();
    for f in Format::ALL {
        let p = d.path(&format!("s.{}", f.extension().to_uppercase()));
        assert_eq!(Format::from_path(&p), Some(f));
        write(&s, &serde_json::json!({"k": 1}), &p).unwrap();
        let back = read(&p).unwrap();
        assert_eq!(back.nodes.len(), s.nodes.len(), "{f:?}");
        assert_eq!(back.edges.len(), s.edges.len(), "{f:?}");
        assert_eq!(back.stats(), s.stats(), "{f:?}");
        assert_eq!(back.radius.is_empty(), f == Format::Obj, "{f:?}");
    }
}

fn read_err(d: &Scratch, name: &str, text: &str) -> String {
    let p = d.path(name);
    std::fs::write(&p, text).unwrap();
    let e = read(&p).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains(name), "error should name the file: {msg}");
    assert!(!msg.contains('\n'), "one line: {msg}");
    msg
}

#[test]
fn malformed_files_give_errors() {
    let d = Scratch::new("bad");
    let cases: &[(&str, &str, &str)] = &[
        ("a.obj", "v 0 0 0\nv 1 2\n", "line 2"),
        ("b.obj", "v 0 0 0\nv x 0 0\n", "line 2"),
        ("c.obj", "v 0 0 0\nv 1 0 0\nl 1 3\n", "out of range"),
        ("d.obj", "v 0 0 0\nl 1 0\n", "line 2"),
        ("e.obj", "v 0 0 0\nl -2 1\n", "out of range"),
        ("f.obj", "v 0 0 0\nl 1\n", "line 2"),
        ("g.obj", "v nan 0 0\n", "not finite"),
        ("h.json", "{\"format\": \"rbfskel-skeleton\", \"version\": 1, \"nodes\": [[0,0,0]], \"edges\": [[0,1]]}", "node 1"),
        ("i.json", "{\"format\": \"something-else\", \"version\": 1, \"nodes\": []}", "something-else"),
        ("j.json", "{\"format\": \"rbfskel-skeleton\", \"version\": 2, \"nodes\": []}", "version 2"),
        ("k.json", "{\"format\": \"rbfskel-skeleton\", \"version\": 1, \"nodes\": [[0,0]]}", "JSON"),
        ("l.json", "not json", "JSON"),
        ("m.json", "{\"format\": \"rbfskel-skeleton\", \"version\": 1, \"nodes\": [[0,0,0]], \"radius\": [1, 2]}", "2 radii"),
        ("n.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\nproperty double z\nend_header\n0 0 0\n", "ends after 1 of 2"),
        ("o.ply", "ply\nformat binary_little_endian 1.0\nend_header\n", "only ascii"),
        ("p.ply", "PLY?\n", "not a PLY"),
        ("q.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty double x\nproperty double y\nproperty double z\nelement edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n0 0 0\n0 1\n", "line 12: index 1 out of range"),
        ("r.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty double x\n", "end_header"),
        ("s.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty double x\nproperty double y\nproperty double z\nend_header\n0 0\n", "line 8"),
        ("t.swc", "1 0 0 0 0 1 -1\n2 0 1 0 0 1 5\n", "line 2"),
        ("u.swc", "1 0 0 0 0 1 -1\n1 0 1 0 0 1 1\n", "twice"),
        ("v.swc", "1 0 0 0 0 1\n", "line 1"),
        ("w.swc", "1 0 0 0 zero 1 -1\n", "line 1"),
    ];
    for (name, text, want) in cases {
        let msg = read_err(&d, name, text);
        assert!(msg.contains(want), "{name}: {msg:?} should mention {want:?}");
    }
}

#[test]
fn unknown_extension_and_missing_file() {
    let d = Scratch::new("ext");
    let p = d.path("s.txt");
    let e = write(&forest(), &serde_json::Value::Null, &p).unwrap_err();
    assert!(matches!(e.kind, SkeletonIoErrorKind::UnknownExtension(_)));
    assert!(e.to_string().contains("unknown skeleton file extension"));
    assert!(d.files().is_empty());
    let e = read(Path::new("/nonexistent/dir/x.obj")).unwrap_err();
    assert!(matches!(e.kind, SkeletonIoErrorKind::Io(_)));
    let e = read(&d.path("noext")).unwrap_err();
    assert!(matches!(e.kind, SkeletonIoErrorKind::UnknownExtension(_)));
}

#[test]
fn invalid_skeleton_is_refused_and_old_file_survives() {
    let d = Scratch::new("invalid");
    let p = d.path("s.json");
    write(&forest(), &serde_json::Value::Null, &p).unwrap();
    let before = std::fs::read(&p).unwrap();
    let mut bad = forest();
    bad.edges.push([3, 99]);
    let e = write(&bad, &serde_json::Value::Null, &p).unwrap_err();
    assert!(matches!(e.kind, SkeletonIoErrorKind::Invalid(_)), "{e}");
    let mut bad = forest();
    bad.nodes[0].x = f64::NAN;
    assert!(write(&bad, &serde_json::Value::Null, &p).is_err());
    assert_eq!(std::fs::read(&p).unwrap(), before);
    assert_eq!(d.files(), vec!["s.json"]);
    // A directory that does not exist: an I/O error, nothing created.
    assert!(write(&forest(), &serde_json::Value::Null, &d.path("no/such/dir.obj")).is_err());
}

#[test]
fn written_edges_are_normalised() {
    let d = Scratch::new("norm");
    let p = d.path("s.obj");
    let mut s = forest();
    s.edges = vec![[1, 0], [0, 1], [2, 2], [2, 1]];
    write(&s, &serde_json::Value::Null, &p).unwrap();
    assert_eq!(read(&p).unwrap().edges, vec![[0, 1], [1, 2]]);
}

/// Every prefix of every valid file, and copies with bytes overwritten,
/// must read as a skeleton or an error: never a panic.
#[test]
fn damaged_files_never_panic() {
    let d = Scratch::new("damaged");
    let s = forest();
    let mut state = 0x1234_5678_9abc_def0u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for f in Format::ALL {
        let good = d.path(&format!("good.{}", f.extension()));
        write(&s, &serde_json::json!({"a": [1, 2]}), &good).unwrap();
        let bytes = std::fs::read(&good).unwrap();
        let bad = d.path(&format!("bad.{}", f.extension()));
        for cut in (0..bytes.len()).step_by(7) {
            std::fs::write(&bad, &bytes[..cut]).unwrap();
            let _ = read(&bad);
        }
        for _ in 0..300 {
            let mut b = bytes.clone();
            for _ in 0..3 {
                let i = (next() % b.len() as u64) as usize;
                b[i] = b" -1x9e.\n#/l"[(next() % 11) as usize];
            }
            std::fs::write(&bad, &b).unwrap();
            if let Ok(k) = read(&bad) {
                // Whatever was read satisfies the skeleton's invariants.
                assert!(k.edges.windows(2).all(|w| w[0] < w[1]));
                assert!(k.edges.iter().all(|e| e[0] < e[1] && (e[1] as usize) < k.nodes.len()));
                let _ = k.stats();
            }
        }
    }
}
