//! A lab's trial: read a marker trial (C3D, OpenSim TRC, OptiTrack Motive CSV) and its force
//! plates, fill short gaps, low-pass filter (zero-lag Butterworth), project one side's markers
//! onto the sagittal plane and turn them into the model's joint angles, segment lengths and
//! lift events (every repetition), and analyse the measured lift itself.
//!
//! The steps are separate public functions so each can be tested on its own; [`import_trial`]
//! chains them for the CLI (`dynlift posture from-markers`, `dynlift analyze`). Coordinates are metres inside;
//! the readers convert millimetres and centimetres (see [`units`]).

pub mod analysis;
pub mod angles;
pub mod c3d;
pub mod events;
pub mod export;
pub mod filter;
pub mod fit;
pub mod gaps;
pub mod import;
pub mod motive;
pub mod names;
pub mod plates;
pub mod sagittal;
pub mod segments;
pub mod standing;
pub mod text;
pub mod trc;
pub mod units;

pub use angles::{
    joint_angles_from_markers, MarkerModelConstants, PlanarLandmarks, PostureFromMarkers,
};
pub use events::{
    detect_lift_events, detect_lifts, EventSettings, LiftEvents, LiftSignal, RepetitionSettings,
};
pub use export::{
    fit_task_postures, motion_csv_comments, subject_from_markers, task_from_trial,
    task_skeleton_toml, FittedPostures, TaskSkeletonInputs, WrittenTask,
};
pub use filter::ZeroLagButterworth;
pub use gaps::{fill_gaps, GapFill};
pub use import::{
    import_trial, read_trial, EventRequest, ImportOptions, ImportedTrial, MarkerFormat,
};
pub use names::{Landmark, MarkerMap, Side};
pub use sagittal::{detect_sagittal_frame, SagittalFrame, SignedAxis};
pub use segments::{estimate_segment_lengths, MarkerSegmentLengths};
pub use units::LengthUnit;

use std::collections::BTreeMap;

/// Largest first-frame number accepted (far beyond any capture; keeps frame arithmetic exact).
pub const MAX_FRAME_NUMBER: u64 = 1_000_000_000_000_000;

/// Largest relative difference accepted between a text export's header frame rate and the
/// rate of its own Time column ([`MarkerTrial::check_rate_against_times`]): 1 %. The times'
/// decimals round the step far less (a 240 Hz TRC's times with 5 decimals step by 0.00417 ±
/// 0.00001 s, 0.24 %); a wrong header is off by far more (a file resampled with its header
/// kept, a rate typed by hand).
pub const RATE_TOLERANCE: f64 = 0.01;

/// A marker coordinate cell of a text export (TRC, Motive CSV), not empty: a number, NaN for
/// a missing sample. Not a number, or infinite (no position, and no convention for one), is an
/// input error at `field()` of `source` (a line and a marker's column); `missing` says how the
/// format writes a missing sample.
pub(crate) fn parse_coordinate(
    text: &str,
    source: &str,
    field: impl Fn() -> String,
    missing: &str,
) -> crate::Result<f64> {
    let v: f64 = text
        .parse()
        .map_err(|_| crate::Error::input(source, field(), format!("\"{text}\" is not a number")))?;
    if v.is_infinite() {
        return Err(crate::Error::input(
            source,
            field(),
            format!("\"{text}\" is not a finite coordinate (a missing sample is {missing})"),
        ));
    }
    Ok(v)
}

/// A marker trial as read from a file: a uniform frame rate, one time per frame and, per marker
/// name, one 3-D position per frame (NaN where the marker was not seen).
#[derive(Clone, Debug, PartialEq)]
pub struct MarkerTrial {
    /// Frame rate, Hz.
    pub rate_hz: f64,
    /// Time of each frame, s (as the file gives it, or frame index / rate).
    pub times_s: Vec<f64>,
    /// The number the file gives its first frame (TRC and C3D count from 1, Motive from 0), so
    /// that errors name frames as the user's software shows them.
    pub first_frame: i64,
    /// Positions per marker name, in the lab's axes, in `units`; NaN = missing sample.
    pub markers: BTreeMap<String, Vec<[f64; 3]>>,
    /// Length unit of `markers`.
    pub units: LengthUnit,
    /// Where the trial came from (file path), for error messages.
    pub source: String,
}

impl MarkerTrial {
    /// Number of frames.
    pub fn frame_count(&self) -> usize {
        self.times_s.len()
    }

    /// The frame number as the file counts it, for frame index `i` (0-based).
    pub fn frame_number(&self, i: usize) -> i64 {
        self.first_frame.saturating_add(i as i64)
    }

    /// Marker names, sorted.
    pub fn marker_names(&self) -> Vec<&str> {
        self.markers.keys().map(String::as_str).collect()
    }

    /// Convert the coordinates to metres (no-op if already in metres).
    pub fn into_metres(mut self) -> Self {
        let s = self.units.to_metres();
        if s != 1.0 {
            for track in self.markers.values_mut() {
                for p in track.iter_mut() {
                    for c in p.iter_mut() {
                        *c *= s;
                    }
                }
            }
            self.units = LengthUnit::Metres;
        }
        self
    }

    /// Check a frame rate read from a header (`field` names it, e.g. "header DataRate")
    /// against the trial's own times: the rate of the median time step must agree with it
    /// within [`RATE_TOLERANCE`]. The rate sets the gap lengths filled and the filter, the
    /// times set the events and the derivatives, so a header that disagrees with its Time
    /// column is refused, naming both rates. Trials with fewer than two frames, or with times
    /// that are not finite and increasing (which [`Self::validate`] refuses), are not checked.
    pub fn check_rate_against_times(&self, field: &str) -> crate::Result<()> {
        let mut steps: Vec<f64> = self.times_s.windows(2).map(|w| w[1] - w[0]).collect();
        if steps.is_empty() || steps.iter().any(|d| !(d.is_finite() && *d > 0.0)) {
            return Ok(());
        }
        steps.sort_by(f64::total_cmp);
        let median_s = steps[steps.len() / 2];
        let from_times_hz = 1.0 / median_s;
        if (self.rate_hz - from_times_hz).abs() <= RATE_TOLERANCE * from_times_hz {
            return Ok(());
        }
        Err(crate::Error::input(
            &self.source,
            field,
            format!(
                "{} Hz disagrees with the file's Time column, whose median step is {} s \
                 ({:.3} Hz), by more than {} %; fix the header's rate or the times (the rate \
                 sets the gaps filled and the filter, the times the events)",
                crate::error::number(self.rate_hz),
                // Six significant digits: 0.02 s, not the subtraction's 0.020000000000000018.
                crate::error::number(format!("{median_s:.5e}").parse().unwrap_or(median_s)),
                from_times_hz,
                100.0 * RATE_TOLERANCE
            ),
        ))
    }

    /// Check that the trial has frames, a positive rate and finite, increasing times.
    pub fn validate(&self) -> crate::Result<()> {
        use crate::Error;
        if self.times_s.is_empty() {
            return Err(Error::input(
                &self.source,
                "frames",
                "the file holds no frames",
            ));
        }
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return Err(Error::input(
                &self.source,
                "frame rate",
                format!(
                    "{} Hz is not a valid frame rate; expected > 0 Hz",
                    self.rate_hz
                ),
            ));
        }
        for (name, track) in &self.markers {
            if track.len() != self.times_s.len() {
                return Err(Error::input(
                    &self.source,
                    format!("marker {name}"),
                    format!("{} samples for {} frames", track.len(), self.times_s.len()),
                ));
            }
        }
        if self.first_frame.unsigned_abs() > MAX_FRAME_NUMBER {
            return Err(Error::input(
                &self.source,
                "first frame",
                format!(
                    "frame number {} is beyond ±{MAX_FRAME_NUMBER}; not a frame number",
                    self.first_frame
                ),
            ));
        }
        if let Some(i) = self.times_s.iter().position(|t| !t.is_finite()) {
            return Err(Error::input(
                &self.source,
                format!("frame {}", self.frame_number(i)),
                format!("time {} s is not a finite number", self.times_s[i]),
            ));
        }
        if let Some(i) = self
            .times_s
            .windows(2)
            .position(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return Err(Error::input(
                &self.source,
                format!("frame {}", self.frame_number(i + 1)),
                format!(
                    "time {} s does not increase from {} s",
                    self.times_s[i + 1],
                    self.times_s[i]
                ),
            ));
        }
        Ok(())
    }
}
