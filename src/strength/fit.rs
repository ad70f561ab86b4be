//! Fitting SPEC §4's logistic surface to (angle, velocity, peak torque) rows by nonlinear least
//! squares: a variable-projection grid search for the starting point (for fixed bell centres and
//! widths the surface is linear in c1, c2, c5, c8), then Levenberg–Marquardt with the exact
//! Jacobian on all eight coefficients.

use nalgebra::{SMatrix, SVector};

use crate::{Error, Result};

/// Fewest rows a fit accepts (eight coefficients; twice that for a meaningful residual).
pub const MIN_FIT_ROWS: usize = 16;

/// One measured (or sampled) point of a strength surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitSample {
    /// Anatomical flexion angle, rad.
    pub angle_rad: f64,
    /// Velocity, rad/s (in the convention the caller fits in).
    pub velocity_rad_s: f64,
    /// Peak torque magnitude, N·m.
    pub torque_nm: f64,
    /// Standard deviation of the peak torque across subjects, N·m, if known.
    pub sd_nm: Option<f64>,
}

/// Result of [`fit_logistic`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LogisticFit {
    /// c1…c8 of SPEC §4 (c4, c7 > 0).
    pub coefficients: [f64; 8],
    /// Root-mean-square residual, N·m.
    pub rmse_nm: f64,
    /// Coefficient of determination.
    pub r_squared: f64,
    /// Largest absolute residual, N·m.
    pub max_abs_error_nm: f64,
    /// Largest absolute residual relative to the largest |torque| of the data.
    pub max_error_rel_peak: f64,
    /// Angle range covered by the data, rad.
    pub angle_range_rad: [f64; 2],
    /// Velocity range covered by the data, rad/s.
    pub velocity_range_rad_s: [f64; 2],
    /// Number of rows fitted.
    pub rows: usize,
    /// Levenberg–Marquardt iterations of the best start.
    pub iterations: usize,
    /// CV = mean of SD/torque over the rows, if every row had an SD.
    pub cv: Option<f64>,
}

/// Largest |angle| a `strength fit` row may have, rad (one full turn, as a motion's
/// `files::motion_csv::MAX_ANGLE_RAD`): a larger value in an `angle_rad` column is most
/// likely in degrees.
pub const MAX_FIT_ANGLE_RAD: f64 = std::f64::consts::TAU;
/// Largest |velocity| a `strength fit` row may have, rad/s (≈ 2 900 °/s; isokinetic
/// dynamometers test up to about 500 °/s): a larger value in a `velocity_rad_s` column is most
/// likely in °/s.
pub const MAX_FIT_VELOCITY_RAD_S: f64 = 50.0;

/// Read dynamometer rows from CSV text with a header naming the columns: `angle_rad` or
/// `angle_deg`; `velocity_rad_s` or `velocity_deg_s`; `torque_nm`; optional `sd_nm`. Lines
/// starting with `#` are comments. `source_name` names the file in errors. Angles are within
/// ±[`MAX_FIT_ANGLE_RAD`] and velocities within ±[`MAX_FIT_VELOCITY_RAD_S`]; at least one
/// torque is above 0.
pub fn read_fit_csv(text: &str, source_name: &str) -> Result<Vec<FitSample>> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (_, header) = lines
        .next()
        .ok_or_else(|| Error::input(source_name, "header", "the file is empty; expected a header line such as angle_rad,velocity_rad_s,torque_nm[,sd_nm]"))?;
    let names: Vec<String> = header
        .split(',')
        .map(|s| s.trim().to_ascii_lowercase())
        .collect();
    let find = |options: &[&str]| -> Option<(usize, f64)> {
        for (k, opt) in options.iter().enumerate() {
            if let Some(i) = names.iter().position(|n| n == opt) {
                let factor = if k == 0 {
                    1.0
                } else {
                    std::f64::consts::PI / 180.0
                };
                return Some((i, factor));
            }
        }
        None
    };
    let missing = |what: &str| {
        Error::input(
            source_name,
            format!("header, column {what}"),
            format!("missing; header is {header:?}; required columns: angle_rad|angle_deg, velocity_rad_s|velocity_deg_s, torque_nm; optional sd_nm"),
        )
    };
    let angle = find(&["angle_rad", "angle_deg"]).ok_or_else(|| missing("angle_rad"))?;
    let velocity =
        find(&["velocity_rad_s", "velocity_deg_s"]).ok_or_else(|| missing("velocity_rad_s"))?;
    let torque = find(&["torque_nm"]).ok_or_else(|| missing("torque_nm"))?;
    let sd = find(&["sd_nm"]);
    let mut rows = Vec::new();
    for (line_index, line) in lines {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let get = |(col, factor): (usize, f64)| -> Result<f64> {
            let cell = cells.get(col).ok_or_else(|| {
                Error::input(
                    source_name,
                    format!("line {}, column {}", line_index + 1, names[col]),
                    "missing value",
                )
            })?;
            let v: f64 = cell.parse().map_err(|_| {
                Error::input(
                    source_name,
                    format!("line {}, column {}", line_index + 1, names[col]),
                    format!("{cell:?} is not a number"),
                )
            })?;
            if !v.is_finite() {
                return Err(Error::input(
                    source_name,
                    format!("line {}, column {}", line_index + 1, names[col]),
                    format!("{cell:?} is not finite"),
                ));
            }
            Ok(v * factor)
        };
        let torque_nm = get(torque)?;
        if torque_nm < 0.0 {
            return Err(Error::input(
                source_name,
                format!("line {}, column torque_nm", line_index + 1),
                format!("{torque_nm} N·m: peak torque must be a magnitude ≥ 0"),
            ));
        }
        let sd_nm = match sd {
            Some(col) => {
                let v = get(col)?;
                if v < 0.0 {
                    return Err(Error::input(
                        source_name,
                        format!("line {}, column sd_nm", line_index + 1),
                        format!("{v} N·m: a standard deviation must be ≥ 0"),
                    ));
                }
                Some(v)
            }
            None => None,
        };
        // In the column's unit (rad or °, rad/s or °/s), with the likely mistake named where
        // the column says radians.
        let out_of_range = |col: (usize, f64), rad: [&str; 2], deg: [&str; 2]| {
            let given = cells.get(col.0).copied().unwrap_or_default();
            let ([unit, range], hint) = if col.1 == 1.0 {
                let name = names[col.0].replace("rad", "deg");
                (
                    rad,
                    format!(" (was it given in degrees? then name the column {name})"),
                )
            } else {
                (deg, String::new())
            };
            Error::input(
                source_name,
                format!("line {}, column {}", line_index + 1, names[col.0]),
                format!("{given} {unit} is outside the allowed range {range}{hint}"),
            )
        };
        let angle_rad = get(angle)?;
        if angle_rad.abs() > MAX_FIT_ANGLE_RAD {
            return Err(out_of_range(angle, ["rad", "±2π rad"], ["°", "±360°"]));
        }
        let velocity_rad_s = get(velocity)?;
        if velocity_rad_s.abs() > MAX_FIT_VELOCITY_RAD_S {
            return Err(out_of_range(
                velocity,
                ["rad/s", "±50 rad/s"],
                ["°/s", "±2 865 °/s"],
            ));
        }
        rows.push(FitSample {
            angle_rad,
            velocity_rad_s,
            torque_nm,
            sd_nm,
        });
    }
    if !rows.is_empty() && rows.iter().all(|r| r.torque_nm == 0.0) {
        return Err(Error::input(
            source_name,
            "column torque_nm",
            "every torque is 0 N·m: there is no strength to fit (at least one row must be above 0)",
        ));
    }
    Ok(rows)
}

fn bell(x: f64, a: f64, b: f64) -> f64 {
    super::surface::logistic_bell(x, a, b)
}

/// Model value and Jacobian row (∂/∂c1…c8) at one sample.
fn model_and_gradient(c: &[f64; 8], q: f64, v: f64) -> (f64, [f64; 8]) {
    let (uq, uv) = ((q - c[2]) / c[3], (v - c[5]) / c[6]);
    let lq = bell(q, c[2], c[3]);
    let lv = bell(v, c[5], c[6]);
    // L = sech²(u/2): dL/du = −L·tanh(u/2); u = (x − a)/b.
    let dlq_du = -lq * (0.5 * uq).tanh();
    let dlv_du = -lv * (0.5 * uv).tanh();
    let wq = c[1] + c[7] * lv;
    let wv = c[4] + c[7] * lq;
    let value = c[0] + c[1] * lq + c[4] * lv + c[7] * lq * lv;
    let g = [
        1.0,
        lq,
        wq * dlq_du * (-1.0 / c[3]),
        wq * dlq_du * (-uq / c[3]),
        lv,
        wv * dlv_du * (-1.0 / c[6]),
        wv * dlv_du * (-uv / c[6]),
        lq * lv,
    ];
    (value, g)
}

fn cost(c: &[f64; 8], samples: &[FitSample], weights: &[f64]) -> f64 {
    samples
        .iter()
        .zip(weights)
        .map(|(s, w)| {
            let (m, _) = model_and_gradient(c, s.angle_rad, s.velocity_rad_s);
            w * (m - s.torque_nm).powi(2)
        })
        .sum()
}

fn span(values: impl Iterator<Item = f64>) -> [f64; 2] {
    values.fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], x| {
        [lo.min(x), hi.max(x)]
    })
}

fn distinct_count(mut values: Vec<f64>) -> usize {
    values.sort_by(f64::total_cmp);
    values.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * (1.0 + b.abs()));
    values.len()
}

/// Fit c1…c8 of SPEC §4 to `samples` (at least [`MIN_FIT_ROWS`] rows, at least three distinct
/// angles and three distinct velocities). `source_name` names the data in errors.
pub fn fit_logistic(samples: &[FitSample], source_name: &str) -> Result<LogisticFit> {
    fit_logistic_with(samples, source_name, 0)
}

/// As [`fit_logistic`], then `minimax_rounds` rounds of Lawson's iteratively reweighted least
/// squares (weights ← weights·|residual|), which moves the fit toward the smallest worst-case
/// error; the round with the smallest worst error is kept (0 rounds = plain least squares).
pub fn fit_logistic_with(
    samples: &[FitSample],
    source_name: &str,
    minimax_rounds: usize,
) -> Result<LogisticFit> {
    if samples.len() < MIN_FIT_ROWS {
        return Err(Error::input(
            source_name,
            "rows",
            format!(
                "{} data rows are too few to fit the 8-coefficient logistic surface; at least {MIN_FIT_ROWS} are required",
                samples.len()
            ),
        ));
    }
    for (field, n) in [
        (
            "angle",
            distinct_count(samples.iter().map(|s| s.angle_rad).collect()),
        ),
        (
            "velocity",
            distinct_count(samples.iter().map(|s| s.velocity_rad_s).collect()),
        ),
    ] {
        if n < 3 {
            return Err(Error::input(
                source_name,
                format!("column {field}"),
                format!("only {n} distinct {field} values; at least 3 are needed to fit the surface's {field} shape"),
            ));
        }
    }
    let qr = span(samples.iter().map(|s| s.angle_rad));
    let vr = span(samples.iter().map(|s| s.velocity_rad_s));
    let mut weights = vec![1.0; samples.len()];
    let starts = grid_starts(samples, qr, vr);
    let mut best: Option<([f64; 8], f64, usize)> = None;
    for start in starts {
        let (c, f, it) = levenberg_marquardt(start, samples, &weights);
        if best.as_ref().is_none_or(|b| f < b.1) {
            best = Some((c, f, it));
        }
    }
    let (mut c, _, iterations) =
        best.ok_or_else(|| Error::Numerical("logistic fit: no starting point".into()))?;
    let max_error = |c: &[f64; 8]| -> f64 {
        samples
            .iter()
            .map(|s| (model_and_gradient(c, s.angle_rad, s.velocity_rad_s).0 - s.torque_nm).abs())
            .fold(0.0, f64::max)
    };
    let mut best_max = max_error(&c);
    let mut current = c;
    for _ in 0..minimax_rounds {
        let mut total = 0.0;
        for (w, s) in weights.iter_mut().zip(samples) {
            let r =
                (model_and_gradient(&current, s.angle_rad, s.velocity_rad_s).0 - s.torque_nm).abs();
            *w *= r.max(1e-9 * best_max);
            total += *w;
        }
        let n = samples.len() as f64;
        weights.iter_mut().for_each(|w| *w *= n / total);
        current = levenberg_marquardt(current, samples, &weights).0;
        let m = max_error(&current);
        if m < best_max {
            best_max = m;
            c = current;
        }
    }
    c[3] = c[3].abs();
    c[6] = c[6].abs();
    let n = samples.len() as f64;
    let mean = samples.iter().map(|s| s.torque_nm).sum::<f64>() / n;
    let ss_tot: f64 = samples.iter().map(|s| (s.torque_nm - mean).powi(2)).sum();
    let mut ss_res = 0.0;
    let mut max_abs: f64 = 0.0;
    let mut peak: f64 = 0.0;
    for s in samples {
        let (m, _) = model_and_gradient(&c, s.angle_rad, s.velocity_rad_s);
        ss_res += (m - s.torque_nm).powi(2);
        max_abs = max_abs.max((m - s.torque_nm).abs());
        peak = peak.max(s.torque_nm.abs());
    }
    let cv = if samples.iter().all(|s| s.sd_nm.is_some()) {
        let ratios: Vec<f64> = samples
            .iter()
            .filter(|s| s.torque_nm > 0.0)
            .map(|s| s.sd_nm.unwrap_or(0.0) / s.torque_nm)
            .collect();
        (!ratios.is_empty()).then(|| ratios.iter().sum::<f64>() / ratios.len() as f64)
    } else {
        None
    };
    if c.iter().any(|x| !x.is_finite()) {
        return Err(Error::Numerical(format!(
            "{source_name}: the logistic fit diverged"
        )));
    }
    Ok(LogisticFit {
        coefficients: c,
        rmse_nm: (ss_res / n).sqrt(),
        r_squared: if ss_tot > 0.0 {
            1.0 - ss_res / ss_tot
        } else {
            1.0
        },
        max_abs_error_nm: max_abs,
        max_error_rel_peak: if peak > 0.0 { max_abs / peak } else { 0.0 },
        angle_range_rad: qr,
        velocity_range_rad_s: vr,
        rows: samples.len(),
        iterations,
        cv,
    })
}

/// Starting points: for a grid of (c3, c4, c6, c7) solve the linear least squares in
/// (c1, c2, c5, c8); return the best few.
fn grid_starts(samples: &[FitSample], qr: [f64; 2], vr: [f64; 2]) -> Vec<[f64; 8]> {
    let grid = |r: [f64; 2]| -> (Vec<f64>, Vec<f64>) {
        let w = r[1] - r[0];
        let centres = (0..9)
            .map(|k| r[0] - 0.5 * w + 2.0 * w * k as f64 / 8.0)
            .collect();
        let widths = [0.08, 0.15, 0.3, 0.6, 1.2, 2.5]
            .iter()
            .map(|f| f * w)
            .collect();
        (centres, widths)
    };
    let (qa, qb) = grid(qr);
    let (va, vb) = grid(vr);
    let bells =
        |a: &[f64], b: &[f64], x: &dyn Fn(&FitSample) -> f64| -> Vec<(f64, f64, Vec<f64>)> {
            let mut out = Vec::new();
            for &ai in a {
                for &bi in b {
                    out.push((ai, bi, samples.iter().map(|s| bell(x(s), ai, bi)).collect()));
                }
            }
            out
        };
    let lq_all = bells(&qa, &qb, &|s| s.angle_rad);
    let lv_all = bells(&va, &vb, &|s| s.velocity_rad_s);
    let mut scored: Vec<(f64, [f64; 8])> = Vec::new();
    for (a1, b1, lq) in &lq_all {
        for (a2, b2, lv) in &lv_all {
            let mut ata = SMatrix::<f64, 4, 4>::zeros();
            let mut atb = SVector::<f64, 4>::zeros();
            for (i, s) in samples.iter().enumerate() {
                let row = SVector::<f64, 4>::new(1.0, lq[i], lv[i], lq[i] * lv[i]);
                ata += row * row.transpose();
                atb += row * s.torque_nm;
            }
            let ridge = 1e-10 * ata.trace().max(1e-300);
            for k in 0..4 {
                ata[(k, k)] += ridge;
            }
            let Some(chol) = ata.cholesky() else { continue };
            let x = chol.solve(&atb);
            let c = [x[0], x[1], *a1, *b1, x[2], *a2, *b2, x[3]];
            let f = cost(&c, samples, &vec![1.0; samples.len()]);
            if f.is_finite() {
                scored.push((f, c));
            }
        }
    }
    scored.sort_by(|a, b| a.0.total_cmp(&b.0));
    scored.into_iter().take(6).map(|(_, c)| c).collect()
}

/// Levenberg–Marquardt (Marquardt's diagonal scaling) from `start`; returns (c, cost, iterations).
fn levenberg_marquardt(
    start: [f64; 8],
    samples: &[FitSample],
    weights: &[f64],
) -> ([f64; 8], f64, usize) {
    let mut c = start;
    let mut f = cost(&c, samples, weights);
    let mut lambda = 1e-3;
    let mut iterations = 0;
    for it in 0..500 {
        iterations = it + 1;
        let mut jtj = SMatrix::<f64, 8, 8>::zeros();
        let mut jtr = SVector::<f64, 8>::zeros();
        for (s, w) in samples.iter().zip(weights) {
            let (m, g) = model_and_gradient(&c, s.angle_rad, s.velocity_rad_s);
            let g = SVector::<f64, 8>::from(g);
            jtj += g * g.transpose() * *w;
            jtr += g * (m - s.torque_nm) * *w;
        }
        let mut improved = false;
        while lambda < 1e12 {
            let mut a = jtj;
            for k in 0..8 {
                a[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
            }
            let Some(chol) = a.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let step = chol.solve(&(-jtr));
            let mut trial = c;
            for k in 0..8 {
                trial[k] += step[k];
            }
            let ft = cost(&trial, samples, weights);
            if ft.is_finite() && ft < f && trial[3] != 0.0 && trial[6] != 0.0 {
                let rel = (f - ft) / f.max(1e-300);
                c = trial;
                f = ft;
                lambda = (lambda / 3.0).max(1e-12);
                improved = true;
                if rel < 1e-13 {
                    return (c, f, iterations);
                }
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    (c, f, iterations)
}
