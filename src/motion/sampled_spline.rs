//! Derivatives of a sampled motion (a measured or imported one): a not-a-knot cubic spline through the samples, differentiated
//! analytically at the sample times (de Boor's slope formulation, as in MATLAB's `spline`).

/// Smallest number of samples for which [`spline_derivatives`] is defined.
pub const MIN_SPLINE_SAMPLES: usize = 4;

/// First and second time derivatives, at every sample, of the not-a-knot cubic spline through
/// `(t, y)`. `t` must increase strictly and have at least [`MIN_SPLINE_SAMPLES`] entries (the
/// caller checks; fewer panics). A cubic polynomial is reproduced exactly.
pub fn spline_derivatives(t: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = t.len();
    assert!(n >= MIN_SPLINE_SAMPLES && y.len() == n);
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let del: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
    // Tridiagonal system for the slopes s: sub[i]·s[i−1] + diag[i]·s[i] + sup[i]·s[i+1] = r[i].
    let (mut sub, mut diag, mut sup, mut r) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    diag[0] = h[1];
    sup[0] = h[0] + h[1];
    r[0] = ((h[0] + 2.0 * sup[0]) * h[1] * del[0] + h[0] * h[0] * del[1]) / sup[0];
    for i in 1..n - 1 {
        sub[i] = h[i];
        diag[i] = 2.0 * (h[i - 1] + h[i]);
        sup[i] = h[i - 1];
        r[i] = 3.0 * (h[i] * del[i - 1] + h[i - 1] * del[i]);
    }
    let (a, b) = (h[n - 2], h[n - 3]);
    sub[n - 1] = a + b;
    diag[n - 1] = b;
    r[n - 1] = (a * a * del[n - 3] + (2.0 * (a + b) + a) * b * del[n - 2]) / (a + b);
    // Thomas algorithm.
    for i in 1..n {
        let w = sub[i] / diag[i - 1];
        diag[i] -= w * sup[i - 1];
        r[i] -= w * r[i - 1];
    }
    let mut s = vec![0.0; n];
    s[n - 1] = r[n - 1] / diag[n - 1];
    for i in (0..n - 1).rev() {
        s[i] = (r[i] - sup[i] * s[i + 1]) / diag[i];
    }
    // Second derivative at the left end of each interval, and at the right end of the last.
    let mut acc = vec![0.0; n];
    for i in 0..n - 1 {
        acc[i] = (6.0 * del[i] - 4.0 * s[i] - 2.0 * s[i + 1]) / h[i];
    }
    let i = n - 2;
    acc[n - 1] = (-6.0 * del[i] + 2.0 * s[i] + 4.0 * s[i + 1]) / h[i];
    (s, acc)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_a_cubic_on_uneven_samples() {
        let t = [0.0, 0.1, 0.25, 0.3, 0.5, 0.65, 0.9];
        let f = |x: f64| 1.0 - 2.0 * x + 3.0 * x * x - 4.0 * x * x * x;
        let y: Vec<f64> = t.iter().map(|&x| f(x)).collect();
        let (v, a) = spline_derivatives(&t, &y);
        for (k, &x) in t.iter().enumerate() {
            assert!(
                (v[k] - (-2.0 + 6.0 * x - 12.0 * x * x)).abs() < 1e-10,
                "v at {x}"
            );
            assert!((a[k] - (6.0 - 24.0 * x)).abs() < 1e-9, "a at {x}");
        }
    }

    #[test]
    fn converges_on_a_sine() {
        let n = 201;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
        let y: Vec<f64> = t.iter().map(|x| (3.0 * x).sin()).collect();
        let (v, a) = spline_derivatives(&t, &y);
        for k in 0..n {
            assert!((v[k] - 3.0 * (3.0 * t[k]).cos()).abs() < 1e-5);
            assert!((a[k] + 9.0 * (3.0 * t[k]).sin()).abs() < 2e-2);
        }
    }
}
