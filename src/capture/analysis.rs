//! The measured lift's own answer (SPEC §6, measured motion): inverse dynamics of the measured,
//! filtered joint trajectories with the box load on between lift-off and placement, the
//! required z of each joint over time, the whole-body requirement and the limiting joint, and,
//! with force plates, the measured against the model's ground reaction.
//!
//! - **Derivatives.** Velocities and accelerations of the measured coordinates by second-order
//!   central differences (one-sided at the ends) of the filtered samples.
//! - **Required z.** At each instant t and each limited joint i, z_i(t) is the smallest z with
//!   τ_L,i(z, q, q̇) ≤ τ_i(t) ≤ τ_U,i(z, q, q̇). The strength limits are linear in z,
//!   τ_U(z) = τ_U(0)·(1 + z·CV_U) (floored at 0), so z_i = (τ_i/τ_U(0) − 1)/CV_U for a
//!   model-positive torque and likewise with τ_L for a negative one; CV comes from the database
//!   through its own `limits` (evaluated at z = 0 and z = 1). The least a joint can need is the
//!   z at which its strength is zero, −1/CV.
//! - **Whole body.** z* = max over joints and over the lift's frames of z_i(t); the limiting
//!   joint is where the maximum is, and its interval is the run of frames around the maximum
//!   where that joint's z_i(t) stays within [`LIMITING_BAND_Z`] of it.
//! - **Plates.** Measured and model vertical and horizontal GRF and CoP vs ZMP at the trial's
//!   frames: RMS differences (N and % body weight), correlation, and the lag (s) that maximises
//!   the cross-correlation of the vertical forces (positive: the plate lags the model).

use super::plates::PlanarPlates;
use crate::dynamics::{body_points, inverse_dynamics, JointState};
use crate::model::{Dof, Model, NDOF};
use crate::strength::{percentile_from_z, BodySize, StrengthDb, StrengthJoint};
use crate::GRAVITY_M_S2;
use serde::Serialize;

/// The limiting interval: frames where the limiting joint's requirement is within this much
/// of its peak (z units).
pub const LIMITING_BAND_Z: f64 = 0.1;

/// The strength-limited joints and their coordinates, in the model's order
/// ([`StrengthJoint::WITH_DOF`]).
pub const LIMITED_JOINTS: [(Dof, StrengthJoint); 6] = StrengthJoint::WITH_DOF;

/// A measured motion: times and full states (q, q̇, q̈) of the model's ten coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct MeasuredMotion {
    /// Times, s.
    pub times_s: Vec<f64>,
    /// States (m, rad; m/s, rad/s; m/s², rad/s²).
    pub states: Vec<JointState<f64>>,
}

impl MeasuredMotion {
    /// The motion from sampled coordinates, velocities and accelerations by second-order
    /// central differences (one-sided second-order at the ends; at least 3 samples).
    pub fn from_coordinates(times_s: &[f64], q: &[[f64; NDOF]]) -> Self {
        let n = q.len();
        let d = |x: &dyn Fn(usize) -> [f64; NDOF]| -> Vec<[f64; NDOF]> {
            (0..n)
                .map(|i| {
                    if n < 3 {
                        return [0.0; NDOF];
                    }
                    let (a, b, c) = if i == 0 {
                        (0, 1, 2)
                    } else if i == n - 1 {
                        (n - 3, n - 2, n - 1)
                    } else {
                        (i - 1, i, i + 1)
                    };
                    let (ta, tb, tc) = (times_s[a], times_s[b], times_s[c]);
                    let t = times_s[i];
                    // Derivative of the quadratic through (ta, tb, tc) at t.
                    let wa = (2.0 * t - tb - tc) / ((ta - tb) * (ta - tc));
                    let wb = (2.0 * t - ta - tc) / ((tb - ta) * (tb - tc));
                    let wc = (2.0 * t - ta - tb) / ((tc - ta) * (tc - tb));
                    let (xa, xb, xc) = (x(a), x(b), x(c));
                    std::array::from_fn(|k| wa * xa[k] + wb * xb[k] + wc * xc[k])
                })
                .collect()
        };
        let qd = d(&|i| q[i]);
        let qdd = d(&|i| qd[i]);
        Self {
            times_s: times_s.to_vec(),
            states: (0..n)
                .map(|i| JointState {
                    q: q[i],
                    qd: qd[i],
                    qdd: qdd[i],
                })
                .collect(),
        }
    }
}

/// The box load of a lift: on the hands between lift-off and placement.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LoadSchedule {
    /// Box mass, kg.
    pub box_mass_kg: f64,
    /// Lift-off time, s.
    pub on_s: f64,
    /// Placement time, s.
    pub off_s: f64,
}

impl LoadSchedule {
    /// Box mass at time `t_s`, kg (on for on_s ≤ t ≤ off_s).
    pub fn mass_at(&self, t_s: f64) -> f64 {
        if (self.on_s..=self.off_s).contains(&t_s) {
            self.box_mass_kg
        } else {
            0.0
        }
    }
}

/// One joint's requirement over the lift.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JointRequirement {
    /// Joint name (spine, shoulder, elbow, hip, knee, ankle).
    pub joint: String,
    /// Largest z_i(t) over the lift.
    pub max_z: f64,
    /// Time of the largest, s.
    pub at_s: f64,
    /// Torque then, N·m (model sign, both sides).
    pub torque_n_m: f64,
    /// Anatomical direction of that torque, e.g. "hip extension".
    pub direction: String,
}

/// Why a Pearson correlation has no value: it divides by each signal's spread, which a
/// constant signal (a flat marker trial's model force, a plate read as a constant) lacks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CorrelationUndefined {
    /// Fewer than two frames compared.
    TooFewFrames,
    /// The measured force is the same at every frame compared.
    MeasuredConstant,
    /// The model's force is the same at every frame compared.
    ModelConstant,
    /// Both are.
    BothConstant,
    /// The sums overflow (a force far beyond any plate's range, which the plate readers
    /// refuse): no finite coefficient.
    NotFinite,
}

impl std::fmt::Display for CorrelationUndefined {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            CorrelationUndefined::TooFewFrames => "fewer than two frames to compare",
            CorrelationUndefined::MeasuredConstant => "the measured force is constant",
            CorrelationUndefined::ModelConstant => "the model's force is constant",
            CorrelationUndefined::BothConstant => "the measured and the model's force are constant",
            CorrelationUndefined::NotFinite => {
                "the forces are too large for a finite value (not a plate's range)"
            }
        })
    }
}

/// A Pearson correlation coefficient (−1…1), or why there is none. In JSON a number, or
/// `null` when undefined (never NaN, which is not JSON).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Correlation {
    /// The coefficient.
    Defined(f64),
    /// No coefficient, and why.
    Undefined(CorrelationUndefined),
}

impl Correlation {
    /// The coefficient, if defined.
    pub fn value(&self) -> Option<f64> {
        match self {
            Correlation::Defined(r) => Some(*r),
            Correlation::Undefined(_) => None,
        }
    }
}

impl std::fmt::Display for Correlation {
    /// `r = 0.987`, or `r undefined: the measured force is constant`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Correlation::Defined(r) => write!(f, "r = {r:.3}"),
            Correlation::Undefined(why) => write!(f, "r undefined: {why}"),
        }
    }
}

impl Serialize for Correlation {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        self.value().serialize(s)
    }
}

/// Measured vs model ground reaction over the lift. A quantity that the frames compared do not
/// define is `None` (`null` in JSON), never NaN: every RMS when no frame of the lift has a
/// loaded plate, the CoP's when no loaded frame has a CoP, a correlation of a constant force
/// (see [`Correlation`]), the lag when no shift has a correlation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlateComparison {
    /// Frames compared (loaded plate, inside the lift).
    pub frames: usize,
    /// Frames of the lift without a plate sample (the plate files end before them or begin
    /// after them, or a sample is missing): not compared.
    pub frames_without_sample: usize,
    /// RMS of measured − model vertical GRF, N.
    pub rms_vertical_n: Option<f64>,
    /// The same, % body weight.
    pub rms_vertical_pct_bw: Option<f64>,
    /// The same, % of the measured vertical GRF's own RMS.
    pub rms_vertical_pct_of_measured: Option<f64>,
    /// RMS of measured − model horizontal GRF, N.
    pub rms_horizontal_n: Option<f64>,
    /// The same, % body weight.
    pub rms_horizontal_pct_bw: Option<f64>,
    /// Pearson correlation of measured and model vertical GRF.
    pub correlation_vertical: Correlation,
    /// Pearson correlation of measured and model horizontal GRF.
    pub correlation_horizontal: Correlation,
    /// RMS of CoP − ZMP (forward), m.
    pub rms_cop_zmp_m: Option<f64>,
    /// Lag maximising the vertical cross-correlation, s (positive: the plate lags).
    pub lag_s: Option<f64>,
    /// Measured vertical and horizontal GRF per frame of the lift, N (NaN where unloaded).
    pub measured_grf_n: Vec<[f64; 2]>,
    /// Measured CoP per frame of the lift, forward, m (NaN where unloaded).
    pub measured_cop_z_m: Vec<f64>,
}

/// The measured lift's answer for one repetition.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LiftAnalysis {
    /// Lift-off and placement, s.
    pub start_s: f64,
    /// See `start_s`.
    pub end_s: f64,
    /// Box load used.
    pub load: LoadSchedule,
    /// Times of the lift's frames, s.
    pub times_s: Vec<f64>,
    /// Joint torques q1…q7 per frame, N·m, model sign, both sides.
    pub joint_torques_n_m: Vec<[f64; 7]>,
    /// Model GRF (horizontal, vertical) per frame, N.
    pub grf_n: Vec<[f64; 2]>,
    /// Model ZMP per frame, forward, m.
    pub zmp_z_m: Vec<f64>,
    /// Required z of spine, shoulder, elbow, hip, knee, ankle per frame.
    pub required_z: Vec<[f64; 6]>,
    /// Each joint's requirement.
    pub joints: Vec<JointRequirement>,
    /// Whole-body required z (max over joints and time).
    pub z: f64,
    /// Its percentile, %.
    pub percentile: f64,
    /// The joint that sets it.
    pub limiting_joint: String,
    /// Interval over which the limiting joint stays within [`LIMITING_BAND_Z`] of z, s.
    pub limiting_interval_s: [f64; 2],
    /// Frames whose angle or velocity lay outside a strength surface's valid range.
    pub frames_out_of_strength_range: usize,
    /// Measured vs model ground reaction, if plates were given.
    pub plates: Option<PlateComparison>,
}

/// Required z of each limited joint for torques `tau` (model sign) at state `state`.
pub fn required_z(
    model: &Model,
    db: &StrengthDb,
    body: &BodySize,
    state: &JointState<f64>,
    tau: &[f64; NDOF],
) -> ([f64; 6], bool) {
    let mut out = [0.0; 6];
    let mut outside = false;
    for (k, (dof, joint)) in LIMITED_JOINTS.iter().enumerate() {
        let i = dof.index();
        let Some(anatomy) = model.joint_anatomy(*dof) else {
            continue;
        };
        let angle = anatomy.flexion_angle(state.q[i]);
        let vel = anatomy.flexion_velocity(state.qd[i]);
        let l0 = db.limits(*joint, body, angle, vel, 0.0);
        let l1 = db.limits(*joint, body, angle, vel, 1.0);
        outside |= l0.out_of_range;
        let t = tau[i];
        let (base, at1) = if t >= 0.0 {
            (l0.upper, l1.upper)
        } else {
            (l0.lower, l1.lower)
        };
        let cv = if base != 0.0 { at1 / base - 1.0 } else { 0.0 };
        out[k] = if base == 0.0 || cv <= 0.0 {
            if t.abs() <= base.abs() {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            }
        } else {
            ((t / base - 1.0) / cv).max(-1.0 / cv)
        };
    }
    (out, outside)
}

/// Root mean square; `None` of no values.
/// Root mean square; `None` for no value, or when it is not finite (values so large that the
/// squares overflow): never inf or NaN as if it were a number.
fn rms(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x * x;
        n += 1;
    }
    (n > 0)
        .then(|| (s / n as f64).sqrt())
        .filter(|r| r.is_finite())
}

/// Pearson correlation of `measured` and `model` (equal lengths).
fn correlation(measured: &[f64], model: &[f64]) -> Correlation {
    let n = measured.len() as f64;
    if measured.len() < 2 {
        return Correlation::Undefined(CorrelationUndefined::TooFewFrames);
    }
    let (ma, mb) = (
        measured.iter().sum::<f64>() / n,
        model.iter().sum::<f64>() / n,
    );
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in measured.iter().zip(model) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    if ![ma, mb, sab, saa, sbb].iter().all(|v| v.is_finite()) {
        // 1e300 N: saa = inf made sab / inf "r = 0.000".
        return Correlation::Undefined(CorrelationUndefined::NotFinite);
    }
    // Constant: a spread below round-off of the signal's size (a flat marker trial's model
    // force varies by ~1e-13 N after filtering and differentiation).
    let constant = |sxx: f64, mean: f64| (sxx / n).sqrt() <= 1e-9 * mean.abs().max(1.0);
    match (constant(saa, ma), constant(sbb, mb)) {
        (true, true) => Correlation::Undefined(CorrelationUndefined::BothConstant),
        (true, false) => Correlation::Undefined(CorrelationUndefined::MeasuredConstant),
        (false, true) => Correlation::Undefined(CorrelationUndefined::ModelConstant),
        (false, false) => Correlation::Defined(sab / (saa * sbb).sqrt()),
    }
}

/// Analyse one lift: `motion` over the whole trial, the lift's frames `start..=end`, the load.
/// `plates` (already in the sagittal frame and at the trial's frame times) adds the comparison.
pub fn analyse_lift(
    model: &Model,
    db: &StrengthDb,
    motion: &MeasuredMotion,
    (start, end): (usize, usize),
    load: LoadSchedule,
    plates: Option<&PlanarPlates>,
) -> LiftAnalysis {
    let body = BodySize {
        mass_kg: model.subject.mass_kg,
        stature_m: model.subject.stature_m,
    };
    let end = end.min(motion.times_s.len().saturating_sub(1));
    let frames: Vec<usize> = (start..=end).collect();
    let mut torques = Vec::with_capacity(frames.len());
    let mut grf = Vec::with_capacity(frames.len());
    let mut zmp = Vec::with_capacity(frames.len());
    let mut req = Vec::with_capacity(frames.len());
    let mut out_of_range = 0;
    for &i in &frames {
        let s = &motion.states[i];
        let id = inverse_dynamics(model, s, load.mass_at(motion.times_s[i]));
        torques.push(std::array::from_fn(|k| id.tau[3 + k]));
        grf.push(id.grf.force_n);
        zmp.push(id.grf.zmp_z_m);
        let (z, outside) = required_z(model, db, &body, s, &id.tau);
        out_of_range += usize::from(outside);
        req.push(z);
    }
    let times: Vec<f64> = frames.iter().map(|&i| motion.times_s[i]).collect();
    let mut joints = Vec::new();
    let (mut best_k, mut best_f, mut best_z) = (0, 0, f64::NEG_INFINITY);
    for (k, (dof, joint)) in LIMITED_JOINTS.iter().enumerate() {
        let (mut f, mut z) = (0, f64::NEG_INFINITY);
        for (j, r) in req.iter().enumerate() {
            if r[k] > z {
                z = r[k];
                f = j;
            }
        }
        let tau = torques
            .get(f)
            .map_or(0.0, |t: &[f64; 7]| t[dof.index() - 3]);
        joints.push(JointRequirement {
            joint: joint.name().to_string(),
            max_z: z,
            at_s: times.get(f).copied().unwrap_or(f64::NAN),
            torque_n_m: tau,
            direction: model
                .joint_anatomy(*dof)
                .map(|a| a.direction_name(tau))
                .unwrap_or_default(),
        });
        if z > best_z {
            (best_k, best_f, best_z) = (k, f, z);
        }
    }
    let (mut a, mut b) = (best_f, best_f);
    while a > 0 && req[a - 1][best_k] >= best_z - LIMITING_BAND_Z {
        a -= 1;
    }
    while b + 1 < req.len() && req[b + 1][best_k] >= best_z - LIMITING_BAND_Z {
        b += 1;
    }
    let plates = plates.map(|p| compare_plates(model, &frames, &times, &grf, &zmp, p));
    LiftAnalysis {
        start_s: times.first().copied().unwrap_or(f64::NAN),
        end_s: times.last().copied().unwrap_or(f64::NAN),
        load,
        limiting_interval_s: [
            times.get(a).copied().unwrap_or(f64::NAN),
            times.get(b).copied().unwrap_or(f64::NAN),
        ],
        times_s: times,
        joint_torques_n_m: torques,
        grf_n: grf,
        zmp_z_m: zmp,
        required_z: req,
        joints,
        z: best_z,
        percentile: percentile_from_z(best_z),
        limiting_joint: LIMITED_JOINTS[best_k].1.name().to_string(),
        frames_out_of_strength_range: out_of_range,
        plates,
    }
}

fn compare_plates(
    model: &Model,
    frames: &[usize],
    times: &[f64],
    grf: &[[f64; 2]],
    zmp: &[f64],
    p: &PlanarPlates,
) -> PlateComparison {
    let bw = model.subject.mass_kg * GRAVITY_M_S2;
    let measured: Vec<[f64; 2]> = frames.iter().map(|&i| p.force_n[i]).collect();
    let cop: Vec<f64> = frames.iter().map(|&i| p.cop_z_m[i]).collect();
    let ok: Vec<usize> = (0..frames.len())
        .filter(|&j| measured[j][1].is_finite() && measured[j][1] > 0.0)
        .collect();
    let dv = || ok.iter().map(|&j| measured[j][1] - grf[j][1]);
    let dh = || ok.iter().map(|&j| measured[j][0] - grf[j][0]);
    let rms_v = rms(dv());
    let rms_h = rms(dh());
    let mv: Vec<f64> = ok.iter().map(|&j| measured[j][1]).collect();
    let gv: Vec<f64> = ok.iter().map(|&j| grf[j][1]).collect();
    let mh: Vec<f64> = ok.iter().map(|&j| measured[j][0]).collect();
    let gh: Vec<f64> = ok.iter().map(|&j| grf[j][0]).collect();
    let rms_cop = rms(ok
        .iter()
        .filter(|&&j| cop[j].is_finite())
        .map(|&j| cop[j] - zmp[j]));
    // Lag: shift the measured series against the model's, ±0.3 s in frames.
    let dt = if times.len() >= 2 {
        (times[times.len() - 1] - times[0]) / (times.len() - 1) as f64
    } else {
        f64::NAN
    };
    let max_shift = if dt > 0.0 {
        ((0.3 / dt).round() as isize).min(frames.len() as isize / 3)
    } else {
        0
    };
    // The best shift and its correlation; none if no shift has a correlation.
    let mut best: Option<(isize, f64)> = None;
    let first = frames.first().copied().unwrap_or(0) as isize;
    for shift in -max_shift..=max_shift {
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for (j, g) in grf.iter().enumerate() {
            let i = first + j as isize + shift;
            if i < 0 || i as usize >= p.force_n.len() {
                continue;
            }
            let m = p.force_n[i as usize][1];
            if m.is_finite() {
                a.push(m);
                b.push(g[1]);
            }
        }
        if let Some(c) = correlation(&a, &b).value() {
            if best.is_none_or(|(_, b)| c > b) {
                best = Some((shift, c));
            }
        }
    }
    // The measured vertical force is > 0 at every frame compared, so its RMS is too.
    let mrms = rms(mv.iter().copied()).filter(|&m| m > 0.0);
    let lag_s = best
        .map(|(shift, _)| shift as f64 * dt)
        .filter(|l| l.is_finite());
    let finite = |x: f64| x.is_finite().then_some(x);
    PlateComparison {
        frames: ok.len(),
        frames_without_sample: measured.iter().filter(|m| !m[1].is_finite()).count(),
        rms_vertical_n: rms_v,
        rms_vertical_pct_bw: rms_v.map(|r| 100.0 * r / bw),
        rms_vertical_pct_of_measured: rms_v.zip(mrms).and_then(|(r, m)| finite(100.0 * r / m)),
        rms_horizontal_n: rms_h,
        rms_horizontal_pct_bw: rms_h.map(|r| 100.0 * r / bw),
        correlation_vertical: correlation(&mv, &gv),
        correlation_horizontal: correlation(&mh, &gh),
        rms_cop_zmp_m: rms_cop,
        lag_s,
        measured_grf_n: measured,
        measured_cop_z_m: cop,
    }
}

/// The foot support region (heel, toe forward positions, m) at a state, for figures.
pub fn foot_support(model: &Model, q: &[f64; NDOF]) -> [f64; 2] {
    let p = body_points(model, q);
    [p.heel[0], p.toe[0]]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Statistics of forces so large that their squares overflow are "undefined", never inf,
    /// NaN or a made-up 0 (one Fz of 1e300 N gave "RMS error inf N (inf % BW, NaN % of
    /// measured), r = 0.000").
    #[test]
    fn statistics_that_overflow_are_undefined_not_inf_or_zero() {
        assert_eq!(rms([3.0, 4.0].into_iter()), Some((12.5f64).sqrt()));
        assert_eq!(rms(std::iter::empty()), None);
        assert_eq!(rms([900.0, 1e300].into_iter()), None);
        let measured = [900.0, 1e300, 901.0];
        let model = [899.0, 900.0, 902.0];
        assert_eq!(
            correlation(&measured, &model),
            Correlation::Undefined(CorrelationUndefined::NotFinite)
        );
        assert!(matches!(
            correlation(&[900.0, 910.0, 905.0], &model),
            Correlation::Defined(r) if r.is_finite()
        ));
    }
}
