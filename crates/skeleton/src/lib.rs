//! From a field to a curve skeleton: shrinking (paper §4.1), clustering
//! (§4.2), connecting with snakes (§4.3, Appendix A), and the skeleton's file
//! formats.

mod graph;
pub mod io;

pub use graph::{GraphStats, Skeleton};
