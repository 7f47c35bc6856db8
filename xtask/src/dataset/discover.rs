//! Finding the meshes of a dataset folder and naming their outputs.

use anyhow::Context;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Extensions read as meshes.
const MESH_EXTENSIONS: [&str; 4] = ["obj", "ply", "off", "stl"];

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

impl Entry {
    /// The mesh's outputs in `out`: skeleton OBJ, skeleton JSON, picture.
    pub fn outputs(&self, out: &Path) -> [PathBuf; 3] {
        outputs(out, &self.stem)
    }

    /// The mesh's record in `out`, `<stem>.done.json`.
    pub fn record_path(&self, out: &Path) -> PathBuf {
        out.join(format!("{}.done.json", self.stem))
    }

    /// Size and modification time (nanoseconds since the epoch) of the
    /// mesh file, to notice a changed input; `(0, None)` if unreadable.
    pub fn stamp(&self) -> (u64, Option<u128>) {
        match std::fs::metadata(&self.path) {
            Ok(m) => (
                m.len(),
                m.modified().ok().and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok()).map(|d| d.as_nanos()),
            ),
            Err(_) => (0, None),
        }
    }
}

/// The outputs of stem `stem` in `out`: skeleton OBJ, skeleton JSON
/// (with the run's metadata), picture.
pub fn outputs(out: &Path, stem: &str) -> [PathBuf; 3] {
    ["obj", "json", "png"].map(|e| out.join(format!("{stem}.{e}")))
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
            if entry.file_name().to_string_lossy().starts_with('.') {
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
    let level = |r: &str, k: usize| -> String {
        let (dir, file) = r.rsplit_once('/').map_or(("", r), |(d, f)| (d, f));
        let (stem, ext) = file.rsplit_once('.').map_or((file, ""), |(s, e)| (s, e));
        let dir = dir.replace('/', "__");
        let with_dir = if dir.is_empty() { stem.to_string() } else { format!("{dir}__{stem}") };
        match k {
            0 => stem.to_string(),
            1 => with_dir,
            _ => format!("{with_dir}_{ext}"),
        }
    };
    let counts = |k: usize| {
        let mut c: HashMap<String, usize> = HashMap::new();
        for r in rels {
            *c.entry(level(r, k)).or_default() += 1;
        }
        c
    };
    let (c0, c1) = (counts(0), counts(1));
    rels.iter()
        .map(|r| {
            let s0 = level(r, 0);
            if c0[&s0] == 1 {
                s0
            } else if c1[&level(r, 1)] == 1 {
                level(r, 1)
            } else {
                level(r, 2)
            }
        })
        .collect()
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
}
