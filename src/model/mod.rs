//! The 2D sagittal, 10-DOF skeletal model of SPEC §2: DOF order, Denavit–Hartenberg table,
//! segments (mass, centre of mass, inertia), landmarks, joint limits and the anatomical sign of
//! every joint. A [`Model`] is an immutable description built once per subject; per-evaluation
//! scratch lives elsewhere (see `dynamics`).

mod anthropometry;

pub use anthropometry::{
    SegmentOverrides, Sex, SubjectSpec, AGE_RANGE_YEARS, MASS_RANGE_KG, STATURE_RANGE_M,
};

use serde::Serialize;
use std::f64::consts::{FRAC_PI_2, PI};

/// Number of degrees of freedom: z, y, β and the seven body joints q1…q7.
pub const NDOF: usize = 10;
/// Number of rigid segments that carry mass (spine, upper arm, forearm, thigh, shank, hind
/// foot, fore foot); the β link is massless.
pub const NSEG: usize = 7;

/// A degree of freedom of the model, in the order of the DH table (index = position in state
/// vectors).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Dof {
    /// Forward translation of the pelvis, m.
    Z,
    /// Upward translation of the pelvis relative to standing hip height, m.
    Y,
    /// Global (pelvis) rotation, rad.
    Beta,
    /// q1, spine (lumbar), rad.
    Spine,
    /// q2, shoulder, rad.
    Shoulder,
    /// q3, elbow, rad.
    Elbow,
    /// q4, hip, rad.
    Hip,
    /// q5, knee, rad.
    Knee,
    /// q6, ankle, rad.
    Ankle,
    /// q7, metatarsophalangeal, rad.
    Mtp,
}

impl Dof {
    /// All DOF in state-vector order.
    pub const ALL: [Dof; NDOF] = [
        Dof::Z,
        Dof::Y,
        Dof::Beta,
        Dof::Spine,
        Dof::Shoulder,
        Dof::Elbow,
        Dof::Hip,
        Dof::Knee,
        Dof::Ankle,
        Dof::Mtp,
    ];
    /// The seven body joints q1…q7 (every DOF after the three global ones).
    pub const BODY: [Dof; 7] = Dof::run(Dof::Spine);
    /// The six spline-driven body joints q1…q6 (the body joints but the MTP): the joints a
    /// posture gives and the strength-limited ones.
    pub const DRIVEN: [Dof; 6] = Dof::run(Dof::Spine);

    /// `N` consecutive DOF of [`Dof::ALL`] from `first`.
    const fn run<const N: usize>(first: Dof) -> [Dof; N] {
        let mut out = [first; N];
        let mut k = 0;
        while k < N {
            out[k] = Dof::ALL[first as usize + k];
            k += 1;
        }
        out
    }

    /// Position in state vectors.
    pub fn index(self) -> usize {
        self as usize
    }

    /// Short name used in files and on the command line (`z`, `y`, `beta`, `spine`, …).
    pub fn name(self) -> &'static str {
        match self {
            Dof::Z => "z",
            Dof::Y => "y",
            Dof::Beta => "beta",
            Dof::Spine => "spine",
            Dof::Shoulder => "shoulder",
            Dof::Elbow => "elbow",
            Dof::Hip => "hip",
            Dof::Knee => "knee",
            Dof::Ankle => "ankle",
            Dof::Mtp => "mtp",
        }
    }

    /// The DOF with this [`Dof::name`].
    pub fn from_name(name: &str) -> Option<Dof> {
        Dof::ALL.into_iter().find(|d| d.name() == name)
    }

    /// True for the two translations (z, y).
    pub fn is_prismatic(self) -> bool {
        matches!(self, Dof::Z | Dof::Y)
    }

    /// Unit of the DOF's coordinate: "m" or "rad".
    pub fn unit(self) -> &'static str {
        if self.is_prismatic() {
            "m"
        } else {
            "rad"
        }
    }
}

/// A rigid segment of the model; each is driven by one body joint (the one at its proximal end).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SegmentId {
    /// Trunk with head and neck, hip joint → shoulder joint (driven by q1).
    Spine,
    /// Both upper arms, shoulder → elbow (q2).
    UpperArm,
    /// Both forearms with hands, elbow → grip centre (q3).
    Forearm,
    /// Both thighs, hip → knee (q4).
    Thigh,
    /// Both shanks, knee → ankle (q5).
    Shank,
    /// Both hind feet, ankle → metatarsophalangeal joint on the sole (q6).
    HindFoot,
    /// Both fore feet (toes), MTP → toe tip (q7).
    ForeFoot,
}

impl SegmentId {
    /// All segments, in the order of their driving joints q1…q7.
    pub const ALL: [SegmentId; NSEG] = [
        SegmentId::Spine,
        SegmentId::UpperArm,
        SegmentId::Forearm,
        SegmentId::Thigh,
        SegmentId::Shank,
        SegmentId::HindFoot,
        SegmentId::ForeFoot,
    ];

    /// Position in `Model::segments`.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The body joint at the segment's proximal end, which drives it.
    pub fn joint(self) -> Dof {
        Dof::BODY[self.index()]
    }

    /// The segment whose distal end carries this one's proximal joint (`None`: the pelvis).
    pub fn parent(self) -> Option<SegmentId> {
        match self {
            SegmentId::Spine | SegmentId::Thigh => None,
            SegmentId::UpperArm => Some(SegmentId::Spine),
            SegmentId::Forearm => Some(SegmentId::UpperArm),
            SegmentId::Shank => Some(SegmentId::Thigh),
            SegmentId::HindFoot => Some(SegmentId::Shank),
            SegmentId::ForeFoot => Some(SegmentId::HindFoot),
        }
    }

    /// Name used in files (`spine`, `upper_arm`, …).
    pub fn name(self) -> &'static str {
        match self {
            SegmentId::Spine => "spine",
            SegmentId::UpperArm => "upper_arm",
            SegmentId::Forearm => "forearm",
            SegmentId::Thigh => "thigh",
            SegmentId::Shank => "shank",
            SegmentId::HindFoot => "hind_foot",
            SegmentId::ForeFoot => "fore_foot",
        }
    }
}

/// Mass properties and length of one segment (both sides combined for arms and legs).
///
/// The centre of mass is stored once, in the segment's own frame with origin at the proximal
/// joint: `com_along_m` along the segment (towards the distal joint) and `com_perp_m` along the
/// in-plane normal obtained by rotating the segment direction by +90° in the model's positive
/// sense. (In the DH frame i, whose origin is at the distal joint with x along the segment, the
/// COM is at `(com_along_m − length_m, com_perp_m, 0)`; see [`Segment::com_in_dh_frame`].)
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Segment {
    /// Which segment.
    pub id: SegmentId,
    /// Proximal joint → distal joint (DH `a`), m.
    pub length_m: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// COM distance from the proximal joint along the segment, m.
    pub com_along_m: f64,
    /// COM offset normal to the segment (positive sense), m.
    pub com_perp_m: f64,
    /// Moment of inertia about the COM, about the axis normal to the sagittal plane, kg·m².
    pub inertia_com_kg_m2: f64,
}

impl Segment {
    /// COM in the DH frame of the segment (origin at the distal joint), homogeneous, m.
    pub fn com_in_dh_frame(&self) -> [f64; 4] {
        [self.com_along_m - self.length_m, self.com_perp_m, 0.0, 1.0]
    }

    /// The 4×4 pseudo-inertia ∫ r rᵀ dm about the DH frame origin (homogeneous coordinates) of
    /// the recursive Lagrangian method. The planar segment is modelled as a thin body in its
    /// x–y plane: the z second moment is zero, so the moment of inertia about the joint axis is
    /// `J[0][0] + J[1][1]`. The in-plane split of the COM inertia is isotropic (Ixx_c = Iyy_c =
    /// I/2), which does not affect planar motion.
    pub fn pseudo_inertia(&self) -> [[f64; 4]; 4] {
        let m = self.mass_kg;
        let c = self.com_in_dh_frame();
        let half = 0.5 * self.inertia_com_kg_m2;
        let mut j = [[0.0; 4]; 4];
        j[0][0] = half + m * c[0] * c[0];
        j[1][1] = half + m * c[1] * c[1];
        j[0][1] = m * c[0] * c[1];
        j[1][0] = j[0][1];
        j[0][3] = m * c[0];
        j[3][0] = j[0][3];
        j[1][3] = m * c[1];
        j[3][1] = j[1][3];
        j[3][3] = m;
        j
    }
}

/// One row of the Denavit–Hartenberg table, T = Rz(θ)·Tz(d)·Tx(a)·Rx(α); the joint variable
/// adds to `d` for prismatic and to `θ` for revolute joints.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DhRow {
    /// The DOF this row belongs to.
    pub dof: Dof,
    /// θ offset, rad.
    pub theta_rad: f64,
    /// d offset, m.
    pub d_m: f64,
    /// a (link length), m.
    pub a_m: f64,
    /// α (link twist), rad.
    pub alpha_rad: f64,
    /// True if the joint variable adds to d.
    pub prismatic: bool,
    /// The row (index into the table) whose frame this row's transform starts from; `None` for
    /// the world frame. The hip branch starts at the frame of β.
    pub parent: Option<usize>,
}

/// Anatomical meaning of a body joint's model sign (SPEC §2), stated once for the whole code.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct JointAnatomy {
    /// The joint.
    pub dof: Dof,
    /// What a positive model angle or torque is, e.g. "extension".
    pub positive: &'static str,
    /// What a negative model angle or torque is, e.g. "flexion".
    pub negative: &'static str,
    /// Anatomical flexion angle = `flexion_sign · (q − neutral_rad)` (dorsiflexion for the ankle,
    /// flexion for the MTP).
    pub flexion_sign: f64,
    /// Model angle of the anatomical neutral posture (0 except ankle and MTP, whose neutral is
    /// the flat foot under a vertical shank), rad.
    pub neutral_rad: f64,
}

impl JointAnatomy {
    /// Anatomical name of a torque or rotation of the given model sign, e.g. "hip extension".
    pub fn direction_name(&self, value: f64) -> String {
        let which = if value >= 0.0 {
            self.positive
        } else {
            self.negative
        };
        format!("{} {}", self.dof.name(), which)
    }

    /// The anatomical flexion angle (rad, flexion/dorsiflexion positive) of a model angle.
    pub fn flexion_angle<T: crate::Real>(&self, q: T) -> T {
        (q - self.neutral_rad) * self.flexion_sign
    }

    /// The anatomical flexion velocity (rad/s) of a model joint velocity.
    pub fn flexion_velocity<T: crate::Real>(&self, qd: T) -> T {
        qd * self.flexion_sign
    }
}

/// The sole and foot geometry (both feet identical, side by side), m.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FootGeometry {
    /// Ankle joint centre height above the sole, m.
    pub ankle_height_m: f64,
    /// Horizontal distance from the heel back to the ankle, m.
    pub heel_to_ankle_m: f64,
    /// Horizontal distance from the ankle forward to the MTP joint (on the sole), m.
    pub ankle_to_mtp_m: f64,
    /// MTP → toe tip, m.
    pub mtp_to_toe_m: f64,
    /// The ankle angle q6 that puts heel and MTP on the ground with a vertical shank (the
    /// hind-foot link slopes down by this angle), rad. With the shank vertical the flat foot has
    /// q6 = φ_f and q7 = −φ_f.
    pub flat_ankle_angle_rad: f64,
}

/// A point fixed on a segment, in the segment's own frame (origin at its proximal joint).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Landmark {
    /// Name, e.g. "heel".
    pub name: &'static str,
    /// The segment it is fixed to.
    pub segment: SegmentId,
    /// Distance along the segment from its proximal joint, m.
    pub along_m: f64,
    /// Offset normal to the segment (positive sense), m.
    pub perp_m: f64,
}

/// A collision circle on the body: the hand (box centre) must stay `radius_m + r_box` from it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CollisionCircle {
    /// Where the circle centre is.
    pub centre: Landmark,
    /// Radius, m.
    pub radius_m: f64,
}

/// The immutable skeletal model of one subject.
#[derive(Clone, Debug, Serialize)]
pub struct Model {
    /// The subject it was built from.
    pub subject: SubjectSpec,
    /// Standing hip-joint height (thigh + shank + ankle height): the "leg length" of the y row, m.
    pub hip_height_m: f64,
    /// Segments in [`SegmentId::ALL`] order.
    pub segments: [Segment; NSEG],
    /// DH table in [`Dof::ALL`] order.
    pub dh: [DhRow; NDOF],
    /// Lower and upper limit of each DOF (model sign; ±∞ for the global DOF), m or rad.
    pub joint_limits: [(f64, f64); NDOF],
    /// Anatomical sign of each body joint q1…q7.
    pub anatomy: [JointAnatomy; 7],
    /// Foot and sole geometry.
    pub foot: FootGeometry,
    /// The heel, a point of the hind foot on the sole.
    pub heel: Landmark,
    /// Collision circles: 2 on the spine, 5 on the leg (SPEC §5).
    pub collision_circles: [CollisionCircle; 7],
    /// Collision circles of the feet (ours, not the paper's): ankle, instep and toes, each
    /// resting on the flat sole. The box (not the hands' circle) must stay clear of them.
    pub foot_circles: [CollisionCircle; 3],
}

impl Model {
    /// Build the model of a subject from stature and mass (de Leva 1996), with any measured
    /// segment values overriding the defaults. Fails on out-of-range inputs.
    pub fn new(subject: &SubjectSpec) -> crate::Result<Model> {
        anthropometry::build(subject)
    }

    /// Segment by id.
    pub fn segment(&self, id: SegmentId) -> &Segment {
        &self.segments[id.index()]
    }

    /// Total body mass (sum of segments), kg.
    pub fn total_mass_kg(&self) -> f64 {
        self.segments.iter().map(|s| s.mass_kg).sum()
    }

    /// Anatomy of a body joint (`None` for z, y, β).
    pub fn joint_anatomy(&self, dof: Dof) -> Option<&JointAnatomy> {
        self.anatomy.iter().find(|a| a.dof == dof)
    }

    /// The state of quiet standing: legs straight and vertical, feet flat, arms hanging, with
    /// the ankles at z = 0.
    pub fn standing_posture(&self) -> [f64; NDOF] {
        let mut q = [0.0; NDOF];
        q[Dof::Ankle.index()] = self.foot.flat_ankle_angle_rad;
        q[Dof::Mtp.index()] = -self.foot.flat_ankle_angle_rad;
        q
    }
}

/// The DH table of SPEC §2 with this subject's lengths.
pub(crate) fn dh_table(hip_height_m: f64, segs: &[Segment; NSEG]) -> [DhRow; NDOF] {
    let len = |id: SegmentId| segs[id.index()].length_m;
    let row = |dof, theta_rad, d_m, a_m, alpha_rad, prismatic, parent| DhRow {
        dof,
        theta_rad,
        d_m,
        a_m,
        alpha_rad,
        prismatic,
        parent,
    };
    [
        row(Dof::Z, PI, 0.0, 0.0, FRAC_PI_2, true, None),
        row(
            Dof::Y,
            FRAC_PI_2,
            hip_height_m,
            0.0,
            -FRAC_PI_2,
            true,
            Some(0),
        ),
        row(Dof::Beta, 0.0, 0.0, 0.0, 0.0, false, Some(1)),
        row(
            Dof::Spine,
            -FRAC_PI_2,
            0.0,
            len(SegmentId::Spine),
            0.0,
            false,
            Some(2),
        ),
        row(
            Dof::Shoulder,
            PI,
            0.0,
            len(SegmentId::UpperArm),
            0.0,
            false,
            Some(3),
        ),
        row(
            Dof::Elbow,
            0.0,
            0.0,
            len(SegmentId::Forearm),
            0.0,
            false,
            Some(4),
        ),
        row(
            Dof::Hip,
            FRAC_PI_2,
            0.0,
            len(SegmentId::Thigh),
            0.0,
            false,
            Some(2),
        ),
        row(
            Dof::Knee,
            0.0,
            0.0,
            len(SegmentId::Shank),
            0.0,
            false,
            Some(6),
        ),
        row(
            Dof::Ankle,
            -FRAC_PI_2,
            0.0,
            len(SegmentId::HindFoot),
            0.0,
            false,
            Some(7),
        ),
        row(
            Dof::Mtp,
            0.0,
            0.0,
            len(SegmentId::ForeFoot),
            0.0,
            false,
            Some(8),
        ),
    ]
}

/// Anatomical signs (SPEC §2). Positive rotation turns "up" toward "forward" for every axis.
pub(crate) fn anatomy_table(flat_ankle_angle_rad: f64) -> [JointAnatomy; 7] {
    let a = |dof, positive, negative, flexion_sign, neutral_rad| JointAnatomy {
        dof,
        positive,
        negative,
        flexion_sign,
        neutral_rad,
    };
    [
        // Positive q1 tips the spine forward.
        a(Dof::Spine, "flexion", "extension", 1.0, 0.0),
        // Positive q2 swings the upper arm backward relative to the trunk.
        a(Dof::Shoulder, "extension", "flexion", -1.0, 0.0),
        // Positive q3 swings the forearm backward (straightening a flexed elbow).
        a(Dof::Elbow, "extension", "flexion", -1.0, 0.0),
        // Positive q4 swings the thigh backward.
        a(Dof::Hip, "extension", "flexion", -1.0, 0.0),
        // Positive q5 swings the shank backward.
        a(Dof::Knee, "flexion", "extension", 1.0, 0.0),
        // Positive q6 turns the front of the foot down.
        a(
            Dof::Ankle,
            "plantarflexion",
            "dorsiflexion",
            -1.0,
            flat_ankle_angle_rad,
        ),
        // Positive q7 turns the toes down relative to the hind foot.
        a(Dof::Mtp, "flexion", "extension", 1.0, -flat_ankle_angle_rad),
    ]
}
