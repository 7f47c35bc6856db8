//! Skeleton file formats (placeholder until written).
