//! The revised NIOSH lifting equation (Waters et al. 1993, Ergonomics 36:749; NIOSH publication
//! 94-110, metric form): the recommended weight limit RWL = LC·HM·VM·DM·AM·FM·CM and the lifting
//! index LI = load / RWL. A comparison point for dynlift's strength-based answers.
//!
//! Conventions chosen here (the equation itself leaves them open):
//! - Frequencies between tabulated values: FM is interpolated linearly between the neighbouring
//!   table rows (as the NIOSH Applications Manual advises). Below 0.2 lifts/min the ≤ 0.2 row
//!   applies; above 15 lifts/min FM = 0.
//! - Table entries "0/.15" mean "0 when V < 75 cm, 0.15 when V ≥ 75 cm"; interpolation is done
//!   within the column of the given V, so for V < 75 cm FM falls linearly to 0 towards the row
//!   where the entry becomes 0.
//! - V in the FM and CM tables is the hand height at the point being evaluated (the origin for an
//!   origin analysis, the destination for a destination analysis); D is the same for both.
//! - All multipliers are clamped to [0, 1]; at the tabulated bounds (H > 63 cm, V > 175 cm,
//!   D > 175 cm, A > 135°, F > 15/min) the multiplier is 0, so RWL = 0 and LI = ∞ (for a
//!   positive load).

pub mod task;

pub use task::{niosh_for_task, niosh_task, work_duration_from_hours};

use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// The load constant LC, kg: the RWL under ideal conditions.
pub const LOAD_CONSTANT_KG: f64 = 23.0;

/// How long the lifting task goes on (NIOSH "work duration" categories).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WorkDuration {
    /// ≤ 1 h of lifting followed by a recovery time of at least 1.2 times the work time.
    Short,
    /// 1–2 h of lifting followed by a recovery time of at least 0.3 times the work time.
    Moderate,
    /// 2–8 h of lifting with ordinary breaks.
    Long,
}

/// The quality of the hand-to-object coupling (handles, cut-outs, grip).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Coupling {
    /// Optimal handles or cut-outs.
    Good,
    /// Sub-optimal handles, or the fingers can be flexed about 90° under the container.
    Fair,
    /// Neither of the above (bulky, non-rigid or hard-to-grip objects).
    Poor,
}

/// One lift evaluated at one hand position (origin or destination).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NioshInput {
    /// Weight of the object lifted, kg (≥ 0).
    pub load_kg: f64,
    /// H: horizontal distance of the hands from the midpoint between the ankles, cm (≥ 0).
    pub horizontal_cm: f64,
    /// V: vertical height of the hands above the floor at the point evaluated, cm (≥ 0).
    pub vertical_cm: f64,
    /// D: vertical travel distance of the hands between origin and destination, cm (≥ 0).
    pub vertical_travel_cm: f64,
    /// A: asymmetry angle (trunk twist away from the sagittal plane), degrees, 0–180
    /// (give the magnitude; the side does not matter).
    pub asymmetry_deg: f64,
    /// F: average lifting frequency, lifts per minute (≥ 0).
    pub frequency_lifts_per_min: f64,
    /// Work duration category.
    pub work_duration: WorkDuration,
    /// Hand-to-object coupling.
    pub coupling: Coupling,
}

/// Every multiplier of the equation, the RWL and the lifting index.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NioshResult {
    /// Load constant, kg (always 23).
    pub lc_kg: f64,
    /// Horizontal multiplier HM = 25/H.
    pub hm: f64,
    /// Vertical multiplier VM = 1 − 0.003·|V − 75|.
    pub vm: f64,
    /// Distance multiplier DM = 0.82 + 4.5/D.
    pub dm: f64,
    /// Asymmetric multiplier AM = 1 − 0.0032·A.
    pub am: f64,
    /// Frequency multiplier FM (table lookup).
    pub fm: f64,
    /// Coupling multiplier CM (table lookup).
    pub cm: f64,
    /// Recommended weight limit RWL = LC·HM·VM·DM·AM·FM·CM, kg.
    pub rwl_kg: f64,
    /// Lifting index LI = load / RWL (∞ when RWL = 0 and the load is positive; 0 for no load).
    pub lifting_index: f64,
}

/// Where the hands are at one end of the lift (for [`niosh_origin_destination`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HandLocation {
    /// H: horizontal distance of the hands from the midpoint between the ankles, cm.
    pub horizontal_cm: f64,
    /// V: vertical height of the hands above the floor, cm.
    pub vertical_cm: f64,
    /// A: asymmetry angle, degrees (magnitude, 0–180).
    pub asymmetry_deg: f64,
}

/// A whole lift: the load, both ends, and the task's frequency, duration and coupling.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NioshTask {
    /// Weight of the object lifted, kg.
    pub load_kg: f64,
    /// Hands at the start of the lift.
    pub origin: HandLocation,
    /// Hands at the end of the lift.
    pub destination: HandLocation,
    /// Lifts per minute.
    pub frequency_lifts_per_min: f64,
    /// Work duration category.
    pub work_duration: WorkDuration,
    /// Hand-to-object coupling.
    pub coupling: Coupling,
}

impl NioshTask {
    /// The vertical travel D = |V_destination − V_origin|, cm.
    pub fn travel_cm(&self) -> f64 {
        (self.destination.vertical_cm - self.origin.vertical_cm).abs()
    }
}

/// Which end of the lift gives the lower RWL.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LiftEnd {
    /// The origin governs.
    Origin,
    /// The destination governs.
    Destination,
}

/// Origin and destination analyses of one lift; the governing one has the lower RWL.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NioshOriginDestination {
    /// The equation evaluated at the origin.
    pub origin: NioshResult,
    /// The equation evaluated at the destination.
    pub destination: NioshResult,
    /// The end with the lower RWL (the origin on a tie).
    pub governing: LiftEnd,
}

impl NioshOriginDestination {
    /// The governing analysis (lower RWL, higher lifting index).
    pub fn governing_result(&self) -> &NioshResult {
        match self.governing {
            LiftEnd::Origin => &self.origin,
            LiftEnd::Destination => &self.destination,
        }
    }
}

const SOURCE: &str = "NIOSH lifting equation";

fn check_non_negative(field: &str, value: f64, unit: &str) -> Result<()> {
    if !value.is_finite() || value < 0.0 {
        return Err(Error::input(
            SOURCE,
            field,
            format!("{value} {unit} is not allowed; give a finite value ≥ 0 {unit}"),
        ));
    }
    Ok(())
}

fn validate(input: &NioshInput) -> Result<()> {
    check_non_negative("load_kg", input.load_kg, "kg")?;
    check_non_negative("horizontal_cm", input.horizontal_cm, "cm")?;
    check_non_negative("vertical_cm", input.vertical_cm, "cm")?;
    check_non_negative("vertical_travel_cm", input.vertical_travel_cm, "cm")?;
    check_non_negative(
        "frequency_lifts_per_min",
        input.frequency_lifts_per_min,
        "lifts/min",
    )?;
    crate::error::check_range(
        SOURCE,
        "asymmetry_deg",
        input.asymmetry_deg,
        0.0,
        180.0,
        "deg",
    )?;
    Ok(())
}

/// Horizontal multiplier HM for H in cm: 1 below 25 cm, 25/H up to 63 cm, 0 beyond.
pub fn horizontal_multiplier(horizontal_cm: f64) -> f64 {
    if horizontal_cm <= 25.0 {
        1.0
    } else if horizontal_cm > 63.0 {
        0.0
    } else {
        25.0 / horizontal_cm
    }
}

/// Vertical multiplier VM for V in cm: 1 − 0.003·|V − 75| for 0 ≤ V ≤ 175 cm, 0 above.
pub fn vertical_multiplier(vertical_cm: f64) -> f64 {
    if vertical_cm > 175.0 {
        0.0
    } else {
        (1.0 - 0.003 * (vertical_cm - 75.0).abs()).clamp(0.0, 1.0)
    }
}

/// Distance multiplier DM for the travel D in cm: 1 below 25 cm, 0.82 + 4.5/D up to 175 cm,
/// 0 beyond.
pub fn distance_multiplier(travel_cm: f64) -> f64 {
    if travel_cm <= 25.0 {
        1.0
    } else if travel_cm > 175.0 {
        0.0
    } else {
        (0.82 + 4.5 / travel_cm).min(1.0)
    }
}

/// Asymmetric multiplier AM for A in degrees: 1 − 0.0032·A up to 135°, 0 beyond.
pub fn asymmetric_multiplier(asymmetry_deg: f64) -> f64 {
    let a = asymmetry_deg.abs();
    if a > 135.0 {
        0.0
    } else {
        1.0 - 0.0032 * a
    }
}

/// FM table rows: frequency (lifts/min) and, per duration (short, moderate, long), the value for
/// V < 75 cm and for V ≥ 75 cm (equal except where the reference gives "0/x").
const FM_TABLE: [(f64, [[f64; 2]; 3]); 18] = [
    (0.2, [[1.00, 1.00], [0.95, 0.95], [0.85, 0.85]]),
    (0.5, [[0.97, 0.97], [0.92, 0.92], [0.81, 0.81]]),
    (1.0, [[0.94, 0.94], [0.88, 0.88], [0.75, 0.75]]),
    (2.0, [[0.91, 0.91], [0.84, 0.84], [0.65, 0.65]]),
    (3.0, [[0.88, 0.88], [0.79, 0.79], [0.55, 0.55]]),
    (4.0, [[0.84, 0.84], [0.72, 0.72], [0.45, 0.45]]),
    (5.0, [[0.80, 0.80], [0.60, 0.60], [0.35, 0.35]]),
    (6.0, [[0.75, 0.75], [0.50, 0.50], [0.27, 0.27]]),
    (7.0, [[0.70, 0.70], [0.42, 0.42], [0.22, 0.22]]),
    (8.0, [[0.60, 0.60], [0.35, 0.35], [0.18, 0.18]]),
    (9.0, [[0.52, 0.52], [0.30, 0.30], [0.00, 0.15]]),
    (10.0, [[0.45, 0.45], [0.26, 0.26], [0.00, 0.13]]),
    (11.0, [[0.41, 0.41], [0.00, 0.23], [0.00, 0.00]]),
    (12.0, [[0.37, 0.37], [0.00, 0.21], [0.00, 0.00]]),
    (13.0, [[0.00, 0.34], [0.00, 0.00], [0.00, 0.00]]),
    (14.0, [[0.00, 0.31], [0.00, 0.00], [0.00, 0.00]]),
    (15.0, [[0.00, 0.28], [0.00, 0.00], [0.00, 0.00]]),
    // Sentinel: just above 15 lifts/min everything is 0 (handled before interpolation).
    (f64::INFINITY, [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]),
];

/// Frequency multiplier FM from the NIOSH table: linear interpolation between tabulated
/// frequencies, the ≤ 0.2 row below 0.2 lifts/min, 0 above 15 lifts/min. `vertical_cm` selects
/// the "V < 75 / V ≥ 75" column where the table distinguishes them.
pub fn frequency_multiplier(
    frequency_lifts_per_min: f64,
    duration: WorkDuration,
    vertical_cm: f64,
) -> f64 {
    let d = match duration {
        WorkDuration::Short => 0,
        WorkDuration::Moderate => 1,
        WorkDuration::Long => 2,
    };
    let v = usize::from(vertical_cm >= 75.0);
    let f = frequency_lifts_per_min;
    if f <= FM_TABLE[0].0 {
        return FM_TABLE[0].1[d][v];
    }
    if f > 15.0 {
        return 0.0;
    }
    for w in FM_TABLE.windows(2) {
        let (f0, r0) = w[0];
        let (f1, r1) = w[1];
        if f <= f1 {
            let t = (f - f0) / (f1 - f0);
            return r0[d][v] + t * (r1[d][v] - r0[d][v]);
        }
    }
    0.0
}

/// Coupling multiplier CM: good 1.00/1.00, fair 0.95/1.00, poor 0.90/0.90 (V < 75 / V ≥ 75 cm).
pub fn coupling_multiplier(coupling: Coupling, vertical_cm: f64) -> f64 {
    match (coupling, vertical_cm < 75.0) {
        (Coupling::Good, _) => 1.0,
        (Coupling::Fair, true) => 0.95,
        (Coupling::Fair, false) => 1.0,
        (Coupling::Poor, _) => 0.90,
    }
}

/// Evaluate the revised NIOSH lifting equation at one hand position. Bad input (negative or
/// non-finite values, asymmetry outside 0–180°) is an [`Error::Input`].
pub fn niosh(input: &NioshInput) -> Result<NioshResult> {
    validate(input)?;
    let hm = horizontal_multiplier(input.horizontal_cm);
    let vm = vertical_multiplier(input.vertical_cm);
    let dm = distance_multiplier(input.vertical_travel_cm);
    let am = asymmetric_multiplier(input.asymmetry_deg);
    let fm = frequency_multiplier(
        input.frequency_lifts_per_min,
        input.work_duration,
        input.vertical_cm,
    );
    let cm = coupling_multiplier(input.coupling, input.vertical_cm);
    let rwl_kg = LOAD_CONSTANT_KG * hm * vm * dm * am * fm * cm;
    let lifting_index = if input.load_kg == 0.0 {
        0.0
    } else if rwl_kg == 0.0 {
        f64::INFINITY
    } else {
        input.load_kg / rwl_kg
    };
    Ok(NioshResult {
        lc_kg: LOAD_CONSTANT_KG,
        hm,
        vm,
        dm,
        am,
        fm,
        cm,
        rwl_kg,
        lifting_index,
    })
}

/// Evaluate the equation at the origin and at the destination of a lift (D = |V_dest − V_orig|
/// for both) and report both; the governing analysis is the one with the lower RWL.
pub fn niosh_origin_destination(task: &NioshTask) -> Result<NioshOriginDestination> {
    let travel = task.travel_cm();
    let at = |end: &HandLocation, name: &str| -> Result<NioshResult> {
        niosh(&NioshInput {
            load_kg: task.load_kg,
            horizontal_cm: end.horizontal_cm,
            vertical_cm: end.vertical_cm,
            vertical_travel_cm: if travel.is_finite() { travel } else { 0.0 },
            asymmetry_deg: end.asymmetry_deg,
            frequency_lifts_per_min: task.frequency_lifts_per_min,
            work_duration: task.work_duration,
            coupling: task.coupling,
        })
        .map_err(|e| match e {
            Error::Input {
                source_name,
                field,
                message,
            } => Error::Input {
                source_name,
                field: format!("{name}.{field}"),
                message,
            },
            other => other,
        })
    };
    let origin = at(&task.origin, "origin")?;
    let destination = at(&task.destination, "destination")?;
    let governing = if destination.rwl_kg < origin.rwl_kg {
        LiftEnd::Destination
    } else {
        LiftEnd::Origin
    };
    Ok(NioshOriginDestination {
        origin,
        destination,
        governing,
    })
}
