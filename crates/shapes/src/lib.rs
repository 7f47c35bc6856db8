//! Shapes with known skeletons.
