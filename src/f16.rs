//! IEEE 754 binary16 (f16) conversions in plain Rust, for the f16 textures the passes upload
//! and read back (the CPU twins round through them exactly as the GPU does). Pure: no wgpu.

/// IEEE 754 binary16 from f32, rounding to nearest even; NaN stays NaN, overflow saturates to
/// the largest finite half (65504), so a light texture never holds ∞.
pub fn f32_to_f16(x: f32) -> u16 {
    let bits = x.to_bits();
    let sign = ((bits >> 16) & 0x8000) as u16;
    if x.is_nan() {
        return sign | 0x7e00;
    }
    let a = x.abs();
    if a >= 65520.0 {
        return sign | 0x7bff;
    }
    if a < 6.103_515_6e-5 {
        // Subnormal half: a multiple of 2^-24, rounded to nearest even by the float conversion.
        let m = (a * 16_777_216.0).round_ties_even() as u16;
        return sign | m;
    }
    let exp = ((bits >> 23) & 0xff) as i32 - 127 + 15;
    let mant = bits & 0x7f_ffff;
    // Round the 23-bit mantissa to 10 bits, ties to even; a carry bumps the exponent.
    let round = mant & 0x1fff;
    let mut half = ((exp as u32) << 10) | (mant >> 13);
    if round > 0x1000 || (round == 0x1000 && (half & 1) == 1) {
        half += 1;
    }
    sign | half as u16
}

/// f32 from IEEE 754 binary16 (exact).
pub fn f16_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = i32::from((h >> 10) & 0x1f);
    let mant = f32::from(h & 0x3ff);
    sign * match exp {
        0 => mant * 2f32.powi(-24),
        31 => {
            if mant == 0.0 {
                f32::INFINITY
            } else {
                f32::NAN
            }
        }
        e => (1.0 + mant / 1024.0) * 2f32.powi(e - 15),
    }
}

#[cfg(test)]
mod tests {
    use super::{f16_to_f32, f32_to_f16};

    #[test]
    fn f16_round_trips() {
        for x in [0.0f32, 1.0, -2.0, 0.5, 65504.0, 2f32.powi(-24), 3.140625] {
            assert_eq!(f16_to_f32(f32_to_f16(x)), x);
        }
    }

    #[test]
    fn f16_conversion_is_exact_where_it_must_be() {
        assert_eq!(f32_to_f16(0.0), 0);
        assert_eq!(f32_to_f16(1.0), 0x3c00);
        assert_eq!(f32_to_f16(-2.0), 0xc000);
        assert_eq!(f32_to_f16(0.5), 0x3800);
        assert_eq!(f32_to_f16(65504.0), 0x7bff);
        assert_eq!(f32_to_f16(1e9), 0x7bff);
        assert_eq!(f32_to_f16(2f32.powi(-24)), 1);
        // 1 + 2^-11 is a tie between 1 and 1 + 2^-10: rounds to even (1).
        assert_eq!(f32_to_f16(1.0 + 2f32.powi(-11)), 0x3c00);
        assert_eq!(f32_to_f16(1.0 + 3.0 * 2f32.powi(-11)), 0x3c02);
        assert!(f32_to_f16(f32::NAN) & 0x7c00 == 0x7c00);
    }
}
