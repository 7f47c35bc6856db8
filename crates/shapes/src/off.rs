//! Writing shape files without leaving half-written ones behind.

use rbfskel_mesh::TriMesh;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

/// The mesh as an OFF file: `OFF`, counts, one vertex per line with
/// coordinates in shortest round-trip form (so reading gives back the exact
/// `f64`s), then `3 a b c` per triangle.
pub fn off_string(mesh: &TriMesh) -> String {
    let mut s = String::with_capacity(mesh.n_vertices() * 60 + mesh.triangles().len() * 20);
    s += "OFF\n";
    // Writing to a String cannot fail.
    let _ = writeln!(s, "{} {} 0", mesh.n_vertices(), mesh.triangles().len());
    for p in mesh.positions() {
        let _ = writeln!(s, "{} {} {}", p.x, p.y, p.z);
    }
    for t in mesh.triangles() {
        let _ = writeln!(s, "3 {} {} {}", t[0], t[1], t[2]);
    }
    s
}

/// Writes `bytes` to `path` through a temporary file in the same directory
/// and a rename, so a reader never sees a partial file and an interrupted
/// run leaves the old file intact.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Writes `mesh` as OFF to `path` atomically (see [`write_atomic`]).
pub fn write_off(mesh: &TriMesh, path: &Path) -> std::io::Result<()> {
    write_atomic(path, off_string(mesh).as_bytes())
}
