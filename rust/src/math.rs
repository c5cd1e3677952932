//! Branch-free numerical kernels for the hot loops: written so that a loop over them
//! compiles to SIMD code on baseline x86-64, and giving the same bits whatever the vector
//! width (no fused multiply-adds, no reassociation).

/// `1.5 · 2^52`: adding and subtracting it rounds an `f64` below 2^51 in magnitude to the
/// nearest integer, and leaves that integer in the low bits of the sum.
pub const ROUND_SHIFT: f64 = 6_755_399_441_055_744.0;

/// `exp(x)` for `x <= 0` (NaN excepted), within 2 ulp of libm's: for normal results
/// within 2 ulp of the correctly rounded value, subnormal results included (scaled in two
/// steps), 0 below about -745.1 where the exact value rounds to 0.
///
/// Branch-free, so that loops over it vectorise (baseline x86-64 has no vector `exp`):
/// `x = n ln2 + r` with `|r| <= ln2 / 2` (Cody–Waite, `ln 2` in two parts), `exp(r)` by
/// its Taylor polynomial to degree 13 (truncation below 1e-17), and `2^n` as the product
/// of two powers of two built from exponent bits (each normal down to `n = -1080`).
#[inline(always)]
pub fn exp_nonpositive(x: f64) -> f64 {
    // ln 2 = LN2_HI + LN2_LO (fdlibm's split); LN2_HI has 32 significant bits, so
    // n · LN2_HI is exact.
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    // Below this, exp rounds to 0; the clamp keeps n within reach of the two scalings.
    let xc = x.max(-746.0);
    let k = xc * std::f64::consts::LOG2_E + ROUND_SHIFT;
    let n = k - ROUND_SHIFT;
    let r = (xc - n * LN2_HI) - n * LN2_LO;
    // Taylor coefficients 1/j!, j = 13 down to 2, in Horner form.
    let mut p = 1.0 / 6_227_020_800.0;
    for c in [
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
    ] {
        p = p * r + c;
    }
    let er = 1.0 + r + r * r * p;
    // 2^n = 2^n1 · 2^n2 with n1 about n / 2, both at least -541, so both are normal and
    // the first product exact; a subnormal result is rounded once, by the second. The
    // integers are read from the low bits of `n + ROUND_SHIFT` (no float-to-int
    // conversion, which baseline x86-64 cannot vectorise).
    let k1 = n * 0.5 + ROUND_SHIFT;
    let n1 = k1 - ROUND_SHIFT;
    let k2 = (n - n1) + ROUND_SHIFT;
    (er * power_of_two(k1)) * power_of_two(k2)
}

/// `2^m` for the integer `m` in [-1022, 1023] held as `k = m + ROUND_SHIFT`.
#[inline(always)]
fn power_of_two(k: f64) -> f64 {
    let m = k.to_bits().wrapping_sub(ROUND_SHIFT.to_bits());
    f64::from_bits(m.wrapping_add(1023) << 52)
}

/// `y.atan2(x)` for finite `y`, `x`, within 2 ulp of libm's (signed zeros as libm:
/// `atan2(±0, -0) = ±π`).
///
/// Branch-free, so that loops over it vectorise: `t = min(|x|, |y|) / max(|x|, |y|)` in
/// [0, 1], above 0.66 reduced by `atan t = π/4 + atan((t - 1)/(t + 1))`, Cephes' rational
/// approximation `atan u = u + u³ P(u²)/Q(u²)` (peak relative error 2.6e-18 on
/// |u| <= 0.66), then the octant and quadrant restored with π/2 and π in two parts.
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    /// `π/2 - FRAC_PI_2`: the part of π/2 below the last bit of the `f64`.
    const MOREBITS: f64 = 6.123_233_995_736_766e-17;
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ay > ax;
    let (num, den) = if swap { (ax, ay) } else { (ay, ax) };
    let t = if den > 0.0 { num / den } else { 0.0 };
    let reduce = t > 0.66;
    let u = if reduce { (t - 1.0) / (t + 1.0) } else { t };
    let z = u * u;
    let p = (((-8.750_608_600_031_904e-1 * z - 1.615_753_718_733_365e1) * z
        - 7.500_855_792_314_705e1)
        * z
        - 1.228_866_684_490_136e2)
        * z
        - 6.485_021_904_942_025e1;
    let q = ((((z + 2.485_846_490_142_306e1) * z + 1.650_270_098_316_988_6e2) * z
        + 4.328_810_604_912_903e2)
        * z
        + 4.853_903_996_359_137e2)
        * z
        + 1.945_506_571_482_614e2;
    let atan_u = u + u * (z * p / q);
    // atan t in [0, π/4].
    let a = if reduce {
        FRAC_PI_4 + (atan_u + 0.5 * MOREBITS)
    } else {
        atan_u
    };
    // The angle of (|x|, |y|) in [0, π/2], then of (x, |y|) in [0, π].
    let b = if swap { FRAC_PI_2 + (MOREBITS - a) } else { a };
    let c = if x.is_sign_negative() {
        PI + (2.0 * MOREBITS - b)
    } else {
        b
    };
    c.copysign(y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place (both finite and of one sign).
    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    #[test]
    fn exp_nonpositive_is_within_two_ulp_of_libm() {
        let mut worst = 0;
        let mut rng = crate::random::SplitMix64::new(7);
        let samples = (0..200_000).map(|k| -(k as f64) * 708.0 / 200_000.0);
        let random = (0..200_000).map(|_| -rng.next_f64() * 20.0);
        for x in samples
            .chain(random)
            .chain([0.0, -0.0, -1e-300, -5e-324, -708.0])
        {
            let (fast, libm) = (exp_nonpositive(x), x.exp());
            worst = worst.max(ulps(fast, libm));
        }
        // Subnormal results, down to where exp rounds to 0.
        for k in 0..=40_000 {
            let x = -708.0 - k as f64 * 38.0 / 40_000.0;
            worst = worst.max(ulps(exp_nonpositive(x), x.exp()));
        }
        assert!(worst <= 2, "worst error {worst} ulp");
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert_eq!(exp_nonpositive(-745.2), 0.0);
        assert_eq!(exp_nonpositive(-1e6), 0.0);
        assert_eq!(exp_nonpositive(f64::NEG_INFINITY), 0.0);
    }

    #[test]
    fn atan2_is_within_two_ulp_of_libm() {
        let mut rng = crate::random::SplitMix64::new(3);
        let mut worst = 0;
        let mut check = |y: f64, x: f64| {
            let (fast, libm) = (atan2(y, x), y.atan2(x));
            assert_eq!(fast.is_sign_negative(), libm.is_sign_negative(), "{y} {x}");
            worst = worst.max(ulps(fast.abs(), libm.abs()));
        };
        for _ in 0..400_000 {
            let scale = 10f64.powi((rng.next_f64() * 12.0) as i32 - 6);
            check(
                (rng.next_f64() - 0.5) * scale,
                (rng.next_f64() - 0.5) * scale,
            );
        }
        // Axes, diagonals, the reduction's edge, signed zeros, grid offsets.
        let specials = [
            0.0, -0.0, 1.0, -1.0, 0.66, -0.66, 0.4, -0.4, 1e-300, -3.0, 7.2,
        ];
        for &y in &specials {
            for &x in &specials {
                check(y, x);
            }
        }
        for iy in -20..=20 {
            for ix in -20..=20 {
                check(iy as f64 * 0.4, ix as f64 * 0.4);
            }
        }
        assert!(worst <= 2, "worst error {worst} ulp");
    }
}
