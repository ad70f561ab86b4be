//! A lab-trial generator built from the model's own kinematics, and writers for every reader
//! layout (test-only, independent of the readers): five lifts with standing between, the box
//! carried from the floor to a table and returned by an assistant while the subject stands,
//! place-and-hold or place-and-release ends, markers off the joint centres with skin motion and
//! gaps, a lab frame rotated about the vertical, plates from the model's own GRF and ZMP.

#![allow(dead_code, clippy::needless_range_loop)]

use dynlift::capture::LengthUnit;
use dynlift::capture::MarkerTrial;
use dynlift::dynamics::feet_fixed::full_state;
use dynlift::dynamics::{body_points, inverse_dynamics, JointState};
use dynlift::model::Model;
use rand::{Rng, SeedableRng};
use std::collections::BTreeMap;

pub const BODY: [&str; 8] = [
    "RSHO", "RELB", "RWRI", "RGTR", "RKNE", "RANK", "RHEE", "RTOE",
];
pub const BOX_MARKERS: [&str; 4] = ["FARUL", "FARDL", "NEARUL", "NEARDL"];

pub fn gaussian<R: Rng>(rng: &mut R) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

fn min_jerk(u: f64) -> (f64, f64, f64) {
    let u = u.clamp(0.0, 1.0);
    (
        u * u * u * (10.0 - 15.0 * u + 6.0 * u * u),
        30.0 * u * u * (1.0 - u) * (1.0 - u),
        60.0 * u - 180.0 * u * u + 120.0 * u * u * u,
    )
}

#[derive(Clone, Copy, PartialEq)]
enum BoxState {
    AtFloor,
    Carried,
    AtTable,
    Returning,
}

struct Phase {
    t0: f64,
    dur: f64,
    from: [f64; 6],
    to: [f64; 6],
    boxed: BoxState,
}

/// A generated trial: exact states, box centre, load, truth lifts, planar marker points.
pub struct Generated {
    pub rate_hz: f64,
    pub times: Vec<f64>,
    pub states: Vec<JointState<f64>>,
    pub box_centre: Vec<[f64; 2]>,
    pub box_mass_kg: Vec<f64>,
    /// (lift-off, placement) of every lift, s.
    pub lifts: Vec<(f64, f64)>,
}

/// The lift a generated trial repeats: the start strategy and hands, the end hands.
#[derive(Clone, Copy, Debug)]
pub struct LiftShape {
    /// Strategy of the start posture (the end is upright).
    pub strategy: dynlift::posture::predict::Strategy,
    /// Hand at the box's rest on the floor, `[z, y]` (forward of the ankle, above the floor), m.
    pub grip_hand: [f64; 2],
    /// Hand at the box's rest at its destination, `[z, y]`, m.
    pub place_hand: [f64; 2],
}

/// The paper's subject 5: a squat lift from a 2.5 cm riser to a 1 m table.
pub const SUBJECT_5: LiftShape = LiftShape {
    strategy: dynlift::posture::predict::Strategy::Squat,
    grip_hand: [0.418, 0.07],
    place_hand: [0.417, 1.088],
};

/// Postures (spine, shoulder, elbow, hip, knee, ankle; model sign): standing, and the
/// posture predictor's squat at a box on a 2.5 cm riser and upright at a 1 m table (hands as
/// in the paper's subject 5), so the lifts are ones a person can do.
pub fn postures(model: &Model) -> ([f64; 6], [f64; 6], [f64; 6]) {
    postures_for(model, &SUBJECT_5)
}

/// Standing, start and end postures of a lift shape (the posture predictor's).
pub fn postures_for(model: &Model, shape: &LiftShape) -> ([f64; 6], [f64; 6], [f64; 6]) {
    use dynlift::posture::predict::{predict_posture_with, PostureOptions, Strategy};
    let phi = model.foot.flat_ankle_angle_rad;
    let stand = [0.02, 0.0, -0.1, 0.0, 0.0, phi];
    let o = PostureOptions::default();
    let grip = predict_posture_with(model, shape.grip_hand, shape.strategy, 0.0, &o)
        .unwrap()
        .q;
    let place = predict_posture_with(model, shape.place_hand, Strategy::Upright, 0.0, &o)
        .unwrap()
        .q;
    (stand, grip, place)
}

/// Five (or `reps`) lifts at `rate_hz`; `release_at_once[k]` drops the hold after placement.
pub fn generate(model: &Model, rate_hz: f64, reps: usize, box_kg: f64, seed: u64) -> Generated {
    generate_shaped(model, rate_hz, reps, box_kg, seed, &SUBJECT_5)
}

/// [`generate`] for a given lift shape.
pub fn generate_shaped(
    model: &Model,
    rate_hz: f64,
    reps: usize,
    box_kg: f64,
    seed: u64,
    shape: &LiftShape,
) -> Generated {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (stand, grip, place) = postures_for(model, shape);
    let mut phases = Vec::new();
    let mut t = 0.0;
    let mut push = |t: &mut f64, dur: f64, from: [f64; 6], to: [f64; 6], b: BoxState| {
        phases.push(Phase {
            t0: *t,
            dur,
            from,
            to,
            boxed: b,
        });
        *t += dur;
    };
    let mut lifts = Vec::new();
    push(&mut t, 1.0, stand, stand, BoxState::AtFloor);
    for k in 0..reps {
        let vary =
            |rng: &mut rand_chacha::ChaCha8Rng, x: f64| x * (0.85 + 0.3 * rng.random::<f64>());
        push(&mut t, vary(&mut rng, 1.2), stand, grip, BoxState::AtFloor);
        push(&mut t, vary(&mut rng, 0.5), grip, grip, BoxState::AtFloor);
        let dur = vary(&mut rng, 1.5);
        lifts.push((t, t + dur));
        push(&mut t, dur, grip, place, BoxState::Carried);
        if k % 2 == 0 {
            push(&mut t, vary(&mut rng, 0.4), place, place, BoxState::AtTable);
        }
        push(&mut t, vary(&mut rng, 1.0), place, stand, BoxState::AtTable);
        push(&mut t, 0.5, stand, stand, BoxState::AtTable);
        push(&mut t, 1.2, stand, stand, BoxState::Returning);
        push(&mut t, vary(&mut rng, 0.8), stand, stand, BoxState::AtFloor);
    }
    let hand = |q6: &[f64; 6]| {
        let s = full_state(model, q6, &[0.0; 6], &[0.0; 6]);
        body_points(model, &s.q).hand
    };
    let (floor_box, table_box) = (hand(&grip), hand(&place));
    let n = (t * rate_hz).floor() as usize;
    let mut g = Generated {
        rate_hz,
        times: vec![],
        states: vec![],
        box_centre: vec![],
        box_mass_kg: vec![],
        lifts,
    };
    let mut p = 0;
    for i in 0..n {
        let ti = i as f64 / rate_hz;
        while p + 1 < phases.len() && ti >= phases[p + 1].t0 {
            p += 1;
        }
        let ph = &phases[p];
        let u = (ti - ph.t0) / ph.dur;
        let (s, sd, sdd) = min_jerk(u);
        let q: [f64; 6] = std::array::from_fn(|j| ph.from[j] + s * (ph.to[j] - ph.from[j]));
        let qd: [f64; 6] = std::array::from_fn(|j| sd / ph.dur * (ph.to[j] - ph.from[j]));
        let qdd: [f64; 6] =
            std::array::from_fn(|j| sdd / (ph.dur * ph.dur) * (ph.to[j] - ph.from[j]));
        let state = full_state(model, &q, &qd, &qdd);
        let (centre, mass) = match ph.boxed {
            BoxState::AtFloor => (floor_box, 0.0),
            BoxState::AtTable => (table_box, 0.0),
            BoxState::Carried => (body_points(model, &state.q).hand, box_kg),
            BoxState::Returning => (
                [
                    table_box[0] + s * (floor_box[0] - table_box[0]),
                    table_box[1] + s * (floor_box[1] - table_box[1]),
                ],
                0.0,
            ),
        };
        g.times.push(ti);
        g.states.push(state);
        g.box_centre.push(centre);
        g.box_mass_kg.push(mass);
    }
    g
}

/// How the trial sits in the lab.
#[derive(Clone, Copy)]
pub struct Lab {
    pub up: [f64; 3],
    pub forward: [f64; 3],
    pub lateral: [f64; 3],
    pub origin: [f64; 3],
}

impl Lab {
    pub fn place(&self, p: [f64; 2], lateral_m: f64) -> [f64; 3] {
        std::array::from_fn(|k| {
            self.origin[k]
                + p[0] * self.forward[k]
                + p[1] * self.up[k]
                + lateral_m * self.lateral[k]
        })
    }
    /// Z up, forward rotated `deg` about the vertical from +X.
    pub fn z_up(deg: f64) -> Lab {
        let a = deg.to_radians();
        Lab {
            up: [0.0, 0.0, 1.0],
            forward: [a.cos(), a.sin(), 0.0],
            lateral: [a.sin(), -a.cos(), 0.0],
            origin: [0.8, -0.3, 0.0],
        }
    }
    /// Y up (Motive), forward rotated `deg` about the vertical from +Z.
    pub fn y_up(deg: f64) -> Lab {
        let a = deg.to_radians();
        Lab {
            up: [0.0, 1.0, 0.0],
            forward: [a.sin(), 0.0, a.cos()],
            lateral: [a.cos(), 0.0, -a.sin()],
            origin: [0.2, 0.0, -0.7],
        }
    }
}

/// Noise of the markers.
#[derive(Clone, Copy)]
pub struct Noise {
    /// Marker offset from the joint centre, m (a fixed vector in the segment's frame, of this
    /// length at most; at least a third of it).
    pub offset_m: f64,
    /// Skin-motion amplitude, m (per marker and axis, a sinusoid of twice the segment angle).
    pub skin_m: f64,
    /// White noise, m.
    pub white_m: f64,
    /// Gaps per body marker (each up to `max_gap_s`).
    pub gaps: usize,
    /// Longest gap, s.
    pub max_gap_s: f64,
}

pub const EXACT: Noise = Noise {
    offset_m: 0.0,
    skin_m: 0.0,
    white_m: 0.0,
    gaps: 0,
    max_gap_s: 0.0,
};

pub const LAB_NOISE: Noise = Noise {
    offset_m: 0.03,
    skin_m: 0.004,
    white_m: 0.0008,
    gaps: 2,
    max_gap_s: 0.5,
};

fn angle(a: [f64; 2], b: [f64; 2]) -> f64 {
    (b[1] - a[1]).atan2(b[0] - a[0])
}

/// The markers of a generated trial in a lab, in metres (`box_markers`: include the box).
pub fn markers(
    model: &Model,
    g: &Generated,
    lab: &Lab,
    noise: Noise,
    box_markers: bool,
    seed: u64,
) -> MarkerTrial {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let wrist_to_grip = dynlift::capture::MarkerModelConstants::from_model(model).wrist_to_grip_m;
    // Per body marker: offset in its segment's frame (along, across), skin phases.
    let offsets: Vec<[f64; 2]> = (0..8)
        .map(|_| {
            let r = noise.offset_m * (1.0 / 3.0 + 2.0 / 3.0 * rng.random::<f64>());
            let a = rng.random::<f64>() * std::f64::consts::TAU;
            [r * a.cos(), r * a.sin()]
        })
        .collect();
    let phases: Vec<[f64; 3]> = (0..8)
        .map(|_| std::array::from_fn(|_| rng.random::<f64>() * 6.3))
        .collect();
    let mut tracks: Vec<Vec<[f64; 3]>> = vec![Vec::new(); 8];
    let mut box_tracks: Vec<Vec<[f64; 3]>> = vec![Vec::new(); 4];
    for (i, s) in g.states.iter().enumerate() {
        let p = body_points(model, &s.q);
        let d = [p.hand[0] - p.elbow[0], p.hand[1] - p.elbow[1]];
        let len = d[0].hypot(d[1]);
        let wrist = [
            p.hand[0] - wrist_to_grip * d[0] / len,
            p.hand[1] - wrist_to_grip * d[1] / len,
        ];
        let pts = [
            p.shoulder, p.elbow, wrist, p.hip, p.knee, p.ankle, p.heel, p.mtp,
        ];
        // The segment each marker rides on (its direction).
        let seg = [
            angle(p.hip, p.shoulder),
            angle(p.shoulder, p.elbow),
            angle(p.elbow, p.hand),
            angle(p.hip, p.knee),
            angle(p.knee, p.ankle),
            angle(p.knee, p.ankle),
            angle(p.heel, p.toe),
            angle(p.heel, p.toe),
        ];
        for m in 0..8 {
            let (c, sn) = (seg[m].cos(), seg[m].sin());
            let o = offsets[m];
            let q = [
                pts[m][0] + c * o[0] - sn * o[1],
                pts[m][1] + sn * o[0] + c * o[1],
            ];
            let mut x = lab.place(q, 0.12);
            for k in 0..3 {
                // Soft-tissue artefact: a function of the segment's orientation (it moves
                // with the body, not while the body is still).
                x[k] += noise.skin_m * (2.0 * seg[m] + phases[m][k]).sin()
                    + noise.white_m * gaussian(&mut rng);
            }
            tracks[m].push(x);
        }
        let b = g.box_centre[i];
        for (k, off) in [[0.15, 0.08], [0.15, -0.08], [-0.15, 0.08], [-0.15, -0.08]]
            .iter()
            .enumerate()
        {
            let lateral = if k % 2 == 0 { 0.2 } else { -0.2 };
            let mut x = lab.place([b[0] + off[0], b[1] + off[1]], lateral);
            for c in x.iter_mut() {
                *c += noise.white_m * gaussian(&mut rng);
            }
            box_tracks[k].push(x);
        }
    }
    // Gaps (interior, up to max_gap_s).
    let n = g.times.len();
    for track in tracks.iter_mut() {
        // Gap k lies in the k-th of `gaps` equal parts of the trial (gaps never touch).
        for k in 0..noise.gaps {
            let len = ((noise.max_gap_s * g.rate_hz).floor() as usize).max(1);
            let len = rng.random_range(1..=len);
            let part = n / noise.gaps;
            let a = k * part + rng.random_range(5..part - len - 5);
            for p in &mut track[a..a + len] {
                *p = [f64::NAN; 3];
            }
        }
    }
    let mut markers = BTreeMap::new();
    for (m, name) in BODY.iter().enumerate() {
        markers.insert(format!("BODY:{name}"), tracks[m].clone());
    }
    if box_markers {
        for (k, name) in BOX_MARKERS.iter().enumerate() {
            markers.insert(format!("BOX:{name}"), box_tracks[k].clone());
        }
    }
    MarkerTrial {
        rate_hz: g.rate_hz,
        times_s: g.times.clone(),
        first_frame: 1,
        markers,
        units: LengthUnit::Metres,
        source: "generated".into(),
    }
}

/// The plates' signals of a generated trial, from the model's own GRF and ZMP at `factor`
/// times the frame rate (exact kinematics there): rows (t, force on the plate in lab axes, CoP).
pub fn plate_samples(
    model: &Model,
    g: &Generated,
    lab: &Lab,
    factor: usize,
) -> Vec<(f64, [f64; 3], [f64; 3])> {
    let mut out = Vec::new();
    let n = g.times.len();
    for i in 0..n {
        for j in 0..factor {
            if i + 1 == n && j > 0 {
                break;
            }
            let t = g.times[i] + j as f64 / (g.rate_hz * factor as f64);
            // Interpolate state linearly between frames only at j = 0 exactly (exact frames);
            // sub-frame samples use the exact state of the nearer frame's neighbour average.
            let s = if j == 0 {
                g.states[i]
            } else {
                let w = j as f64 / factor as f64;
                let (a, b) = (&g.states[i], &g.states[(i + 1).min(n - 1)]);
                JointState {
                    q: std::array::from_fn(|k| a.q[k] * (1.0 - w) + b.q[k] * w),
                    qd: std::array::from_fn(|k| a.qd[k] * (1.0 - w) + b.qd[k] * w),
                    qdd: std::array::from_fn(|k| a.qdd[k] * (1.0 - w) + b.qdd[k] * w),
                }
            };
            let id = inverse_dynamics(model, &s, g.box_mass_kg[i]);
            let [h, v] = id.grf.force_n;
            let f_body: [f64; 3] = std::array::from_fn(|k| h * lab.forward[k] + v * lab.up[k]);
            let cop = lab.place([id.grf.zmp_z_m, 0.0], 0.0);
            out.push((t, f_body.map(|c| -c), cop));
        }
    }
    out
}

/// Motive force-plate CSV of plate samples (`factor` device samples per mocap frame), with one
/// duplicated row.
pub fn write_motive_plate_csv(
    samples: &[(f64, [f64; 3], [f64; 3])],
    factor: usize,
    lab: &Lab,
) -> String {
    let c = |z: f64, x: f64| lab.place([z, 0.0], x);
    let corners = [
        ("PosX_PosY", c(0.6, 0.4)),
        ("NegX_PosY", c(-0.3, 0.4)),
        ("NegX_NegY", c(-0.3, -0.2)),
        ("PosX_NegY", c(0.6, -0.2)),
    ];
    let mut s = String::from("Device Name,AMTI 1\nPlateLength,35.43\nPlateWidth,23.62\n");
    for (name, p) in corners {
        for (k, a) in ["X", "Y", "Z"].iter().enumerate() {
            s += &format!("{name}_{a},{:.6}\n", p[k]);
        }
    }
    s += "Offset_X,0\nOffset_Y,0\nOffset_Z,0\n\n";
    s += "MocapFrame,MocapTime,DeviceFrame,Fx,Fy,Fz,Mx,My,Mz,Cx,Cy,Cz\n";
    for (i, (_, f, cop)) in samples.iter().enumerate() {
        let mf = i / factor;
        let mt = mf as f64 * (samples[factor].0 - samples[0].0);
        let row = format!(
            "{mf},{mt:.6},{i},{:.9},{:.9},{:.9},0,0,0,{:.9},{:.9},{:.9}\n",
            f[0], f[1], f[2], cop[0], cop[1], cop[2]
        );
        s += &row;
        if i == 37 {
            s += &row;
        }
    }
    s
}

fn fmt(v: f64, scale: f64) -> String {
    if v.is_finite() {
        format!("{:.4}", v * scale)
    } else {
        String::new()
    }
}

/// OpenSim TRC in mm.
pub fn write_trc(trial: &MarkerTrial) -> String {
    let names: Vec<&String> = trial.markers.keys().collect();
    let n = trial.frame_count();
    let mut s = "PathFileType\t4\t(X/Y/Z)\tgenerated.trc\n".to_string();
    s += "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";
    s += &format!(
        "{r:.2}\t{r:.2}\t{n}\t{}\tmm\t{r:.2}\t1\t{n}\n",
        names.len(),
        r = trial.rate_hz
    );
    s += "Frame#\tTime";
    for name in &names {
        s += &format!("\t{name}\t\t");
    }
    s += "\n\t";
    for i in 1..=names.len() {
        s += &format!("\tX{i}\tY{i}\tZ{i}");
    }
    s += "\n\n";
    for i in 0..n {
        s += &format!("{}\t{:.5}", i + 1, trial.times_s[i]);
        for name in &names {
            for c in trial.markers[*name][i] {
                s += "\t";
                s += &fmt(c, 1000.0);
            }
        }
        s += "\n";
    }
    s
}

/// Motive CSV layouts.
#[derive(Clone, Copy, Debug)]
pub enum MotiveLayout {
    /// Format 1.22: first two cells of Type/Name/ID/Position empty, metres.
    V1_22,
    /// Format 1.22 as a lab exports it in millimetres.
    V1_22Millimetres,
    /// Newer: labelled rows, millimetres, a rigid body "Box" with quaternion and rigid-body
    /// markers, Euler rotation on a second rigid body.
    Labelled,
}

/// Motive CSV (markers `ASSET:NAME` as in the trial).
pub fn write_motive(trial: &MarkerTrial, layout: MotiveLayout) -> String {
    let names: Vec<&String> = trial.markers.keys().collect();
    let n = trial.frame_count();
    let (version, units, scale) = match layout {
        MotiveLayout::V1_22 => ("1.22", "Meters", 1.0),
        MotiveLayout::V1_22Millimetres => ("1.22", "Millimeters", 1000.0),
        MotiveLayout::Labelled => ("1.23", "Millimeters", 1000.0),
    };
    let mut s = format!(
        "Format Version,{version},Take Name,generated,Take Notes,,Capture Frame Rate,{r:.6},\
         Export Frame Rate,{r:.6},Capture Start Time,2026-12-12 08.00.00.000 AM,Capture Start \
         Frame,0,Total Frames in Take,{n},Total Exported Frames,{n},Rotation Type,Quaternion,\
         Length Units,{units},Coordinate Space,Global\n\n",
        r = trial.rate_hz
    );
    let labelled = matches!(layout, MotiveLayout::Labelled);
    let lab = |l: &str| {
        if labelled {
            format!(",{l}")
        } else {
            ",".to_string()
        }
    };
    let (mut ty, mut nm, mut id, mut kind, mut ax) = (
        lab("Type"),
        lab("Name"),
        lab("ID"),
        ",".to_string(),
        String::from("Frame,Time (Seconds)"),
    );
    let box_names: Vec<&&String> = names.iter().filter(|n| n.starts_with("BOX:")).collect();
    let mut extra_cols = 0;
    if labelled {
        // A "Tray" rigid body with Euler rotation, then the box as a rigid body (quaternion,
        // position, mean error) and rigid-body markers (positions, quality).
        for a in ["X", "Y", "Z", "X", "Y", "Z"] {
            ty += ",Rigid Body";
            nm += ",Tray";
            id += ",2";
            ax += &format!(",{a}");
        }
        kind += ",Rotation,Rotation,Rotation,Position,Position,Position";
        extra_cols += 6;
        for a in ["X", "Y", "Z", "W"] {
            ty += ",Rigid Body";
            nm += ",Crate";
            id += ",1";
            ax += &format!(",{a}");
            kind += ",Rotation";
        }
        extra_cols += 4;
        for a in ["X", "Y", "Z"] {
            ty += ",Rigid Body";
            nm += ",Crate";
            id += ",1";
            ax += &format!(",{a}");
            kind += ",Position";
        }
        ty += ",Rigid Body";
        nm += ",Crate";
        id += ",1";
        ax += ",";
        kind += ",Mean Marker Error";
        extra_cols += 4;
        for (k, b) in box_names.iter().enumerate() {
            for a in ["X", "Y", "Z"] {
                ty += ",Rigid Body Marker";
                nm += &format!(",Crate:Marker{}", k + 1);
                id += &format!(",1:{}", k + 1);
                ax += &format!(",{a}");
                kind += ",Position";
            }
            ty += ",Rigid Body Marker";
            nm += &format!(",Crate:Marker{}", k + 1);
            id += &format!(",1:{}", k + 1);
            ax += ",";
            kind += ",Marker Quality";
            let _ = b;
            extra_cols += 4;
        }
    }
    for (k, name) in names.iter().enumerate() {
        for a in ["X", "Y", "Z"] {
            ty += ",Marker";
            nm += &format!(",{name}");
            id += &format!(",{}", 100 + k);
            kind += ",Position";
            ax += &format!(",{a}");
        }
    }
    for row in [ty, nm, id, kind, ax] {
        s += &row;
        s += "\n";
    }
    for i in 0..n {
        s += &format!("{},{:.6}", i, trial.times_s[i]);
        for _ in 0..extra_cols {
            s += ",0.1";
        }
        for name in &names {
            for c in trial.markers[*name][i] {
                s += ",";
                s += &fmt(c, scale);
            }
        }
        s += "\n";
    }
    s
}

/// C3D in mm: Intel float, or integer (scale 0.1 mm) with a header/parameter disagreement
/// (header rate and scale differ), or big-endian MIPS float; optional events.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum C3dLayout {
    IntelFloat,
    IntegerWithDisagreement,
    MipsFloat,
    DecFloat,
}

pub fn write_c3d(trial: &MarkerTrial, layout: C3dLayout, events: &[(String, f64)]) -> Vec<u8> {
    let names: Vec<&String> = trial.markers.keys().collect();
    let n_pts = names.len();
    let n_frames = trial.frame_count();
    let integer = layout == C3dLayout::IntegerWithDisagreement;
    let big = layout == C3dLayout::MipsFloat;
    let dec = layout == C3dLayout::DecFloat;
    let scale: f32 = if integer { 0.1 } else { -0.1 };
    let i16b = |v: i16| {
        if big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    };
    let f32b = |v: f32| -> [u8; 4] {
        if big {
            v.to_be_bytes()
        } else if dec {
            if v == 0.0 {
                return [0; 4];
            }
            let b = (v * 4.0).to_bits().to_le_bytes();
            [b[2], b[3], b[0], b[1]]
        } else {
            v.to_le_bytes()
        }
    };
    let processor = if big {
        86
    } else if dec {
        85
    } else {
        84
    };
    let mut p: Vec<u8> = vec![0x01, 0x50, 0, processor];
    let group = |p: &mut Vec<u8>, id: i8, name: &str| {
        p.push(name.len() as u8);
        p.push((-id) as u8);
        p.extend_from_slice(name.as_bytes());
        p.extend_from_slice(&i16b(3));
        p.push(0);
    };
    let param = |p: &mut Vec<u8>, gid: i8, name: &str, ty: i8, dims: &[u8], data: &[u8]| {
        p.push(name.len() as u8);
        p.push(gid as u8);
        p.extend_from_slice(name.as_bytes());
        let offset = 2 + 1 + 1 + dims.len() + data.len() + 1;
        p.extend_from_slice(&i16b(offset as i16));
        p.push(ty as u8);
        p.push(dims.len() as u8);
        p.extend_from_slice(dims);
        p.extend_from_slice(data);
        p.push(0);
    };
    let strings = |list: &[&str]| -> (u8, Vec<u8>) {
        let w = list.iter().map(|s| s.len()).max().unwrap_or(1).max(1);
        let mut b = Vec::new();
        for s in list {
            let mut x = s.as_bytes().to_vec();
            x.resize(w, b' ');
            b.extend(x);
        }
        (w as u8, b)
    };
    let labels: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let (lw, lb) = strings(&labels);
    let data_blocks_needed = 1 + (names.len() * 20 + 400) / 512 + 1;
    let param_blocks = data_blocks_needed.max(2);
    let data_start = 2 + param_blocks;
    group(&mut p, 1, "POINT");
    param(&mut p, 1, "USED", 2, &[], &i16b(n_pts as i16));
    param(&mut p, 1, "SCALE", 4, &[], &f32b(scale));
    param(&mut p, 1, "RATE", 4, &[], &f32b(trial.rate_hz as f32));
    param(&mut p, 1, "FRAMES", 2, &[], &i16b(n_frames as u16 as i16));
    param(&mut p, 1, "DATA_START", 2, &[], &i16b(data_start as i16));
    param(&mut p, 1, "UNITS", -1, &[2], b"mm");
    param(&mut p, 1, "LABELS", -1, &[lw, n_pts as u8], &lb);
    if !events.is_empty() {
        group(&mut p, 2, "EVENT");
        param(&mut p, 2, "USED", 2, &[], &i16b(events.len() as i16));
        let l: Vec<&str> = events.iter().map(|e| e.0.as_str()).collect();
        let (w, b) = strings(&l);
        param(&mut p, 2, "LABELS", -1, &[w, events.len() as u8], &b);
        let ctx: Vec<&str> = events.iter().map(|_| "General").collect();
        let (w, b) = strings(&ctx);
        param(&mut p, 2, "CONTEXTS", -1, &[w, events.len() as u8], &b);
        let mut times = Vec::new();
        for e in events {
            let min = (e.1 / 60.0).floor();
            times.extend(f32b(min as f32));
            times.extend(f32b((e.1 - 60.0 * min) as f32));
        }
        param(&mut p, 2, "TIMES", 4, &[2, events.len() as u8], &times);
    }
    assert!(p.len() < 512 * param_blocks);
    p.resize(512 * param_blocks, 0);
    p[2] = param_blocks as u8;
    let mut h = vec![0u8; 512];
    h[0] = 2;
    h[1] = 0x50;
    let hw =
        |h: &mut Vec<u8>, k: usize, v: u16| h[2 * k..2 * k + 2].copy_from_slice(&i16b(v as i16));
    hw(&mut h, 1, n_pts as u16);
    hw(&mut h, 3, 1);
    hw(&mut h, 4, n_frames.min(65535) as u16);
    hw(&mut h, 5, 10);
    let (h_scale, h_rate) = if integer {
        (1.0f32, trial.rate_hz as f32 * 2.0)
    } else {
        (scale, trial.rate_hz as f32)
    };
    h[12..16].copy_from_slice(&f32b(h_scale));
    hw(&mut h, 8, data_start as u16);
    h[20..24].copy_from_slice(&f32b(h_rate));
    let mut d = Vec::new();
    for i in 0..n_frames {
        for nm in &names {
            let q = trial.markers[*nm][i];
            let missing = q.iter().any(|c| !c.is_finite());
            if integer {
                for c in q {
                    let v = if missing {
                        0
                    } else {
                        (c * 1000.0 / 0.1).round() as i16
                    };
                    d.extend_from_slice(&i16b(v));
                }
                d.extend_from_slice(&i16b(if missing { -1 } else { 0 }));
            } else {
                for c in q {
                    d.extend_from_slice(&f32b(if missing { 0.0 } else { (c * 1000.0) as f32 }));
                }
                d.extend_from_slice(&f32b(if missing { -1.0 } else { 0.0 }));
            }
        }
    }
    d.resize(d.len().div_ceil(512) * 512, 0);
    [h, p, d].concat()
}

/// Add pelvis markers RASI and RPSI (8 cm in front of and behind the hip joint, 8 cm above
/// it, the line between them level at β = 0 and turning with the model's pelvis rotation β).
pub fn add_pelvis_markers(g: &Generated, lab: &Lab, trial: &mut MarkerTrial, model: &Model) {
    add_tilted_pelvis_markers(g, lab, trial, model, 0.0);
}

/// [`add_pelvis_markers`] with the PSIS → ASIS line turned down by `tilt_rad` against the
/// pelvis (a person's ASIS–PSIS line is not level when the pelvis is upright).
pub fn add_tilted_pelvis_markers(
    g: &Generated,
    lab: &Lab,
    trial: &mut MarkerTrial,
    model: &Model,
    tilt_rad: f64,
) {
    for (name, a) in [("BODY:RASI", 0.08), ("BODY:RPSI", -0.08)] {
        let track = g
            .states
            .iter()
            .map(|s| {
                let hip = body_points(model, &s.q).hip;
                let (b, up) = (s.q[2] + tilt_rad, 0.08);
                let p = [
                    hip[0] + a * b.cos() + up * b.sin(),
                    hip[1] - a * b.sin() + up * b.cos(),
                ];
                lab.place(p, 0.12)
            })
            .collect();
        trial.markers.insert(name.to_string(), track);
    }
}

/// How far the generated motion's ZMP leaves the foot support region (heel … toe of the flat
/// feet), m: 0 when the lifts are balanced, as a person's are.
pub fn zmp_excursion_m(model: &Model, g: &Generated) -> f64 {
    let standing = model.standing_posture();
    let pts = body_points(model, &standing);
    let (heel, toe) = (pts.heel[0], pts.toe[0]);
    g.states
        .iter()
        .zip(&g.box_mass_kg)
        .map(|(s, m)| {
            let z = inverse_dynamics(model, s, *m).grf.zmp_z_m;
            (heel - z).max(z - toe).max(0.0)
        })
        .fold(0.0, f64::max)
}

/// A static (standing) calibration trial: the model's standing posture (legs straight and
/// vertical, arms hanging straight, feet flat) held for `seconds`, no box.
pub fn generate_standing(model: &Model, rate_hz: f64, seconds: f64) -> Generated {
    let phi = model.foot.flat_ankle_angle_rad;
    let stand = [0.0, 0.0, 0.0, 0.0, 0.0, phi];
    let state = full_state(model, &stand, &[0.0; 6], &[0.0; 6]);
    let n = (seconds * rate_hz).floor() as usize;
    Generated {
        rate_hz,
        times: (0..n).map(|i| i as f64 / rate_hz).collect(),
        states: vec![state; n],
        box_centre: vec![[0.4, 0.1]; n],
        box_mass_kg: vec![0.0; n],
        lifts: Vec::new(),
    }
}
