//! SplitMix64 (Steele, Lea & Flood 2014, *Fast splittable pseudorandom number generators*;
//! the constants of Vigna's `splitmix64.c`): the one small deterministic generator of the
//! crate. The ground truths draw their random shifts from it, and the tests pick their random
//! rays and scenes with it, so that every run computes the same numbers.

/// The Weyl increment the state advances by before every output: 2⁶⁴/φ rounded to an odd
/// number.
const GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// SplitMix64: a 64-bit state that advances by a fixed odd increment before every output, and
/// an output function that mixes the state (two xor-shift-multiply rounds and a final
/// xor-shift), so that consecutive states give unrelated outputs.
///
/// ```
/// use crepuscular::reference::SplitMix64;
/// let mut rng = SplitMix64::new(7);
/// let (a, b) = (rng.next_u64(), rng.next_u64());
/// assert_ne!(a, b);
/// assert_eq!(SplitMix64::hash(7), a); // the first output of the stream seeded with 7
/// let u = rng.next_f64();
/// assert!((0.0..1.0).contains(&u));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// The stream seeded with `seed`: its first output is [`SplitMix64::hash`]`(seed)`.
    pub const fn new(seed: u64) -> SplitMix64 {
        SplitMix64 { state: seed }
    }

    /// The next 64 random bits: the state advances by the increment, and the output is the
    /// mixed state.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GAMMA);
        mix(self.state)
    }

    /// The next uniform `f64` in \[0, 1): the top 53 bits of [`SplitMix64::next_u64`] over 2⁵³
    /// (every value a multiple of 2⁻⁵³).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The next uniform `f32` in \[0, 1): the top 24 bits of [`SplitMix64::next_u64`] over 2²⁴
    /// (every value a multiple of 2⁻²⁴, so exact in f32).
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// A 64-bit hash of `x`: the first output of the stream seeded with `x`,
    /// `SplitMix64::new(x).next_u64()`. Hashing a seed with an index gives independent-looking
    /// seeds for many streams (one per pixel, say).
    pub fn hash(x: u64) -> u64 {
        SplitMix64::new(x).next_u64()
    }
}

/// SplitMix64's output function (Stafford's "Mix13" variant of the MurmurHash3 finaliser).
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stream_is_vignas_splitmix64() {
        // splitmix64.c with x = 1234567: its first outputs.
        let mut rng = SplitMix64::new(1234567);
        assert_eq!(rng.next_u64(), 6457827717110365317);
        assert_eq!(rng.next_u64(), 3203168211198807973);
        assert_eq!(rng.next_u64(), 9817491932198370423);
    }

    #[test]
    fn uniforms_are_the_top_bits() {
        let (mut a, mut b, mut c) = (SplitMix64::new(9), SplitMix64::new(9), SplitMix64::new(9));
        let bits = a.next_u64();
        assert_eq!(b.next_f64(), (bits >> 11) as f64 / 9007199254740992.0);
        assert_eq!(c.next_f32(), (bits >> 40) as f32 / 16777216.0);
    }
}
