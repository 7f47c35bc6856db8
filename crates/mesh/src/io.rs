//! Mesh readers (placeholder: being written).
use crate::TriMesh;
use std::path::{Path, PathBuf};

/// A problem worth telling the user that does not stop the run.
#[derive(Clone, Debug, PartialEq)]
pub struct Warning(pub String);

/// What is wrong with a mesh file.
#[derive(Debug, thiserror::Error)]
pub enum MeshErrorKind {
    /// I/O.
    #[error("{0}")]
    Io(#[from] std::io::Error),
}

/// A mesh file could not be read.
#[derive(Debug, thiserror::Error)]
#[error("{}: {kind}", path.display())]
pub struct MeshError {
    /// The file.
    pub path: PathBuf,
    /// The fault.
    pub kind: MeshErrorKind,
}

/// Reads a mesh.
pub fn read(path: &Path) -> Result<(TriMesh, Vec<Warning>), MeshError> {
    let _ = path;
    todo!()
}

/// Writes OBJ.
pub fn write_obj(mesh: &TriMesh, path: &Path) -> std::io::Result<()> {
    let _ = (mesh, path);
    todo!()
}
