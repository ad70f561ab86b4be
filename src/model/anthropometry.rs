//! Segment parameters from stature and body mass: de Leva (1996), J Biomech 29:1223–1230,
//! adjusted Zatsiorsky–Seluyanov parameters (Table 4), with Winter's ankle and shoulder heights
//! (Biomechanics and Motor Control of Human Movement, Fig. 4.1). Every assumption beyond those
//! tables is stated where it is made and in docs/MODEL.md.

use super::{
    anatomy_table, dh_table, CollisionCircle, FootGeometry, Landmark, Model, Segment, SegmentId,
    NDOF, NSEG,
};
use crate::error::{check_range, Result};
use serde::{Deserialize, Serialize};

/// Allowed stature, m (human adult range; outside it the de Leva proportions are meaningless).
pub const STATURE_RANGE_M: (f64, f64) = (1.2, 2.3);
/// Allowed body mass, kg.
pub const MASS_RANGE_KG: (f64, f64) = (30.0, 250.0);
/// Allowed age, years (the youngest of Anderson et al. 2007's strength groups is 18; equal to
/// `strength::population::AGE_RANGE_YEARS`).
pub const AGE_RANGE_YEARS: (f64, f64) = (18.0, 100.0);

/// Sex of the subject: selects de Leva's male or female mass fractions and COM positions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sex {
    /// de Leva's male table (the paper's subjects are male).
    #[default]
    Male,
    /// de Leva's female mass and COM fractions (lengths and radii of gyration: male table).
    Female,
}

/// The allowed range of a measured segment value by its unit: lengths (m), masses (kg).
const SEGMENT_VALUE_RANGES: [(&str, f64, f64); 2] = [("m", 0.02, 1.2), ("kg", 0.05, 150.0)];

/// Measured segment values that replace the stature/mass-based defaults. Lengths are of the
/// model's links (both sides identical), masses of both sides together.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentOverrides {
    /// Hip joint centre → shoulder joint centre, m.
    pub spine_length_m: Option<f64>,
    /// Shoulder → elbow joint centre, m.
    pub upper_arm_length_m: Option<f64>,
    /// Elbow joint centre → grip centre, m.
    pub forearm_length_m: Option<f64>,
    /// Hip → knee joint centre, m.
    pub thigh_length_m: Option<f64>,
    /// Knee → ankle joint centre, m.
    pub shank_length_m: Option<f64>,
    /// Heel → toe tip, m.
    pub foot_length_m: Option<f64>,
    /// Ankle joint centre height above the sole, m.
    pub ankle_height_m: Option<f64>,
    /// Trunk + head + neck, kg.
    pub spine_mass_kg: Option<f64>,
    /// Both upper arms, kg.
    pub upper_arm_mass_kg: Option<f64>,
    /// Both forearms with hands, kg.
    pub forearm_mass_kg: Option<f64>,
    /// Both thighs, kg.
    pub thigh_mass_kg: Option<f64>,
    /// Both shanks, kg.
    pub shank_mass_kg: Option<f64>,
    /// Both feet, kg.
    pub foot_mass_kg: Option<f64>,
}

/// Who is being modelled: stature, body mass, sex and optional measured segments.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubjectSpec {
    /// Stature, m (1.2–2.3).
    pub stature_m: f64,
    /// Body mass, kg (30–250).
    pub mass_kg: f64,
    /// Sex (default male).
    #[serde(default)]
    pub sex: Sex,
    /// Age, years (optional; 18–100). With `sex` it chooses the subject's own strength
    /// population when the task names no database: below 40 → 18–25, 40–65 → 55–65, above 65 →
    /// over 65 (`strength::AgeGroup::of_age`); absent → 18–25.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub age_years: Option<f64>,
    /// Measured segment values (the `[subject.segments]` table of a task file).
    #[serde(default)]
    pub segments: SegmentOverrides,
}

impl SubjectSpec {
    /// A male subject of the given stature (m) and mass (kg) with default segments.
    pub fn male(stature_m: f64, mass_kg: f64) -> SubjectSpec {
        SubjectSpec {
            stature_m,
            mass_kg,
            sex: Sex::Male,
            age_years: None,
            segments: SegmentOverrides::default(),
        }
    }

    /// Check every value against its allowed range, and the measured segment masses together
    /// against the body mass; `source_name` names the file or flag.
    pub fn validate(&self, source_name: &str) -> Result<()> {
        let (lo, hi) = STATURE_RANGE_M;
        check_range(source_name, "stature_m", self.stature_m, lo, hi, "m")?;
        let (lo, hi) = MASS_RANGE_KG;
        check_range(source_name, "mass_kg", self.mass_kg, lo, hi, "kg")?;
        if let Some(age) = self.age_years {
            let (lo, hi) = AGE_RANGE_YEARS;
            check_range(source_name, "age_years", age, lo, hi, "years")?;
        }
        // Every measured segment value by the rule of its unit, read from the field's name
        // (`…_m`: a length, `…_kg`: a mass), so that no field can be left unchecked.
        let fields = toml::Table::try_from(self.segments)
            .map_err(|e| crate::Error::Numerical(format!("{source_name}: segments: {e}")))?;
        for (unit, lo, hi) in SEGMENT_VALUE_RANGES {
            let suffix = format!("_{unit}");
            for (name, value) in fields.iter().filter(|(k, _)| k.ends_with(&suffix)) {
                if let Some(v) = value.as_float() {
                    check_range(source_name, &format!("segments.{name}"), v, lo, hi, unit)?;
                }
            }
        }
        // The measured masses are parts of the body (arms and legs both sides together): they
        // cannot weigh more than the whole of it.
        let measured: Vec<(&String, f64)> = fields
            .iter()
            .filter(|(k, _)| k.ends_with("_kg"))
            .filter_map(|(k, v)| v.as_float().map(|m| (k, m)))
            .collect();
        let sum_kg: f64 = measured.iter().map(|(_, m)| m).sum();
        if sum_kg > self.mass_kg {
            let names: Vec<String> = measured
                .iter()
                .map(|(k, m)| format!("{k} = {}", crate::error::number(*m)))
                .collect();
            return Err(crate::Error::input(
                source_name,
                "segments",
                format!(
                    "the measured segment masses sum to {} kg ({}), more than the body mass \
                     mass_kg = {} kg; together they must not exceed it",
                    crate::error::number(sum_kg),
                    names.join(", "),
                    crate::error::number(self.mass_kg)
                ),
            ));
        }
        Ok(())
    }
}

/// de Leva (1996) Table 4 values for one segment: mass fraction, COM fraction from the first
/// endpoint, transverse radius of gyration fraction (rotation in the sagittal plane), length
/// fraction of stature.
struct DeLeva {
    mass: f64,
    com: f64,
    r_trans: f64,
    length: f64,
}

fn de_leva(sex: Sex) -> [DeLeva; 8] {
    let (m, c): ([f64; 8], [f64; 8]) = match sex {
        Sex::Male => (
            [6.94, 43.46, 2.71, 1.62, 0.61, 14.16, 4.33, 1.37],
            [59.76, 44.86, 57.72, 45.74, 79.00, 40.95, 44.59, 44.15],
        ),
        Sex::Female => (
            [6.68, 42.57, 2.55, 1.38, 0.56, 14.78, 4.81, 1.29],
            [58.94, 41.51, 57.54, 45.59, 74.74, 36.12, 44.16, 40.14],
        ),
    };
    let r = [37.6, 34.7, 26.9, 26.5, 51.3, 32.9, 24.9, 24.5];
    let l = [
        0.1168, 0.3055, 0.1618, 0.1545, 0.0495, 0.2425, 0.2493, 0.1482,
    ];
    // de Leva's rounded female fractions sum to 99.99 % (head + trunk + 2 × limbs); normalise
    // so the segments always add up to the body mass.
    let total = m[HEAD] + m[TRUNK] + 2.0 * (m[UPPER_ARM..].iter().sum::<f64>());
    std::array::from_fn(|i| DeLeva {
        mass: m[i] / total,
        com: c[i] / 100.0,
        r_trans: r[i] / 100.0,
        length: l[i],
    })
}
const HEAD: usize = 0;
const TRUNK: usize = 1;
const UPPER_ARM: usize = 2;
const FOREARM: usize = 3;
const HAND: usize = 4;
const THIGH: usize = 5;
const SHANK: usize = 6;
const FOOT: usize = 7;

/// Winter: ankle height / stature.
const ANKLE_HEIGHT_FRACTION: f64 = 0.039;
/// Winter: shoulder height / stature (puts the shoulder joint on the spine link).
const SHOULDER_HEIGHT_FRACTION: f64 = 0.818;
/// Assumed foot proportions (fractions of heel–toe length): the heel lies 0.20 behind the
/// ankle, the MTP joint 0.72 in front of the heel; the foot COM at half the ankle height.
const HEEL_TO_ANKLE_FRACTION: f64 = 0.20;
const HEEL_TO_MTP_FRACTION: f64 = 0.72;

/// Combine point masses with own COM inertias into one body: (mass, com, inertia about com).
fn combine(parts: &[(f64, f64, f64)]) -> (f64, f64, f64) {
    let m: f64 = parts.iter().map(|p| p.0).sum();
    let c = parts.iter().map(|p| p.0 * p.1).sum::<f64>() / m;
    let i = parts
        .iter()
        .map(|p| p.2 + p.0 * (p.1 - c) * (p.1 - c))
        .sum::<f64>();
    (m, c, i)
}

/// Scale a segment's mass to `mass` keeping the COM and radius of gyration.
fn with_mass(seg: &mut Segment, mass: Option<f64>) {
    if let Some(m) = mass {
        seg.inertia_com_kg_m2 *= m / seg.mass_kg;
        seg.mass_kg = m;
    }
}

pub(super) fn build(subject: &SubjectSpec) -> Result<Model> {
    subject.validate("subject")?;
    let h = subject.stature_m;
    let body = subject.mass_kg;
    let t = de_leva(subject.sex);
    let o = &subject.segments;
    let mass = |i: usize| t[i].mass * body;

    // Leg.
    let thigh_len = o.thigh_length_m.unwrap_or(t[THIGH].length * h);
    let shank_len = o.shank_length_m.unwrap_or(t[SHANK].length * h);
    let ankle_h = o.ankle_height_m.unwrap_or(ANKLE_HEIGHT_FRACTION * h);
    let foot_len = o.foot_length_m.unwrap_or(t[FOOT].length * h);
    let hip_height = thigh_len + shank_len + ankle_h;

    // Spine: hip joint centre (de Leva's mid-hip) → shoulder joint centre at Winter's shoulder
    // height. Trunk COM from the suprasternale (de Leva's trunk runs mid-hip → suprasternale);
    // head COM below the vertex; both on the spine line. A measured spine length scales all.
    let default_spine = SHOULDER_HEIGHT_FRACTION * h
        - (t[THIGH].length + t[SHANK].length + ANKLE_HEIGHT_FRACTION) * h;
    let spine_len = o.spine_length_m.unwrap_or(default_spine);
    let scale = spine_len / default_spine;
    let trunk_len = t[TRUNK].length * h * scale;
    let trunk_com = trunk_len * (1.0 - t[TRUNK].com);
    let vertex = (1.0 - (t[THIGH].length + t[SHANK].length + ANKLE_HEIGHT_FRACTION)) * h * scale;
    let head_len = t[HEAD].length * h * scale;
    let head_com = vertex - t[HEAD].com * head_len;
    let (m_sp, c_sp, i_sp) = combine(&[
        (
            mass(TRUNK),
            trunk_com,
            mass(TRUNK) * (t[TRUNK].r_trans * trunk_len).powi(2),
        ),
        (
            mass(HEAD),
            head_com,
            mass(HEAD) * (t[HEAD].r_trans * head_len).powi(2),
        ),
    ]);

    // Arms (both sides: ×2). The grip centre is placed at the hand's COM (a power grip holds
    // the load in the palm), so the forearm link runs elbow → hand COM.
    let ua_len = o.upper_arm_length_m.unwrap_or(t[UPPER_ARM].length * h);
    let fa_default = t[FOREARM].length * h;
    let hand_default = t[HAND].length * h;
    let grip_default = fa_default + t[HAND].com * hand_default;
    let fa_scale = o.forearm_length_m.map_or(1.0, |l| l / grip_default);
    let (fa_len, hand_len) = (fa_default * fa_scale, hand_default * fa_scale);
    let grip_len = fa_len + t[HAND].com * hand_len;
    let (m_fa, c_fa, i_fa) = combine(&[
        (
            2.0 * mass(FOREARM),
            t[FOREARM].com * fa_len,
            2.0 * mass(FOREARM) * (t[FOREARM].r_trans * fa_len).powi(2),
        ),
        (
            2.0 * mass(HAND),
            grip_len,
            2.0 * mass(HAND) * (t[HAND].r_trans * hand_len).powi(2),
        ),
    ]);

    // Foot: heel, ankle, MTP on a flat sole; the hind-foot link runs ankle → MTP (on the sole).
    let heel_to_ankle = HEEL_TO_ANKLE_FRACTION * foot_len;
    let ankle_to_mtp = (HEEL_TO_MTP_FRACTION - HEEL_TO_ANKLE_FRACTION) * foot_len;
    let mtp_to_toe = (1.0 - HEEL_TO_MTP_FRACTION) * foot_len;
    let phi = ankle_h.atan2(ankle_to_mtp);
    let hind_len = ankle_h.hypot(ankle_to_mtp);
    // A point given in the flat-foot pose relative to the ankle (forward, up) → hind-foot frame.
    let (u, n) = ([phi.cos(), -phi.sin()], [-phi.sin(), -phi.cos()]);
    let to_local = |r: [f64; 2]| (r[0] * u[0] + r[1] * u[1], r[0] * n[0] + r[1] * n[1]);
    let foot_com = to_local([t[FOOT].com * foot_len - heel_to_ankle, -0.5 * ankle_h]);
    let heel = to_local([-heel_to_ankle, -ankle_h]);

    let seg = |id, length_m, mass_kg, com_along_m, com_perp_m, inertia_com_kg_m2| Segment {
        id,
        length_m,
        mass_kg,
        com_along_m,
        com_perp_m,
        inertia_com_kg_m2,
    };
    let gyr = |i: usize, len: f64| (t[i].r_trans * len).powi(2);
    // A segment of both sides (arm or leg) of de Leva's segment `i`, `len` long: COM on its
    // line at de Leva's fraction, inertia from de Leva's transverse radius of gyration.
    let limb = |id, i: usize, len: f64| {
        seg(
            id,
            len,
            2.0 * mass(i),
            t[i].com * len,
            0.0,
            2.0 * mass(i) * gyr(i, len),
        )
    };
    let mut segments: [Segment; NSEG] = [
        seg(SegmentId::Spine, spine_len, m_sp, c_sp, 0.0, i_sp),
        limb(SegmentId::UpperArm, UPPER_ARM, ua_len),
        seg(SegmentId::Forearm, grip_len, m_fa, c_fa, 0.0, i_fa),
        limb(SegmentId::Thigh, THIGH, thigh_len),
        limb(SegmentId::Shank, SHANK, shank_len),
        seg(
            SegmentId::HindFoot,
            hind_len,
            2.0 * mass(FOOT),
            foot_com.0,
            foot_com.1,
            2.0 * mass(FOOT) * gyr(FOOT, foot_len),
        ),
        // The toes are taken as massless (their mass is inside the foot's de Leva value).
        seg(
            SegmentId::ForeFoot,
            mtp_to_toe,
            0.0,
            0.5 * mtp_to_toe,
            0.0,
            0.0,
        ),
    ];
    let measured_masses = [
        o.spine_mass_kg,
        o.upper_arm_mass_kg,
        o.forearm_mass_kg,
        o.thigh_mass_kg,
        o.shank_mass_kg,
        o.foot_mass_kg,
    ];
    for (segment, mass) in segments.iter_mut().zip(measured_masses) {
        with_mass(segment, mass);
    }

    let deg = f64::to_radians;
    let inf = f64::INFINITY;
    // Joint ranges of reference/anthropometry.md mapped onto the model's signs (see
    // docs/MODEL.md). The ankle's dorsiflexion uses the upper value of its range (25°), since a
    // squat lift needs it; the ankle and MTP ranges are about the flat-foot neutral.
    let mut joint_limits = [(-inf, inf); NDOF];
    joint_limits[3] = (deg(-30.0), deg(90.0));
    joint_limits[4] = (deg(-180.0), deg(60.0));
    joint_limits[5] = (deg(-150.0), deg(5.0));
    joint_limits[6] = (deg(-125.0), deg(15.0));
    joint_limits[7] = (deg(-5.0), deg(140.0));
    joint_limits[8] = (phi - deg(25.0), phi + deg(50.0));
    joint_limits[9] = (-phi - deg(70.0), -phi + deg(30.0));

    // Collision circles (assumed proportions of stature; docs/MODEL.md): abdomen and chest on
    // the spine line, two on the thigh, one at the knee, two on the shank.
    let lm = |name, segment, along_m| Landmark {
        name,
        segment,
        along_m,
        perp_m: 0.0,
    };
    let circle = |name, segment, along_m, r: f64| CollisionCircle {
        centre: lm(name, segment, along_m),
        radius_m: r * h,
    };
    let collision_circles = [
        circle("abdomen", SegmentId::Spine, 0.25 * spine_len, 0.062),
        circle("chest", SegmentId::Spine, 0.65 * spine_len, 0.062),
        circle("thigh_proximal", SegmentId::Thigh, 0.35 * thigh_len, 0.040),
        circle("thigh_distal", SegmentId::Thigh, 0.75 * thigh_len, 0.036),
        circle("knee", SegmentId::Shank, 0.0, 0.030),
        circle("shank_proximal", SegmentId::Shank, 0.35 * shank_len, 0.028),
        circle("shank_distal", SegmentId::Shank, 0.70 * shank_len, 0.022),
    ];
    // Foot collision circles (ours, for the box; docs/MODEL.md), each resting on the sole of
    // the flat foot: the ankle (radius half the ankle height, centred under the joint), the
    // instep half-way to the MTP joint (radius a quarter of the ankle height) and the toes
    // (half-way along the fore foot, radius an eighth of the ankle height).
    let foot_circle = |name, segment, (along_m, perp_m): (f64, f64), radius_m| CollisionCircle {
        centre: Landmark {
            name,
            segment,
            along_m,
            perp_m,
        },
        radius_m,
    };
    let foot_circles = [
        foot_circle(
            "ankle",
            SegmentId::HindFoot,
            to_local([0.0, -0.5 * ankle_h]),
            0.5 * ankle_h,
        ),
        foot_circle(
            "instep",
            SegmentId::HindFoot,
            to_local([0.5 * ankle_to_mtp, -0.75 * ankle_h]),
            0.25 * ankle_h,
        ),
        // The flat fore foot runs forward along the sole; its positive normal points down.
        foot_circle(
            "toes",
            SegmentId::ForeFoot,
            (0.5 * mtp_to_toe, -0.125 * ankle_h),
            0.125 * ankle_h,
        ),
    ];

    Ok(Model {
        subject: *subject,
        hip_height_m: hip_height,
        dh: dh_table(hip_height, &segments),
        segments,
        joint_limits,
        anatomy: anatomy_table(phi),
        foot: FootGeometry {
            ankle_height_m: ankle_h,
            heel_to_ankle_m: heel_to_ankle,
            ankle_to_mtp_m: ankle_to_mtp,
            mtp_to_toe_m: mtp_to_toe,
            flat_ankle_angle_rad: phi,
        },
        heel: Landmark {
            name: "heel",
            segment: SegmentId::HindFoot,
            along_m: heel.0,
            perp_m: heel.1,
        },
        collision_circles,
        foot_circles,
    })
}
