//! Standard normal CDF and its inverse: percentile = 100·Φ(z) (SPEC §1).

use crate::{Error, Result};

/// Percentile (0…100) of z-score `z`: 100·Φ(z), Φ(z) = erfc(−z/√2)/2 with musl's erfc (libm),
/// accurate to a few ulp in the tails too.
pub fn percentile_from_z(z: f64) -> f64 {
    100.0 * normal_cdf(z)
}

/// The standard normal CDF Φ(z).
fn normal_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / std::f64::consts::SQRT_2)
}

/// z-score of percentile `p` (strictly between 0 and 100): Φ⁻¹(p/100) by Acklam's rational
/// approximation (relative error 1.15e-9) refined with two Halley steps on the exact Φ.
pub fn z_from_percentile(p: f64) -> Result<f64> {
    if !p.is_finite() || p <= 0.0 || p >= 100.0 {
        return Err(Error::input(
            "percentile",
            "p",
            format!("{p} % is not a percentile: allowed strictly between 0 and 100 %"),
        ));
    }
    let prob = p / 100.0;
    let mut z = acklam(prob);
    for _ in 0..2 {
        // Halley step on f(z) = Φ(z) − prob; f' = φ(z), f'' = −z φ(z).
        let e = normal_cdf(z) - prob;
        let density = (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt();
        if density <= 0.0 {
            break;
        }
        let u = e / density;
        z -= u / (1.0 + 0.5 * z * u);
    }
    Ok(z)
}

/// Acklam's rational approximation of Φ⁻¹ on (0, 1).
fn acklam(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const P_LOW: f64 = 0.02425;
    if p < P_LOW {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - P_LOW {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        let q = (-2.0 * (1.0 - p).ln()).sqrt();
        -(((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    }
}
