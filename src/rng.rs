//! The one random generator of the project and the one distribution it needs beyond
//! `rand`'s uniform draws: every random draw of a run comes from one generator seeded by
//! the configuration's `seed`, so the same seed gives the same boxes.

use rand::Rng as _;

/// The random generator type (ChaCha8: fast, seedable, the same stream on every platform).
pub type Rng = rand_chacha::ChaCha8Rng;

/// A standard normal draw (Box–Muller, one of the pair): the GA's mutation, the predictor
/// swarm's noise and mutation, the synthetic scenes' noise.
pub fn normal(rng: &mut Rng) -> f32 {
    let u1: f32 = rng.random::<f32>().max(1e-12);
    let u2: f32 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos()
}
