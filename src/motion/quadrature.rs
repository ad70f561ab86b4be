//! The uniform time grid and the quadrature weights for the effort integral ∫₀ᵀ f(t) dt ≈
//! Σ_k w_k f(t_k) on it.

use super::SOURCE;
use crate::{Error, Result};

/// `n_points ≥ 2` equally spaced times from 0 to `duration_s` inclusive, s. The last point is
/// exactly `duration_s`.
pub fn uniform_grid(n_points: usize, duration_s: f64) -> Result<Vec<f64>> {
    check(n_points, duration_s)?;
    let h = duration_s / (n_points - 1) as f64;
    let mut t: Vec<f64> = (0..n_points).map(|k| k as f64 * h).collect();
    t[n_points - 1] = duration_s;
    Ok(t)
}

/// Composite Simpson weights (s) on the uniform grid of [`uniform_grid`]:
/// - odd `n_points ≥ 3`: composite Simpson 1/3 rule;
/// - even `n_points ≥ 4`: Simpson 1/3 on the first n − 4 intervals and Simpson 3/8 on the last 3;
/// - `n_points == 2`: the trapezoidal rule.
///
/// For n ≥ 3 the rule is exact for polynomials of degree ≤ 3 and its error is O(h⁴) for
/// integrands with four continuous derivatives. The effort integrand contains q̈, which for a
/// cubic spline is only continuous (kinks at interior knots), so in practice the error there is
/// O(h²) locally around each knot; with ≥ 30 points it is far below the solver tolerance.
pub fn quadrature_weights(n_points: usize, duration_s: f64) -> Result<Vec<f64>> {
    check(n_points, duration_s)?;
    let n = n_points;
    let h = duration_s / (n - 1) as f64;
    let mut w = vec![0.0; n];
    if n == 2 {
        w[0] = 0.5 * h;
        w[1] = 0.5 * h;
        return Ok(w);
    }
    let n_intervals = n - 1;
    let simpson_intervals = if n_intervals.is_multiple_of(2) {
        n_intervals
    } else {
        n_intervals - 3
    };
    for pair in 0..simpson_intervals / 2 {
        let i = 2 * pair;
        w[i] += h / 3.0;
        w[i + 1] += 4.0 * h / 3.0;
        w[i + 2] += h / 3.0;
    }
    if simpson_intervals < n_intervals {
        let i = simpson_intervals;
        let c = 3.0 * h / 8.0;
        w[i] += c;
        w[i + 1] += 3.0 * c;
        w[i + 2] += 3.0 * c;
        w[i + 3] += c;
    }
    Ok(w)
}

fn check(n_points: usize, duration_s: f64) -> Result<()> {
    if n_points < 2 {
        return Err(Error::input(
            SOURCE,
            "number of grid points",
            format!("{n_points} is too few; need at least 2"),
        ));
    }
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(Error::input(
            SOURCE,
            "duration_s",
            format!("{duration_s} s is not allowed; the duration must be finite and > 0 s"),
        ));
    }
    Ok(())
}
