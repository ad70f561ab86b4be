//! Dynamic joint strength (SPEC §4): peak joint torque as a function of joint angle and angular
//! velocity, scaled to a population percentile, loaded from databases that are data files.
//!
//! Conventions (fixed here once, used by every surface):
//! - Angles are the **anatomical flexion angle** in rad: 0 = anatomical neutral (trunk upright, arm
//!   hanging, elbow/knee straight, thigh in line with the trunk, foot at right angles to the
//!   shank), flexion positive; for the ankle dorsiflexion positive. See [`StrengthJoint::anatomical_sign`]
//!   for the map from the model's q.
//! - Velocities are the **anatomical flexion velocity** in rad/s (same sign as the angle's rate).
//!   A surface may store its coefficients against the *shortening* velocity instead (positive =
//!   concentric for the direction it describes, Anderson et al. 2007's ω); the database converts.
//! - Torques are magnitudes in N·m in the files; [`StrengthDb::limits`] returns them with the
//!   model's sign: `upper ≥ 0` limits a model-positive torque, `lower ≤ 0` a model-negative one.
//! - Bilateral joints (shoulder, elbow, hip, knee, ankle) carry both sides: each surface states how
//!   many sides its coefficients describe (`sides`), and the limits are multiplied to both sides.

mod db;
mod fit;
mod load;
mod normal;
pub mod population;
pub mod source;
mod surface;

pub use db::{BodyScaling, DirectionStrength, StrengthDb, VelocityConvention, BUILTIN_NAMES};
pub use fit::{
    fit_logistic, fit_logistic_with, read_fit_csv, FitSample, LogisticFit, MAX_FIT_ANGLE_RAD,
    MAX_FIT_VELOCITY_RAD_S, MIN_FIT_ROWS,
};
pub use load::load_database;
pub use normal::{percentile_from_z, z_from_percentile};
pub use population::{AgeGroup, Population, PopulationSex, PopulationUsed};
pub use surface::{logistic_bell, Surface};

use crate::model::Dof;

/// The six strength-limited joints, in the model's order q1…q6 (MTP has no strength data).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum StrengthJoint {
    /// Lumbar spine (trunk relative to pelvis), q1; single.
    Spine,
    /// Shoulder, q2; both sides.
    Shoulder,
    /// Elbow, q3; both sides.
    Elbow,
    /// Hip, q4; both sides.
    Hip,
    /// Knee, q5; both sides.
    Knee,
    /// Ankle, q6; both sides.
    Ankle,
}

impl StrengthJoint {
    /// All joints in the model's order q1…q6.
    pub const ALL: [StrengthJoint; 6] = [
        StrengthJoint::Spine,
        StrengthJoint::Shoulder,
        StrengthJoint::Elbow,
        StrengthJoint::Hip,
        StrengthJoint::Knee,
        StrengthJoint::Ankle,
    ];

    /// Lower-case name used in files and on the command line ("spine", "hip", …).
    pub fn name(self) -> &'static str {
        match self {
            StrengthJoint::Spine => "spine",
            StrengthJoint::Shoulder => "shoulder",
            StrengthJoint::Elbow => "elbow",
            StrengthJoint::Hip => "hip",
            StrengthJoint::Knee => "knee",
            StrengthJoint::Ankle => "ankle",
        }
    }

    /// Parse a joint name (case-insensitive); `None` for anything else.
    pub fn from_name(name: &str) -> Option<StrengthJoint> {
        let lower = name.trim().to_ascii_lowercase();
        StrengthJoint::ALL.into_iter().find(|j| j.name() == lower)
    }

    /// Index 0…5 (q1…q6 minus one).
    pub fn index(self) -> usize {
        self as usize
    }

    /// Each joint with its model DOF, in the model's order q1…q6.
    pub const WITH_DOF: [(Dof, StrengthJoint); 6] = {
        let mut out = [(Dof::Spine, StrengthJoint::Spine); 6];
        let mut k = 0;
        while k < 6 {
            out[k] = (StrengthJoint::ALL[k].dof(), StrengthJoint::ALL[k]);
            k += 1;
        }
        out
    };

    /// The model's degree of freedom of this joint (q1…q6).
    pub const fn dof(self) -> Dof {
        match self {
            StrengthJoint::Spine => Dof::Spine,
            StrengthJoint::Shoulder => Dof::Shoulder,
            StrengthJoint::Elbow => Dof::Elbow,
            StrengthJoint::Hip => Dof::Hip,
            StrengthJoint::Knee => Dof::Knee,
            StrengthJoint::Ankle => Dof::Ankle,
        }
    }

    /// The strength joint of a model DOF (`None` for the global DOF and the MTP).
    pub fn of_dof(dof: Dof) -> Option<StrengthJoint> {
        StrengthJoint::ALL.into_iter().find(|j| j.dof() == dof)
    }

    /// True for the joints whose 2D-model strength is both sides combined.
    pub fn is_bilateral(self) -> bool {
        self != StrengthJoint::Spine
    }

    /// Anatomical flexion angle = `anatomical_sign() · q_model` (for the ankle
    /// `−(q6 − φ_f)`, φ_f the flat-foot offset). The same factor maps velocities.
    pub fn anatomical_sign(self) -> f64 {
        match self {
            StrengthJoint::Spine | StrengthJoint::Knee => 1.0,
            StrengthJoint::Shoulder
            | StrengthJoint::Elbow
            | StrengthJoint::Hip
            | StrengthJoint::Ankle => -1.0,
        }
    }

    /// The anatomical direction of a model-positive torque (hip: extension, knee: flexion, …).
    pub fn model_positive_direction(self) -> Direction {
        match self {
            StrengthJoint::Spine | StrengthJoint::Knee => Direction::Flexion,
            StrengthJoint::Shoulder | StrengthJoint::Elbow | StrengthJoint::Hip => {
                Direction::Extension
            }
            StrengthJoint::Ankle => Direction::Plantarflexion,
        }
    }

    /// The anatomical direction of a model-negative torque.
    pub fn model_negative_direction(self) -> Direction {
        match self.model_positive_direction() {
            Direction::Flexion => Direction::Extension,
            Direction::Extension => Direction::Flexion,
            Direction::Plantarflexion => Direction::Dorsiflexion,
            Direction::Dorsiflexion => Direction::Plantarflexion,
        }
    }

    /// The two anatomical directions this joint has, in the order (model-positive, model-negative).
    pub fn directions(self) -> [Direction; 2] {
        [
            self.model_positive_direction(),
            self.model_negative_direction(),
        ]
    }

    /// The model sign (+1 or −1) of a torque in `direction`, or `None` if the joint has no such
    /// direction (e.g. "plantarflexion" at the knee).
    pub fn model_sign_of(self, direction: Direction) -> Option<f64> {
        if direction == self.model_positive_direction() {
            Some(1.0)
        } else if direction == self.model_negative_direction() {
            Some(-1.0)
        } else {
            None
        }
    }
}

impl std::fmt::Display for StrengthJoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Anatomical direction of a joint torque.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// Flexion (spine, shoulder, elbow, hip, knee).
    Flexion,
    /// Extension (spine, shoulder, elbow, hip, knee).
    Extension,
    /// Ankle plantarflexion (Anderson 2007's "ankle ext").
    Plantarflexion,
    /// Ankle dorsiflexion (Anderson 2007's "ankle flex").
    Dorsiflexion,
}

impl Direction {
    /// Lower-case name used in files ("flexion", "plantarflexion", …).
    pub fn name(self) -> &'static str {
        match self {
            Direction::Flexion => "flexion",
            Direction::Extension => "extension",
            Direction::Plantarflexion => "plantarflexion",
            Direction::Dorsiflexion => "dorsiflexion",
        }
    }

    /// Parse a direction name (case-insensitive); `None` for anything else.
    pub fn from_name(name: &str) -> Option<Direction> {
        match name.trim().to_ascii_lowercase().as_str() {
            "flexion" => Some(Direction::Flexion),
            "extension" => Some(Direction::Extension),
            "plantarflexion" => Some(Direction::Plantarflexion),
            "dorsiflexion" => Some(Direction::Dorsiflexion),
            _ => None,
        }
    }

    /// True if this torque direction moves the joint toward larger anatomical flexion angle
    /// (flexion, dorsiflexion): a positive flexion velocity is then shortening (concentric).
    pub fn increases_flexion_angle(self) -> bool {
        matches!(self, Direction::Flexion | Direction::Dorsiflexion)
    }
}

impl std::fmt::Display for Direction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Body size that strength scales with (see [`BodyScaling`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct BodySize {
    /// Body mass, kg.
    pub mass_kg: f64,
    /// Stature, m.
    pub stature_m: f64,
}

/// Torque limits of one joint with their derivatives w.r.t. (anatomical flexion angle,
/// flexion velocity, z-score) ([`StrengthDb::limits_with_gradient`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueLimitsWithGradient {
    /// Lower limit (≤ 0), N·m.
    pub lower: f64,
    /// Upper limit (≥ 0), N·m.
    pub upper: f64,
    /// ∂(lower)/∂(angle, velocity, z): N·m per rad, per rad/s, per unit z.
    pub d_lower: [f64; 3],
    /// ∂(upper)/∂(angle, velocity, z).
    pub d_upper: [f64; 3],
    /// As [`TorqueLimits::out_of_range`].
    pub out_of_range: bool,
}

/// Torque limits of one joint at one (angle, velocity, z): model sign, N·m, both sides combined.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueLimits<T> {
    /// Lower limit (≤ 0): the strength in the model-negative direction, with its sign.
    pub lower: T,
    /// Upper limit (≥ 0): the strength in the model-positive direction.
    pub upper: T,
    /// True if the angle or velocity lay outside a surface's valid range; the value was then
    /// evaluated at the nearest point of the range (clamped; zero derivative in that variable).
    pub out_of_range: bool,
}
