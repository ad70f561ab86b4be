//! Lift events from the (filtered) wrist trajectory: start (hands lowest and nearly still before
//! the lift), end (hands at rest high after it: the box on the table) and mid (halfway in time).
//!
//! Rule, with v the wrist velocity by central differences and s = |v|:
//! 1. the lift's main phase is the frame of greatest upward velocity, `i_up`;
//! 2. y_low = lowest wrist height up to `i_up`, y_high = highest from `i_up` on; the travel
//!    y_high − y_low must be at least `min_travel_m`, else there is no lift;
//! 3. "nearly still" is s ≤ max(`still_speed_m_s`, `still_fraction` × peak speed);
//!    "low" is y ≤ y_low + `height_fraction` × travel, "high" is y ≥ y_high − the same;
//! 4. start = the last still-and-low frame up to `i_up`; end = the first still-and-high frame
//!    from `i_up` on (if there is none, the lowest / highest frame, with a warning);
//! 5. mid = the frame nearest to the mean of the start and end times.

use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// Thresholds of the event rule (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EventSettings {
    /// Absolute floor of the "nearly still" speed, m/s (default 0.02).
    pub still_speed_m_s: f64,
    /// "Nearly still" as a fraction of the peak wrist speed (default 0.05).
    pub still_fraction: f64,
    /// "Low"/"high" band as a fraction of the vertical travel (default 0.10).
    pub height_fraction: f64,
    /// Smallest vertical travel that counts as a lift, m (default 0.10).
    pub min_travel_m: f64,
}

impl Default for EventSettings {
    fn default() -> Self {
        Self {
            still_speed_m_s: 0.02,
            still_fraction: 0.05,
            height_fraction: 0.10,
            min_travel_m: 0.10,
        }
    }
}

/// Start, mid and end of the lift as frame indices (0-based) and times.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LiftEvents {
    /// Start frame index.
    pub start: usize,
    /// Mid frame index.
    pub mid: usize,
    /// End frame index.
    pub end: usize,
    /// Start time, s.
    pub start_s: f64,
    /// Mid time, s.
    pub mid_s: f64,
    /// End time, s.
    pub end_s: f64,
}

impl LiftEvents {
    /// Events at given frame indices (mid defaults to the frame nearest the middle time; when
    /// the middle time lies halfway between two frames — an odd number of frame intervals — the
    /// earlier one).
    pub fn from_frames(times_s: &[f64], start: usize, mid: Option<usize>, end: usize) -> Self {
        let mid = mid.unwrap_or_else(|| halfway_frame(times_s, start, end));
        Self {
            start,
            mid,
            end,
            start_s: times_s[start],
            mid_s: times_s[mid],
            end_s: times_s[end],
        }
    }
}

/// The frame of `start..=end` nearest the halfway time; a tie goes to the earlier frame. Without
/// the tolerance the tie was decided by round-off of the clock: the same lift exported with its
/// times 100 s later got the mid posture one frame later (and another z*).
fn halfway_frame(times: &[f64], start: usize, end: usize) -> usize {
    let t = 0.5 * (times[start] + times[end]);
    let tol = 1e-9 * (times[end] - times[start]).abs().max(1e-9);
    let mut best = start;
    for i in start..=end {
        if (times[i] - t).abs() < (times[best] - t).abs() - tol {
            best = i;
        }
    }
    best
}

/// Velocity (central differences, one-sided at the ends; m/s) and speed of a sagittal path
/// sampled at `times_s`; at least 5 frames are needed to find a lift.
fn path_velocity(
    times_s: &[f64],
    path: &[[f64; 2]],
    source: &str,
) -> Result<(Vec<[f64; 2]>, Vec<f64>)> {
    let n = path.len();
    if n < 5 || times_s.len() != n {
        return Err(Error::input(
            source,
            "events",
            format!(
                "{n} frame{} too few to find a lift (need at least 5)",
                if n == 1 { " is" } else { "s are" }
            ),
        ));
    }
    let vel: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            let dt = times_s[b] - times_s[a];
            [
                (path[b][0] - path[a][0]) / dt,
                (path[b][1] - path[a][1]) / dt,
            ]
        })
        .collect();
    let speed: Vec<f64> = vel.iter().map(|v| v[0].hypot(v[1])).collect();
    Ok((vel, speed))
}

/// Detect the lift's events from the planar wrist path `[z, y]` (m) at `times_s`; returns the
/// events and warnings. `source` names the trial in errors.
pub fn detect_lift_events(
    times_s: &[f64],
    wrist: &[[f64; 2]],
    settings: &EventSettings,
    source: &str,
) -> Result<(LiftEvents, Vec<String>)> {
    let n = wrist.len();
    let mut warnings = Vec::new();
    let (vel, speed) = path_velocity(times_s, wrist, source)?;
    let i_up = (0..n)
        .max_by(|&i, &j| vel[i][1].total_cmp(&vel[j][1]))
        .unwrap_or(0);
    let y = |i: usize| wrist[i][1];
    let i_low = (0..=i_up)
        .min_by(|&i, &j| y(i).total_cmp(&y(j)))
        .unwrap_or(0);
    let i_high = (i_up..n)
        .max_by(|&i, &j| y(i).total_cmp(&y(j)))
        .unwrap_or(n - 1);
    let travel = y(i_high) - y(i_low);
    if travel.is_nan() || travel < settings.min_travel_m || vel[i_up][1] <= 0.0 {
        return Err(Error::input(
            source,
            "events",
            format!(
                "no lift found: the wrist rises only {travel:.3} m (at least {} m is a lift); \
                 give the event frames instead",
                settings.min_travel_m
            ),
        ));
    }
    let peak_speed = speed.iter().copied().fold(0.0, f64::max);
    let still = settings
        .still_speed_m_s
        .max(settings.still_fraction * peak_speed);
    let band = settings.height_fraction * travel;
    let start = (0..=i_up)
        .rev()
        .find(|&i| speed[i] <= still && y(i) <= y(i_low) + band)
        .unwrap_or_else(|| {
            warnings.push(
                "the hands are never nearly still before the lift; start = lowest frame".into(),
            );
            i_low
        });
    let end = (i_up..n)
        .find(|&i| speed[i] <= still && y(i) >= y(i_high) - band)
        .unwrap_or_else(|| {
            warnings.push(
                "the hands are never nearly still after the lift; end = highest frame".into(),
            );
            i_high
        });
    Ok((LiftEvents::from_frames(times_s, start, None, end), warnings))
}

/// With the hands only: how far below their highest point the hands may fall after a lift
/// before the search for its end stops (a release), m.
pub const RELEASE_DROP_M: f64 = 0.10;

/// Baseline of the quadratic extrapolation of the speed at a start or end, s.
pub const EXTRAPOLATION_BASE_S: f64 = 0.1;

/// Longest correction of a start or end by the quadratic extrapolation of the speed, s.
pub const MAX_EXTRAPOLATION_S: f64 = 0.25;

/// Shares of a lift's peak speed through which the hands' rest is extrapolated (see
/// [`detect_lifts`]).
pub const EXTRAPOLATION_FRACTIONS: [f64; 2] = [0.10, 0.05];

/// The time at which √speed, extrapolated linearly through the frames where the speed first
/// falls to 10 % and 5 % of its peak (walking from `peak` forward to `limit` when `forward`,
/// else back to `limit`), reaches zero, moved at most [`MAX_EXTRAPOLATION_S`] past the 5 %
/// frame; `None` when the speed does not fall that low on the way.
fn rest_by_extrapolation(
    times_s: &[f64],
    speed: &[f64],
    peak: usize,
    limit: usize,
    forward: bool,
) -> Option<f64> {
    let top = speed[peak];
    let find = |share: f64| -> Option<usize> {
        let mut j = peak;
        loop {
            if speed[j] <= share * top {
                return Some(j);
            }
            if forward {
                if j >= limit {
                    return None;
                }
                j += 1;
            } else {
                if j <= limit {
                    return None;
                }
                j -= 1;
            }
        }
    };
    let j10 = find(EXTRAPOLATION_FRACTIONS[0])?;
    let j5 = find(EXTRAPOLATION_FRACTIONS[1])?;
    let (r10, r5) = (speed[j10].sqrt(), speed[j5].sqrt());
    let (t10, t5) = (times_s[j10], times_s[j5]);
    if r10 <= r5 || j10 == j5 {
        return Some(t5);
    }
    let shift = (r5 * (t5 - t10) / (r10 - r5)).clamp(-MAX_EXTRAPOLATION_S, MAX_EXTRAPOLATION_S);
    Some(t5 + shift)
}

/// The frame in `lo ..= hi` whose time is nearest `t`.
fn nearest_in(times_s: &[f64], t: f64, lo: usize, hi: usize) -> usize {
    (lo..=hi)
        .min_by(|&i, &j| (times_s[i] - t).abs().total_cmp(&(times_s[j] - t).abs()))
        .unwrap_or(lo)
}

/// What the lifts of a trial were found from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LiftSignal {
    /// The box's markers (centroid): start = the box leaves its rest, end = the box at rest at
    /// its destination.
    Box,
    /// The wrist: start = the hands leave their low rest, end = the hands' first stop (or speed
    /// minimum) after the rise, which is the placement even when the hands release at once.
    Hands,
}

/// Thresholds of [`detect_lifts`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RepetitionSettings {
    /// A rise: upward speed above max(`rise_speed_m_s`, `rise_fraction` × the trial's peak
    /// upward speed), m/s (default 0.05).
    pub rise_speed_m_s: f64,
    /// See `rise_speed_m_s` (default 0.15).
    pub rise_fraction: f64,
    /// "At rest": speed at or below max(`rest_speed_m_s`, `rest_fraction` × the lift's peak
    /// speed), m/s (default 0.01).
    pub rest_speed_m_s: f64,
    /// See `rest_speed_m_s` (default 0.01).
    pub rest_fraction: f64,
    /// Smallest rise that counts as a lift, m (default 0.15).
    pub min_travel_m: f64,
    /// With the hands only: a lift starts at least this far below the hands' standing height
    /// (their median height over the trial), m (default 0.15); excludes reaching up to a shelf.
    pub hands_start_below_standing_m: f64,
}

impl Default for RepetitionSettings {
    fn default() -> Self {
        Self {
            rise_speed_m_s: 0.05,
            rise_fraction: 0.15,
            rest_speed_m_s: 0.01,
            rest_fraction: 0.01,
            min_travel_m: 0.15,
            hands_start_below_standing_m: 0.15,
        }
    }
}

/// Every lift of a trial from a planar path `[z, y]` (m, filtered) of the box centroid or the
/// wrist, in time order.
///
/// Rule: a rise is a run of frames whose upward velocity exceeds the rise threshold; a rise
/// whose height gain is at least `min_travel_m` is a lift (with the hands only, it must also
/// start below standing height, see [`RepetitionSettings`]). Its start is found by walking back
/// from the rise while the speed keeps falling and is above the rest threshold; its end by
/// walking forward while the speed keeps falling and is above it (so the end is where the box
/// comes to rest). With the hands only, if they are not at rest there, the end is their
/// slowest frame before they come to rest, fall [`RELEASE_DROP_M`] below their highest point
/// or rise again (so lifting over a shelf edge and lowering to rest, and placing and releasing
/// at once, both end at the placement).
/// Mid = the frame nearest the halfway time. Lowering (a fall) is never a lift. No lift is an
/// error that says how high the path rises.
pub fn detect_lifts(
    times_s: &[f64],
    path: &[[f64; 2]],
    signal: LiftSignal,
    settings: &RepetitionSettings,
    source: &str,
) -> Result<Vec<LiftEvents>> {
    let n = path.len();
    let (vel, speed) = path_velocity(times_s, path, source)?;
    let peak_up = vel.iter().map(|v| v[1]).fold(0.0, f64::max);
    let rise = settings
        .rise_speed_m_s
        .max(settings.rise_fraction * peak_up);
    let standing = {
        let mut y: Vec<f64> = path
            .iter()
            .map(|p| p[1])
            .filter(|y| y.is_finite())
            .collect();
        y.sort_by(f64::total_cmp);
        y.get(y.len() / 2).copied().unwrap_or(0.0)
    };
    let mut lifts: Vec<LiftEvents> = Vec::new();
    let mut i = 0;
    let mut highest_rise: f64 = 0.0;
    while i < n {
        if vel[i][1].is_nan() || vel[i][1] <= rise {
            i += 1;
            continue;
        }
        let a = i;
        while i < n && vel[i][1] > rise {
            i += 1;
        }
        let b = i - 1;
        let peak = speed[a..=b].iter().copied().fold(0.0, f64::max);
        let rest = settings.rest_speed_m_s.max(settings.rest_fraction * peak);
        let mut s = a;
        while s > 0 && speed[s] > rest && speed[s - 1] <= speed[s] {
            s -= 1;
        }
        let mut e = b;
        while e + 1 < n && speed[e] > rest && speed[e + 1] <= speed[e] {
            e += 1;
        }
        let mut end_at_minimum = false;
        if signal == LiftSignal::Hands && speed[e] > rest {
            // The hands did not come to rest at the first slow-down (a path over a shelf edge
            // slows at its top, or the hands release at once): the end is the slowest frame
            // before they come to rest, have fallen `RELEASE_DROP_M` below their highest point
            // since the rise, or start a new rise.
            let mut top = path[e][1];
            let mut j = e;
            let mut best = e;
            while j + 1 < n {
                j += 1;
                top = top.max(path[j][1]);
                if speed[j] < speed[best] {
                    best = j;
                }
                if speed[j] <= rest
                    || top - path[j][1] >= RELEASE_DROP_M
                    || vel[j][1] > rise
                    || speed[j] > 2.0 * speed[best] + rest
                {
                    break;
                }
            }
            end_at_minimum = speed[best] > rest;
            e = best;
        }
        // Smooth movements start and end with the speed growing like the square of the time
        // from their start (or to their end): v = a·τ², so √v is linear in τ. From √v at the
        // found frame and one `EXTRAPOLATION_BASE_S` inside the movement, τ follows; the start
        // and end move by it (at most `MAX_EXTRAPOLATION_S`, never past the previous lift).
        let dt = (times_s[n - 1] - times_s[0]) / (n - 1) as f64;
        let k = ((EXTRAPOLATION_BASE_S / dt).round() as usize).max(1);
        let tau = |at: usize, inside: usize| -> f64 {
            let (v0, v1) = (speed[at].sqrt(), speed[inside].sqrt());
            if v1 > v0 {
                (v0 * (times_s[inside] - times_s[at]).abs() / (v1 - v0)).min(MAX_EXTRAPOLATION_S)
            } else {
                0.0
            }
        };
        // With the hands, the rest the speed extrapolates to from 10 % and 5 % of the lift's
        // peak speed: the hands' noise floor (skin motion, filtered marker noise) keeps the
        // speed near rest above the rest threshold, so the frames near rest say little.
        let peak_at = a + speed[a..=b]
            .iter()
            .enumerate()
            .max_by(|x, y| x.1.total_cmp(y.1))
            .map_or(0, |(k, _)| k);
        let floor = lifts.last().map_or(0, |l| l.end);
        if signal == LiftSignal::Hands {
            if let Some(t) = rest_by_extrapolation(times_s, &speed, peak_at, floor, false) {
                s = nearest_in(times_s, t, floor, peak_at);
            }
            // Up to the next rise (noise may stop the walk above before the speed is low).
            let mut next_rise = b + 1;
            while next_rise < n && (vel[next_rise][1].is_nan() || vel[next_rise][1] <= rise) {
                next_rise += 1;
            }
            let limit = next_rise.min(n - 1).max(e);
            if let Some(t) = rest_by_extrapolation(times_s, &speed, peak_at, limit, true) {
                e = nearest_in(times_s, t, peak_at, n - 1);
            }
        } else if s + k < n {
            let target = times_s[s] - tau(s, s + k);
            while s > floor && times_s[s - 1] >= target - 0.5 * dt {
                s -= 1;
            }
        }
        if signal == LiftSignal::Box && e >= k && !end_at_minimum {
            let target = times_s[e] + tau(e, e - k);
            while e + 1 < n && times_s[e + 1] <= target + 0.5 * dt {
                e += 1;
            }
        }
        // Merge with the previous lift if this rise starts before that one ended (a pause in
        // the rise that did not come to rest).
        let gain = path[e][1] - path[s][1];
        highest_rise = highest_rise.max(gain);
        let low_enough = signal == LiftSignal::Box
            || path[s][1] <= standing - settings.hands_start_below_standing_m;
        if let Some(last) = lifts.last_mut() {
            if s <= last.end && path[s][1] > path[last.start][1] {
                *last = LiftEvents::from_frames(times_s, last.start, None, e);
                i = e.max(i);
                continue;
            }
        }
        if gain >= settings.min_travel_m && low_enough {
            lifts.push(LiftEvents::from_frames(times_s, s, None, e));
        }
        i = (e + 1).max(i);
    }
    if lifts.is_empty() {
        return Err(Error::input(
            source,
            "events",
            format!(
                "no lift found from the {}: the largest rise is {highest_rise:.3} m (at least {} m \
                 is a lift); give the window by hand (--window START..END)",
                match signal {
                    LiftSignal::Box => "box markers",
                    LiftSignal::Hands => "wrist",
                },
                settings.min_travel_m
            ),
        ));
    }
    Ok(lifts)
}
