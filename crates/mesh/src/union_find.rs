//! Union-find over `u32` labels, shared by every stage that groups things
//! (mesh components, cluster-graph components, loop counts).
//!
//! Callers union by attaching the larger root to the smaller, so a root is
//! always the lowest index of its set and labels derived from roots do not
//! depend on the order of the unions.

/// The root of `x`, halving the path on the way.
pub fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        parent[x as usize] = parent[parent[x as usize] as usize];
        x = parent[x as usize];
    }
    x
}
