//! Helpers the benches share.

/// The `k`-th frame of a run forth and back over frames `1..n` (the target moves on and
/// comes back, as a tracked target does; wrapping round from the last frame to the first
/// would make it jump, and the tracker lose it and search wider: not the steady state).
pub fn ping_pong(k: usize, n: usize) -> usize {
    let m = n - 2; // steps each way between frames 1 and n−1
    let p = k % (2 * m);
    1 + if p < m { p } else { 2 * m - p }
}
