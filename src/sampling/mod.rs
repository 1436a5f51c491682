//! Step 1 of Colbert & Křivánek's dynamic IBL shadows (ShaderX7 ch. 4.3, "Environment map
//! importance sampling"): choose the directions for the shadow maps by importance sampling a
//! latitude–longitude HDR map ∝ luminance, with pbrt's folded Hammersley points (Pharr &
//! Humphreys, first edition) as the random numbers.
//!
//! Pure mathematics: nothing here knows about wgpu. `docs/sampling.md` has the long version and
//! measured timings.
//!
//! # The random numbers: [`folded_hammersley`]
//! The i-th of N points is (i/N, Ψ₂(i)), where the folded radical inverse
//! Ψ_b(i) = Σ_k ((a_k + k) mod b)·b^(−k−1) mirrors the base-b digits a_k of i about the radix
//! point after adding each digit's position, and keeps going past i's last digit
//! ([`folded_radical_inverse`]). [`hammersley`] is the unfolded (i/N, Φ₂(i)). The seed folds the
//! points so that the shadow-map directions do not clump.
//!
//! # The distribution: [`Distribution2D`]
//! The seed converts each texel to luminance Y = 0.2126 R + 0.7152 G + 0.0722 B, multiplies by
//! sin θ "to compensate for the stretching near the poles", and treats the result as an
//! unnormalized 2D probability mass function. It never divides by the total; instead it scales
//! the random number by the sum and searches the running sums. A row is picked from the marginal
//! (the running sums of row sums), then a texel from that row's conditional running sums, each by
//! binary search. [`Distribution2D`] does exactly that and keeps the leftover fraction of the
//! random number inside the chosen entry, so the inversion is continuous: it samples the
//! piecewise-constant density f/∫f with respect to **area on \[0,1\]²**.
//!
//! # From texels to directions: [`EnvMapSampler`]
//! Texel (x, y) of a w×h map covers φ ∈ \[2πx/w, 2π(x+1)/w\] and
//! θ ∈ \[θ0, θ1\] = \[πy/h, π(y+1)/h\] (row 0 at the top, around +z), and a direction is
//! (sin θ cos φ, sin θ sin φ, cos θ). The solid-angle element is dω = sin θ dθ dφ, so the texel
//! covers
//! ΔΩ = ∫∫ sin θ dθ dφ = (2π/w)(cos θ0 − cos θ1), which shrinks towards the poles: that is the
//! stretching the seed's sin θ undoes.
//!
//! * **Row weight.** We weight texel (x, y) by Y·(cos θ0 − cos θ1), the exact integral of sin θ
//!   over the row. It is the seed's texel-centre sin θ in disguise: with θc = (θ0 + θ1)/2 and
//!   Δθ = π/h, cos θ0 − cos θ1 = 2 sin θc sin(Δθ/2), the centre sin θ times a factor that is the
//!   same for every row, so both pick texels with the same probabilities
//!   P = Y·ΔΩ/Σ(Y·ΔΩ). The product form is what we evaluate: unlike 1 − cos(π/h) it has no
//!   cancellation at the poles.
//! * **Inside a texel**, a direction is drawn uniformly in solid angle: φ uniform, and cos θ
//!   (not θ) uniform in \[cos θ1, cos θ0\], because dω = dφ·d(cos θ). The density per steradian
//!   is then constant on each texel, p_ω = P/ΔΩ = Y/Σ(Y·ΔΩ): exactly piecewise constant, so a
//!   constant map gives 1/(4π) everywhere and [`EnvMapSampler::pdf`] needs no sin θ in a
//!   denominator (pbrt v1's p_uv/(2π² sin θ) divides by sin θ = 0 at the poles). Had
//!   θ been uniform inside the texel, the density would vary like 1/sin θ within it.
//!
//! Every density here says what it is a density with respect to: [`Distribution2D`] reports
//! area on \[0,1\]², [`EnvMapSampler`] reports solid angle (per steradian).
//!
//! # Edge cases
//! * Rows or texels of zero weight are never sampled and have density 0; an all-zero input,
//!   NaN, ±∞ or negative entries, a zero size or a length mismatch are errors, never panics.
//! * Random numbers are clamped to \[0, 1 − 2⁻²⁴\] (NaN → 0), so u = 1 samples fine, and sampled
//!   points lie in \[0,1)². Each `sample` returns exactly the f32 density that `pdf` gives for
//!   the returned point or direction.
//! * [`EnvMapSampler::pdf`] normalizes its argument; a zero, NaN or infinite vector has density
//!   0. The poles belong to column 0 of the first and last row.
//! * [`radical_inverse`] and [`folded_radical_inverse`] return 0 for a base below 2, and
//!   [`hammersley`] / [`folded_hammersley`] with n = 0 have first coordinate 0.

mod distribution;
mod envmap;
mod low_discrepancy;

pub use distribution::{Distribution2D, MAX_DISTRIBUTION_RESOLUTION};
pub use envmap::{EnvMapSampler, MAX_ENVMAP_RESOLUTION};
pub use low_discrepancy::{folded_hammersley, folded_radical_inverse, hammersley, radical_inverse};
