//! rbfskel: curve skeletons of triangle meshes from an RBF field.
pub use rbfskel_eval as eval;
pub use rbfskel_field as field;
pub use rbfskel_mesh as mesh;
pub use rbfskel_skeleton as skeleton;
