//! The tests' random rays and scenes: uniform numbers, boxes and directions drawn from the
//! library's one generator, `crepuscular::reference::SplitMix64`, so every run tests the same
//! rays.

use crepuscular::reference::SplitMix64;
use glam::Vec3;

/// A [`SplitMix64`] stream with the draws the tests need.
#[derive(Clone, Debug)]
pub struct Rng(SplitMix64);

impl Rng {
    /// The stream seeded with `seed`.
    pub fn new(seed: u64) -> Rng {
        Rng(SplitMix64::new(seed))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform in \[0, 1) (24 bits: exact in f32).
    pub fn f(&mut self) -> f32 {
        self.0.next_f32()
    }

    /// Uniform in \[`lo`, `hi`).
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f()
    }

    /// Uniform in the cube \[−`half`, `half`)³ (x, then y, then z drawn).
    pub fn in_box(&mut self, half: f32) -> Vec3 {
        Vec3::new(
            self.range(-half, half),
            self.range(-half, half),
            self.range(-half, half),
        )
    }

    /// A random unit direction: points of the unit cube rejected until one lies in the shell
    /// 0.1 < |v| ≤ 1, then normalised (uniform over the sphere of directions).
    pub fn unit(&mut self) -> Vec3 {
        loop {
            let v = self.in_box(1.0);
            let l = v.length();
            if l > 0.1 && l <= 1.0 {
                return v / l;
            }
        }
    }
}
