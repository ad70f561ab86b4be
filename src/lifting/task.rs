//! The task a user gives: who lifts what, from where to where, in how long, through which
//! postures, against which strength database, with which solver settings. Read from a TOML
//! file (docs/TASK_FORMAT.md) and checked field by field before any solve.

use crate::error::{check_range, Error, Result};
use crate::model::{Dof, Model, SubjectSpec};
use crate::strength::{AgeGroup, Population, PopulationSex, PopulationUsed};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Largest box weight accepted, N (≈ 100 kg; beyond it no lift is plausible).
pub const MAX_BOX_WEIGHT_N: f64 = 1000.0;
/// Allowed lift duration, s.
pub const DURATION_RANGE_S: (f64, f64) = (0.2, 10.0);

/// Allowed strength z-score, for a flag (`--z`), a search bound and the z of a percentile.
pub const Z_RANGE: (f64, f64) = (-3.0, 5.0);
/// Allowed NIOSH lifting frequency, lifts/min (the FM table ends at 15; above, FM = 0).
pub const FREQUENCY_RANGE_PER_MIN: (f64, f64) = (0.0, 60.0);
/// Allowed NIOSH asymmetry angle, degrees.
pub const ASYMMETRY_RANGE_DEG: (f64, f64) = (0.0, 180.0);

/// Check a strength z-score given as `field` of `source` (a file or a flag) against
/// [`Z_RANGE`].
pub fn check_z(source: &str, field: &str, z: f64) -> Result<f64> {
    let (lo, hi) = Z_RANGE;
    check_range(source, field, z, lo, hi, "")
}

/// The z-score of a strength percentile given as `field` of `source`: the percentile must be
/// strictly between 0 and 100 %, and its z within [`Z_RANGE`] (0.135–99.99997 %).
pub fn z_of_percentile(source: &str, field: &str, percentile: f64) -> Result<f64> {
    let (lo, hi) = Z_RANGE;
    let (p_lo, p_hi) = (
        crate::strength::percentile_from_z(lo),
        crate::strength::percentile_from_z(hi),
    );
    let allowed = format!("allowed {p_lo:.3}–{p_hi:.5} % (z {lo} to {hi})");
    if !percentile.is_finite() || percentile <= 0.0 || percentile >= 100.0 {
        return Err(Error::input(
            source,
            field,
            format!(
                "{} % is not strictly between 0 and 100 %; {allowed}",
                crate::error::number(percentile)
            ),
        ));
    }
    let z = crate::strength::z_from_percentile(percentile)
        .map_err(|e| Error::input(source, field, e.to_string()))?;
    if !(lo..=hi).contains(&z) {
        return Err(Error::input(
            source,
            field,
            format!(
                "{} % is z = {z:.2}, outside the strength model's range; {allowed}",
                crate::error::number(percentile)
            ),
        ));
    }
    Ok(z)
}

/// Refuse a workforce mix (`capable --workforce`, a capable request's `workforce`) that names
/// no population at all: an empty or blank string, or only commas. The mix itself (its
/// populations and fractions summing to 1) is parsed by
/// [`crate::percentile::capable::Workforce::parse`], which calls this first (an empty mix
/// used to be reported as "the fractions sum to -0"); `dynlift serve` calls it before any
/// other work too, so that such a request does not wait for a solve slot.
pub fn check_workforce_not_empty(source: &str, text: &str) -> Result<()> {
    if text.split(',').all(|part| part.trim().is_empty()) {
        return Err(Error::input(
            source,
            "workforce",
            format!(
                "{text:?} is empty; give POPULATION=FRACTION pairs separated by commas, the \
                 fractions (0–1) summing to 1 (e.g. female=0.4,male=0.6)"
            ),
        ));
    }
    Ok(())
}

/// Check a NIOSH lifting frequency against [`FREQUENCY_RANGE_PER_MIN`].
pub fn check_frequency(source: &str, field: &str, f: f64) -> Result<f64> {
    let (lo, hi) = FREQUENCY_RANGE_PER_MIN;
    check_range(source, field, f, lo, hi, "lifts/min")
}

/// Check a task name (a file or directory name of the results): one plain path component.
pub fn check_name(source: &str, name: &str) -> Result<()> {
    crate::error::check_file_name(source, "name", name)
}

/// A hand (grip centre) position: forward distance from the ankle and height above the ground.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandPosition {
    /// Forward distance in front of the ankle joint, m.
    pub z_m: f64,
    /// Height above the ground, m.
    pub y_m: f64,
}

/// The box.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Box weight, N (0–1000). Its mass is weight / g.
    pub weight_n: f64,
    /// Front-to-back size of the box, m; the collision radius is half of it (default 0.30).
    #[serde(default = "default_box_depth")]
    pub depth_m: f64,
    /// Bottom-to-top size of the box, m (default 0.25; drawn, and bounds the grip height).
    #[serde(default = "default_box_height")]
    pub height_m: f64,
    /// Height of the grip (hand) above the box's bottom, m (default 0: hands under the box, as
    /// in the study's floor lifts). The box bottom, hand height minus this, stays at or above
    /// the floor throughout the lift.
    #[serde(default)]
    pub grip_height_m: f64,
}

/// The held box as the rows hold it: a level rectangle `depth_m` front-to-back and `height_m`
/// bottom-to-top, centred forward on the grip point `hand` (`[z, y]`, m), its bottom
/// `grip_height_m` below it. Returns its centre `[z, y]` and half sizes `[depth/2, height/2]`,
/// m. The floor and clearance rows and the figures both use this one definition.
pub fn box_rectangle<T: crate::Real>(
    hand: [T; 2],
    depth_m: f64,
    height_m: f64,
    grip_height_m: f64,
) -> ([T; 2], [f64; 2]) {
    let half = [0.5 * depth_m, 0.5 * height_m];
    ([hand[0], hand[1] + (0.5 * height_m - grip_height_m)], half)
}

fn default_box_depth() -> f64 {
    0.30
}

fn default_box_height() -> f64 {
    0.25
}

/// The lift: duration and hand positions at start and end.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LiftSpec {
    /// Duration T, s.
    pub duration_s: f64,
    /// Hand position at t = 0.
    pub hand_start: HandPosition,
    /// Hand position at t = T.
    pub hand_end: HandPosition,
}

/// A posture: angles of the six spline-driven body joints in degrees (model sign, see
/// `dynlift model`). Any may be absent; absent ones are not tracked.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Posture {
    /// q1, deg (+ = flexion).
    pub spine_deg: Option<f64>,
    /// q2, deg (+ = extension).
    pub shoulder_deg: Option<f64>,
    /// q3, deg (+ = extension).
    pub elbow_deg: Option<f64>,
    /// q4, deg (+ = extension).
    pub hip_deg: Option<f64>,
    /// q5, deg (+ = flexion).
    pub knee_deg: Option<f64>,
    /// q6, deg (+ = plantarflexion; the flat foot under a vertical shank is the model's φ_f).
    pub ankle_deg: Option<f64>,
}

/// The six spline-driven joints, in the order of [`Posture::angles_rad`] ([`Dof::DRIVEN`]).
pub const POSTURE_JOINTS: [Dof; 6] = Dof::DRIVEN;

impl Posture {
    /// Angles in radians, `None` where absent, in [`POSTURE_JOINTS`] order.
    pub fn angles_rad(&self) -> [Option<f64>; 6] {
        [
            self.spine_deg,
            self.shoulder_deg,
            self.elbow_deg,
            self.hip_deg,
            self.knee_deg,
            self.ankle_deg,
        ]
        .map(|a| a.map(f64::to_radians))
    }

    /// A posture from six angles in radians.
    pub fn from_rad(q: [f64; 6]) -> Posture {
        let d = q.map(f64::to_degrees);
        Posture {
            spine_deg: Some(d[0]),
            shoulder_deg: Some(d[1]),
            elbow_deg: Some(d[2]),
            hip_deg: Some(d[3]),
            knee_deg: Some(d[4]),
            ankle_deg: Some(d[5]),
        }
    }

    /// True when no angle is given.
    pub fn is_empty(&self) -> bool {
        self.angles_rad().iter().all(Option::is_none)
    }
}

/// Measured or predicted postures to track (SPEC §5 item 8).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PostureSpec {
    /// Tracking tolerance ε, rad (default 0.1).
    #[serde(default = "default_tolerance")]
    pub tolerance_rad: f64,
    /// How the postures were obtained (free text, kept with the results).
    #[serde(default)]
    pub source: String,
    /// Posture at t = 0.
    #[serde(default)]
    pub start: Posture,
    /// Posture at t = T/2.
    #[serde(default)]
    pub mid: Posture,
    /// Posture at t = T.
    #[serde(default)]
    pub end: Posture,
}

fn default_tolerance() -> f64 {
    0.1
}

impl Default for PostureSpec {
    fn default() -> Self {
        PostureSpec {
            tolerance_rad: default_tolerance(),
            source: String::new(),
            start: Posture::default(),
            mid: Posture::default(),
            end: Posture::default(),
        }
    }
}

/// Which strength database to use.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrengthSpec {
    /// A built-in name (`default-male`, `female-18-25`, `static-male`, …) or a path relative to
    /// the task file. Absent in a task file: the database of the subject's own population
    /// (`subject.sex` × the age group of `subject.age_years`), filled in when the file is read.
    #[serde(default)]
    pub database: String,
}

/// `[strength]` absent from a task file: the subject's population decides (see [`StrengthSpec`]).
fn strength_by_subject() -> StrengthSpec {
    StrengthSpec {
        database: String::new(),
    }
}

fn default_database() -> String {
    "default-male".to_string()
}

impl Default for StrengthSpec {
    fn default() -> Self {
        StrengthSpec {
            database: default_database(),
        }
    }
}

/// How the motion is parameterised (SPEC §5): the task field `optimisation.formulation`. Named
/// so that it does not clash with the [`formulation`](super::formulation) module (#17).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Parameterisation {
    /// Feet flat and fixed exactly; global DOF and foot angles in closed form from the six
    /// spline-driven joints.
    #[default]
    Reduced,
    /// All 10 DOF as splines; feet contact as equality constraints at the grid points.
    Paper,
}

/// Optimisation settings of a task (all optional; defaults documented in docs/TASK_FORMAT.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OptimisationSpec {
    /// Parameterisation.
    pub formulation: Parameterisation,
    /// B-spline control points per DOF (4–20; default 5).
    pub control_points: usize,
    /// Time grid points for constraints and quadrature (odd, 5–401; default 31).
    pub grid_points: usize,
    /// Solver backend: "sqp" (default, our pure-Rust SQP), "sqp-craft" (the sqp-craft crate's
    /// SQP, kept for comparison) or "ipopt" (needs the `ipopt` feature).
    pub backend: crate::solver::Backend,
    /// Iteration cap of one solve.
    pub max_iterations: usize,
    /// Wall-time cap of one solve, s.
    pub max_time_s: f64,
    /// Paper formulation: how far heel, MTP and toe may leave their ground positions at a grid
    /// point, m (default 0.005; exact equalities over-determine the problem, SPEC §5).
    pub contact_tolerance_m: f64,
    /// Strength surfaces outside their valid angle and velocity ranges: "enforce" (default:
    /// constraint rows keep each limited joint's flexion angle and velocity inside the valid
    /// ranges of both its surfaces, so strength is used only where it was measured) or "clamp"
    /// (the value at the range's edge is used outside it, and the output names every
    /// excursion: joint, direction, how far).
    pub strength_range: StrengthRange,
}

/// How strength surfaces are used outside their valid ranges.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StrengthRange {
    /// Clamp to the range's edge (report the excursion).
    Clamp,
    /// Constraint rows keep the joints inside the ranges (default: strength data are used
    /// only where they were measured, issue #12).
    #[default]
    Enforce,
}

impl Default for OptimisationSpec {
    fn default() -> Self {
        OptimisationSpec {
            formulation: Parameterisation::Reduced,
            control_points: 5,
            grid_points: 31,
            backend: crate::solver::Backend::Sqp,
            max_iterations: 150,
            max_time_s: 30.0,
            contact_tolerance_m: 0.005,
            strength_range: StrengthRange::Enforce,
        }
    }
}

/// Work organisation of the task for the revised NIOSH lifting equation (not used by the
/// optimisation): lifting frequency, work duration, coupling, asymmetry.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NioshSpec {
    /// Lifts per minute (default 1; 0.2–15 tabulated, above 15 the FM is 0).
    pub frequency_lifts_per_min: f64,
    /// Work duration category: "short" (≤ 1 h, default), "moderate" (≤ 2 h), "long" (≤ 8 h).
    pub work_duration: crate::niosh::WorkDuration,
    /// Hand-to-box coupling: "good", "fair" (default) or "poor".
    pub coupling: crate::niosh::Coupling,
    /// Asymmetry angle, degrees (0 for the symmetric lifts dynlift models).
    pub asymmetry_deg: f64,
}

impl Default for NioshSpec {
    fn default() -> Self {
        NioshSpec {
            frequency_lifts_per_min: 1.0,
            work_duration: crate::niosh::WorkDuration::Short,
            coupling: crate::niosh::Coupling::Fair,
            asymmetry_deg: 0.0,
        }
    }
}

/// A lifting task as the user gives it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Task {
    /// Short name used for output files (default: the file stem).
    #[serde(default)]
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The worker.
    pub subject: SubjectSpec,
    /// The box.
    #[serde(rename = "box")]
    pub box_: BoxSpec,
    /// The lift.
    pub lift: LiftSpec,
    /// Postures to track.
    #[serde(default)]
    pub postures: PostureSpec,
    /// Strength database.
    #[serde(default = "strength_by_subject")]
    pub strength: StrengthSpec,
    /// Optimisation settings.
    #[serde(default)]
    pub optimisation: OptimisationSpec,
    /// Work organisation for the NIOSH lifting equation reported beside dynlift's answer.
    #[serde(default)]
    pub niosh: NioshSpec,
    /// Directory of the task file (for relative paths); not part of the file.
    #[serde(skip)]
    pub base_dir: Option<PathBuf>,
}

/// Largest task file read, bytes: a task with every field and its postures is a few kB, so
/// 4 MB only refuses what is not a task (e.g. `/dev/zero`, which was read until memory ran
/// out).
pub const MAX_TASK_FILE_BYTES: u64 = 4_000_000;

impl Task {
    /// Read and check a task file (at most [`MAX_TASK_FILE_BYTES`]).
    pub fn from_file(path: &Path) -> Result<Task> {
        let text = crate::error::read_text_limited(path, MAX_TASK_FILE_BYTES, "task file")?;
        let source = path.display().to_string();
        let mut task = Task::from_toml_str(&text, &source)?;
        if task.name.is_empty() {
            task.name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "task".into());
        }
        task.base_dir = path.parent().map(Path::to_path_buf);
        task.validate(&source)?;
        task.check_runnable(&source)?;
        Ok(task)
    }

    /// Parse a task from TOML text (`source_name` names it in errors) and check it.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Task> {
        let mut task: Task = toml::from_str(text)
            .map_err(|e| Error::input(source_name, "toml", e.to_string().trim_end().to_string()))?;
        if task.strength.database.trim().is_empty() {
            let source = format!("{source_name}: [subject]");
            task.strength.database = task.subject_population(&source)?.database_name();
        }
        task.validate(source_name)?;
        Ok(task)
    }

    /// The subject's own strength population: `subject.sex` × the age group of
    /// `subject.age_years` (18–25 when absent). An age outside 18–100 years is an error naming
    /// `source`.
    pub fn subject_population(&self, source: &str) -> Result<Population> {
        let sex = match self.subject.sex {
            crate::model::Sex::Male => PopulationSex::Male,
            crate::model::Sex::Female => PopulationSex::Female,
        };
        Ok(Population::new(
            sex,
            AgeGroup::of_age(self.subject.age_years, source)?,
        ))
    }

    /// What the task's strength is against: its database and, for a population's built-in
    /// database, the population.
    pub fn population_used(&self) -> PopulationUsed {
        PopulationUsed::of_database(&self.strength.database)
    }

    /// Check that this build can run the task: its solver backend is compiled in (a result
    /// read back for a report or an export need not be).
    pub fn check_runnable(&self, source: &str) -> Result<()> {
        if !self.optimisation.backend.is_available() {
            return Err(Error::input(
                source,
                "optimisation.backend",
                "\"ipopt\" is not compiled into this build of dynlift; rebuild with \
                 `cargo install --path . --features ipopt` (needs the Ipopt library, e.g. \
                 Debian's coinor-libipopt-dev), or use \"sqp\"",
            ));
        }
        Ok(())
    }

    /// Box mass, kg.
    pub fn box_mass_kg(&self) -> f64 {
        self.box_.weight_n / crate::GRAVITY_M_S2
    }

    /// Check every field against its allowed range, and the geometry against the subject's
    /// reach, before any solve.
    pub fn validate(&self, source: &str) -> Result<()> {
        if !self.name.is_empty() {
            check_name(source, &self.name)?;
        }
        self.subject.validate(&format!("{source}: [subject]"))?;
        check_range(
            source,
            "box.weight_n",
            self.box_.weight_n,
            0.0,
            MAX_BOX_WEIGHT_N,
            "N",
        )?;
        check_range(source, "box.depth_m", self.box_.depth_m, 0.0, 1.0, "m")?;
        check_range(source, "box.height_m", self.box_.height_m, 0.0, 1.0, "m")?;
        check_range(
            source,
            "box.grip_height_m",
            self.box_.grip_height_m,
            0.0,
            self.box_.height_m,
            "m (at most box.height_m)",
        )?;
        for (name, h) in [
            ("lift.hand_start.y_m", self.lift.hand_start),
            ("lift.hand_end.y_m", self.lift.hand_end),
        ] {
            if h.y_m < self.box_.grip_height_m {
                return Err(Error::input(
                    source,
                    name,
                    format!(
                        "{} m puts the box bottom below the floor (box.grip_height_m = {} m)",
                        h.y_m, self.box_.grip_height_m
                    ),
                ));
            }
        }
        let (lo, hi) = DURATION_RANGE_S;
        check_range(source, "lift.duration_s", self.lift.duration_s, lo, hi, "s")?;
        for (name, h) in [
            ("lift.hand_start", self.lift.hand_start),
            ("lift.hand_end", self.lift.hand_end),
        ] {
            check_range(source, &format!("{name}.z_m"), h.z_m, -1.0, 1.5, "m")?;
            check_range(source, &format!("{name}.y_m"), h.y_m, 0.0, 2.5, "m")?;
        }
        check_range(
            source,
            "postures.tolerance_rad",
            self.postures.tolerance_rad,
            1e-4,
            1.0,
            "rad",
        )?;
        let o = &self.optimisation;
        if !(4..=20).contains(&o.control_points) {
            return Err(Error::input(
                source,
                "optimisation.control_points",
                format!("{} is outside the allowed range 4–20", o.control_points),
            ));
        }
        if !(5..=401).contains(&o.grid_points) || o.grid_points.is_multiple_of(2) {
            return Err(Error::input(
                source,
                "optimisation.grid_points",
                format!(
                    "{} must be odd and within 5–401 (Simpson quadrature)",
                    o.grid_points
                ),
            ));
        }
        check_range(
            source,
            "optimisation.max_time_s",
            o.max_time_s,
            0.01,
            3600.0,
            "s",
        )?;
        check_range(
            source,
            "optimisation.contact_tolerance_m",
            o.contact_tolerance_m,
            0.0,
            0.05,
            "m",
        )?;
        if o.max_iterations == 0 || o.max_iterations > 100_000 {
            return Err(Error::input(
                source,
                "optimisation.max_iterations",
                format!("{} is outside the allowed range 1–100000", o.max_iterations),
            ));
        }
        check_frequency(
            source,
            "niosh.frequency_lifts_per_min",
            self.niosh.frequency_lifts_per_min,
        )?;
        let (lo, hi) = ASYMMETRY_RANGE_DEG;
        check_range(
            source,
            "niosh.asymmetry_deg",
            self.niosh.asymmetry_deg,
            lo,
            hi,
            "deg",
        )?;
        let model = Model::new(&self.subject)?;
        self.validate_geometry(&model, source)
    }

    /// Hand targets within reach and postures within joint limits.
    pub fn validate_geometry(&self, model: &Model, source: &str) -> Result<()> {
        // Reach: the grip centre can be no farther from the ankle than the fully extended
        // chain ankle → hip → shoulder → grip.
        let seg = |id| model.segment(id).length_m;
        use crate::model::SegmentId as S;
        let ankle = [0.0, model.foot.ankle_height_m];
        let reach =
            seg(S::Shank) + seg(S::Thigh) + seg(S::Spine) + seg(S::UpperArm) + seg(S::Forearm);
        for (name, h) in [
            ("lift.hand_start", self.lift.hand_start),
            ("lift.hand_end", self.lift.hand_end),
        ] {
            let d = (h.z_m - ankle[0]).hypot(h.y_m - ankle[1]);
            if d > reach {
                return Err(Error::input(
                    source,
                    name,
                    format!(
                        "the hand target is {d:.3} m from the ankle, beyond this subject's reach of {reach:.3} m"
                    ),
                ));
            }
        }
        for (name, p) in [
            ("postures.start", &self.postures.start),
            ("postures.mid", &self.postures.mid),
            ("postures.end", &self.postures.end),
        ] {
            for (k, a) in p.angles_rad().iter().enumerate() {
                if let Some(a) = a {
                    let dof = POSTURE_JOINTS[k];
                    let (lo, hi) = model.joint_limits[dof.index()];
                    let tol = self.postures.tolerance_rad;
                    if !a.is_finite() || *a < lo - tol || *a > hi + tol {
                        return Err(Error::input(
                            source,
                            format!("{name}.{}_deg", dof.name()),
                            format!(
                                "{:.1}° is outside the joint's range {:.1}°–{:.1}° (model sign)",
                                a.to_degrees(),
                                lo.to_degrees(),
                                hi.to_degrees()
                            ),
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}
