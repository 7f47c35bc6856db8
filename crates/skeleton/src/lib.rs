//! From a field to a curve skeleton: shrinking (paper §4.1), clustering
//! (§4.2), connecting with snakes (§4.3, Appendix A), and the skeleton's file
//! formats.
//!
//! Every stage is a plain function of the previous stage's output; the order
//! of the stages is known only to the `rbfskel` facade's pipeline.

pub mod bridge;
pub mod centre;
pub mod cluster;
pub mod connect;
pub mod graph;
pub mod io;
pub mod prune;
pub mod reach;
pub mod sheets;
pub mod shrink;
pub mod snake;
pub mod trace;

pub use graph::{neighbours, GraphStats, Skeleton};
