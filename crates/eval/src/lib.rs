//! Skeleton quality measures.
