//! Radical inverses and the (folded) Hammersley point sets of pbrt's first edition
//! (`core/sampling.h` of pbrt v1), which ShaderX7 4.3 uses to draw its shadow-map directions
//! without clumping.
//!
//! Write i in base b as i = Σ_k a_k·b^k. The radical inverse mirrors the digits about the radix
//! point, Φ_b(i) = Σ_k a_k·b^(−k−1). The folded radical inverse adds the digit position to each
//! digit first, Ψ_b(i) = Σ_k ((a_k + k) mod b)·b^(−k−1), and, unlike Φ, keeps summing past the
//! last digit of i (where a_k = 0) until a term no longer changes the f64 sum. So Ψ₂(0) is the
//! repeating binary fraction 0.0101…₂ = 1/3, not 0.
//!
//! Nothing here returns a density: these are deterministic point sets in \[0,1) and \[0,1)², and
//! each point stands for 1/N of the unit square's area.

use glam::Vec2;

/// The largest f64 below 1, 1 − 2⁻⁵³.
pub(crate) const ONE_MINUS_EPSILON_F64: f64 = 1.0 - f64::EPSILON / 2.0;
/// The largest f32 below 1, 1 − 2⁻²⁴.
pub(crate) const ONE_MINUS_EPSILON_F32: f32 = 1.0 - f32::EPSILON / 2.0;

/// Φ_b(i), the radical inverse of i in base b: the base-b digits of i mirrored about the radix
/// point, Φ_b(i) = Σ_k a_k·b^(−k−1) for i = Σ_k a_k·b^k.
///
/// The arithmetic is pbrt v1's `RadicalInverse`, term by term in f64, so Φ₂ is exact and other
/// bases round the same way. The result lies in \[0, 1): for i close to 2⁶⁴ the f64 sum could round
/// up to 1, so it is clamped to the largest f64 below 1 (pbrt v1's `int` argument never gets
/// there).
///
/// A base below 2 has no digits (pbrt v1 would divide by zero for 0 and never finish for 1):
/// the result is then 0.0.
pub fn radical_inverse(base: u32, i: u64) -> f64 {
    if base < 2 {
        return 0.0;
    }
    let b = u64::from(base);
    let inv_base = 1.0 / f64::from(base);
    // b^(−k−1) for the digit a_k being added.
    let mut inv_bi = inv_base;
    let mut n = i;
    let mut value = 0.0;
    while n > 0 {
        // a_k = (i / b^k) mod b, and Φ_b(i) += a_k·b^(−k−1).
        let digit = n % b;
        value += digit as f64 * inv_bi;
        n /= b;
        inv_bi *= inv_base;
    }
    value.min(ONE_MINUS_EPSILON_F64)
}

/// Ψ_b(i), the folded radical inverse, as pbrt (first edition) defines it:
/// Ψ_b(i) = Σ_k ((a_k + k) mod b)·b^(−k−1), where the digits keep coming past the last digit of i
/// (a_k = 0 there, so the k-th term is (k mod b)·b^(−k−1)) until they fall below f64 precision.
/// So Ψ₂(0) = 0.0101…₂ = 1/3 and Ψ₂(0..8) = 1/3, 5/6, 1/12, 7/12, 11/24, 23/24, 5/24, 17/24.
///
/// The loop is pbrt v1's `FoldedRadicalInverse`: it stops as soon as adding b·b^(−k−1), more
/// than any digit can contribute, leaves the sum unchanged. It always stops, because b^(−k−1)
/// shrinks by at least half per step and underflows to 0 after at most ~1075 steps; in practice
/// it takes about 55 steps in base 2. One deliberate difference: pbrt v1 computes 1/b as
/// `1.f/base`, in single precision, which for bases that are not powers of two perturbs every
/// term by ~10⁻⁸; here 1/b is an f64, so Ψ₃(0) is 5/26 to f64 rounding. For base 2 the two agree
/// bit for bit. (a_k + k) mod b is computed as (a_k mod b + k mod b) mod b so it cannot overflow.
///
/// The result lies in \[0, 1) (clamped to the largest f64 below 1). A base below 2 gives 0.0.
pub fn folded_radical_inverse(base: u32, i: u64) -> f64 {
    if base < 2 {
        return 0.0;
    }
    let b = u64::from(base);
    let base_f = f64::from(base);
    let inv_base = 1.0 / base_f;
    // b^(−k−1) for the digit of position k being added.
    let mut inv_bi = inv_base;
    let mut n = i;
    // k, the digit position (pbrt v1's `modOffset`).
    let mut k: u64 = 0;
    let mut value = 0.0;
    // Continue while a digit at position k could still change the sum: every digit is < b, so
    // its term is < b·b^(−k−1).
    while value + base_f * inv_bi != value {
        // (a_k + k) mod b, with a_k = (i / b^k) mod b (0 once the digits of i have run out).
        let digit = (n % b + k % b) % b;
        value += digit as f64 * inv_bi;
        n /= b;
        inv_bi *= inv_base;
        k += 1;
    }
    value.min(ONE_MINUS_EPSILON_F64)
}

/// The Hammersley point (i/n, Φ₂(i)), the i-th of an n-point set in \[0,1)².
///
/// Both coordinates are rounded to f32 and clamped to the largest f32 below 1, so the point lies
/// in \[0,1)² even where i/n or Φ₂(i) would round up to 1 (e.g. i = n − 1 for n > 2²⁴). For i ≥ n,
/// outside the set, the first coordinate is that largest f32 below 1. For n = 0, the empty set,
/// the first coordinate is 0, never the NaN of 0/0.
pub fn hammersley(i: u32, n: u32) -> Vec2 {
    Vec2::new(
        index_fraction(i, n),
        unit_f32(radical_inverse(2, u64::from(i))),
    )
}

/// The folded Hammersley point (i/n, Ψ₂(i)), the i-th of an n-point set in \[0,1)²: the point
/// set ShaderX7 4.3 uses to pick its shadow-map directions.
///
/// The same rules as [`hammersley`] apply: both coordinates are clamped below 1, i ≥ n gives the
/// largest f32 below 1 as the first coordinate, and n = 0 gives 0 there.
pub fn folded_hammersley(i: u32, n: u32) -> Vec2 {
    Vec2::new(
        index_fraction(i, n),
        unit_f32(folded_radical_inverse(2, u64::from(i))),
    )
}

/// i/n rounded to f32 and clamped to \[0, 1); 0 for n = 0.
fn index_fraction(i: u32, n: u32) -> f32 {
    if n == 0 {
        return 0.0;
    }
    unit_f32(f64::from(i) / f64::from(n))
}

/// x ∈ \[0, ∞) rounded to f32 and clamped to \[0, 1).
fn unit_f32(x: f64) -> f32 {
    (x as f32).min(ONE_MINUS_EPSILON_F32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folded_base_two_matches_pbrt_v1_loop_with_float_inverse() {
        // pbrt v1 computes invBase = 1.f/base; for base 2 that is exactly 0.5, so our f64 loop
        // must agree bit for bit with a literal transcription.
        fn pbrt_v1(mut n: u64, base: u64) -> f64 {
            let mut val = 0.0f64;
            let inv_base = f64::from(1.0f32 / base as f32);
            let mut inv_bi = inv_base;
            let mut mod_offset = 0u64;
            while val + base as f64 * inv_bi != val {
                let digit = (n + mod_offset) % base;
                val += digit as f64 * inv_bi;
                n /= base;
                inv_bi *= inv_base;
                mod_offset += 1;
            }
            val
        }
        for i in (0..4096u64).chain([12345, 1 << 31, (1 << 31) - 1]) {
            assert_eq!(
                folded_radical_inverse(2, i).to_bits(),
                pbrt_v1(i, 2).to_bits(),
                "i = {i}"
            );
        }
    }

    #[test]
    fn extreme_indices_stay_below_one() {
        assert!(radical_inverse(2, u64::MAX) < 1.0);
        assert!(folded_radical_inverse(2, u64::MAX) < 1.0);
        assert!(folded_radical_inverse(u32::MAX, u64::MAX) < 1.0);
        assert!(hammersley(u32::MAX, u32::MAX).y < 1.0);
        // (2²⁵ − 1)/2²⁵ rounds to 1.0 in f32 without the clamp.
        assert!(hammersley((1 << 25) - 1, 1 << 25).x < 1.0);
    }
}
