//! rbfskel: curve skeletons of triangle meshes from a radial basis function
//! field, after "Skeleton Extraction of 3D Objects with Radial Basis
//! Function". This crate is the facade over the stage crates and the home
//! of the pipeline; the binary is the CLI.

pub mod pipeline;

pub use pipeline::{run, Output, Params, Progress, Report, Solver};
pub use rbfskel_eval as eval;
pub use rbfskel_field as field;
pub use rbfskel_mesh as mesh;
pub use rbfskel_skeleton as skeleton;
