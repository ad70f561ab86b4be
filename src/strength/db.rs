//! The strength database: one TOML file per population holding, for every joint and direction,
//! the surface, CV, units, sign convention, valid range and provenance (format in
//! `data/strength/README.md`).

use super::surface::Surface;
use super::{BodySize, Direction, StrengthJoint, TorqueLimits, TorqueLimitsWithGradient};
use crate::{Error, Real, Result, GRAVITY_M_S2};

/// Names accepted by [`StrengthDb::builtin`].
pub const BUILTIN_NAMES: [&str; 12] = [
    "default-male",
    "static-male",
    "anderson-male",
    "male-spine-chaffin",
    "male-spine-gymnast",
    "male-spine-flat",
    "male-paper-sources",
    "female-18-25",
    "female-55-65",
    "female-over-65",
    "male-55-65",
    "male-over-65",
];

fn builtin_text(name: &str) -> Option<&'static str> {
    Some(match name {
        "default-male" => include_str!("../../data/strength/default-male.toml"),
        "static-male" => include_str!("../../data/strength/static-male.toml"),
        "anderson-male" => include_str!("../../data/strength/anderson-male.toml"),
        "male-spine-chaffin" => include_str!("../../data/strength/male-spine-chaffin.toml"),
        "male-spine-gymnast" => include_str!("../../data/strength/male-spine-gymnast.toml"),
        "male-spine-flat" => include_str!("../../data/strength/male-spine-flat.toml"),
        "male-paper-sources" => include_str!("../../data/strength/male-paper-sources.toml"),
        "female-18-25" => include_str!("../../data/strength/female-18-25.toml"),
        "female-55-65" => include_str!("../../data/strength/female-55-65.toml"),
        "female-over-65" => include_str!("../../data/strength/female-over-65.toml"),
        "male-55-65" => include_str!("../../data/strength/male-55-65.toml"),
        "male-over-65" => include_str!("../../data/strength/male-over-65.toml"),
        _ => return None,
    })
}

/// The file format tag written in every database.
pub const FORMAT_TAG: &str = "dynlift-strength-1";

/// How logistic and constant surfaces scale with body size.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "method", rename_all = "kebab-case")]
pub enum BodyScaling {
    /// Coefficients are absolute N·m; body size is ignored.
    None,
    /// τ(body) = τ(reference) · (m·h)/(m_ref·h_ref): the m·g·h normalisation of Anderson et al.
    /// (2007), applied to every joint.
    MassStature {
        /// The body the coefficients were made for.
        reference: BodySize,
    },
}

impl BodyScaling {
    /// Factor for logistic/constant surfaces for `body`.
    #[inline]
    pub fn ratio(&self, body: &BodySize) -> f64 {
        match self {
            BodyScaling::None => 1.0,
            BodyScaling::MassStature { reference } => {
                (body.mass_kg * body.stature_m) / (reference.mass_kg * reference.stature_m)
            }
        }
    }
}

/// Velocity variable a surface's coefficients and velocity range are written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum VelocityConvention {
    /// Anatomical flexion velocity (rad/s): positive = the flexion angle increases.
    Flexion,
    /// Shortening velocity (rad/s): positive = concentric for this direction (Anderson's ω).
    Shortening,
}

impl VelocityConvention {
    fn name(self) -> &'static str {
        match self {
            VelocityConvention::Flexion => "flexion",
            VelocityConvention::Shortening => "shortening",
        }
    }
}

/// One joint direction's strength entry.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct DirectionStrength {
    /// The joint.
    pub joint: StrengthJoint,
    /// The anatomical direction of the torque this entry limits.
    pub direction: Direction,
    /// +1 if this entry gives the upper (model-positive) limit, −1 for the lower.
    pub model_sign: f64,
    /// The peak-torque surface.
    pub surface: Surface,
    /// Coefficient of variation of the population (0 < CV < 1).
    pub cv: f64,
    /// Number of body sides the coefficients describe; the limit is multiplied by
    /// (2 / sides) for bilateral joints, 1 for the spine.
    pub sides: u32,
    /// Velocity variable of the coefficients and of `velocity_range_rad_s`.
    pub velocity_convention: VelocityConvention,
    /// Valid anatomical flexion angle range, rad.
    pub angle_range_rad: [f64; 2],
    /// Valid velocity range (in `velocity_convention`), rad/s.
    pub velocity_range_rad_s: [f64; 2],
    /// Provenance: where the numbers come from and what was assumed.
    pub source: String,
}

impl DirectionStrength {
    /// Multiplier from the file's sides to the model's (both sides for bilateral joints).
    fn side_factor(&self) -> f64 {
        let model_sides = if self.joint.is_bilateral() { 2.0 } else { 1.0 };
        model_sides / f64::from(self.sides)
    }

    /// The surface's own velocity variable from the anatomical flexion velocity.
    #[inline]
    pub fn surface_velocity<T: Real>(&self, flexion_velocity_rad_s: T) -> T {
        match self.velocity_convention {
            VelocityConvention::Flexion => flexion_velocity_rad_s,
            VelocityConvention::Shortening => {
                if self.direction.increases_flexion_angle() {
                    flexion_velocity_rad_s
                } else {
                    -flexion_velocity_rad_s
                }
            }
        }
    }

    /// Peak torque magnitude (N·m, ≥ 0) for the model (both sides of bilateral joints), z = 0,
    /// and whether (angle, velocity) had to be clamped into the valid range.
    #[inline]
    pub fn peak_torque<T: Real>(
        &self,
        flexion_angle_rad: T,
        flexion_velocity_rad_s: T,
        reference_scale: f64,
        m_g_h: f64,
    ) -> (T, bool) {
        let (q, q_out) = clamp(flexion_angle_rad, self.angle_range_rad);
        let (w, w_out) = clamp(
            self.surface_velocity(flexion_velocity_rad_s),
            self.velocity_range_rad_s,
        );
        let tau = self.surface.peak_torque(q, w, reference_scale, m_g_h) * self.side_factor();
        (tau, q_out || w_out)
    }

    /// [`Self::peak_torque`] in f64 with its derivatives, written out by hand for the solve's
    /// derivative path: (τ, [∂τ/∂flexion angle, ∂τ/∂flexion velocity], out of range). N·m, N·m
    /// per rad and per rad/s; a clamped variable has derivative 0.
    #[inline]
    pub fn peak_torque_with_gradient(
        &self,
        flexion_angle_rad: f64,
        flexion_velocity_rad_s: f64,
        reference_scale: f64,
        m_g_h: f64,
    ) -> (f64, [f64; 2], bool) {
        let (q, q_out) = clamp(flexion_angle_rad, self.angle_range_rad);
        let w_sign = self.surface_velocity(1.0);
        let (w, w_out) = clamp(
            self.surface_velocity(flexion_velocity_rad_s),
            self.velocity_range_rad_s,
        );
        let (tau, [dq, dw]) = self
            .surface
            .peak_torque_with_gradient(q, w, reference_scale, m_g_h);
        let side = self.side_factor();
        let dq = if q_out { 0.0 } else { dq * side };
        let dw = if w_out { 0.0 } else { dw * w_sign * side };
        (tau * side, [dq, dw], q_out || w_out)
    }

    /// [`Self::percentile_factor`] with its derivative in z.
    #[inline]
    pub fn percentile_factor_with_slope(&self, z: f64) -> (f64, f64) {
        let f = z * self.cv + 1.0;
        if f > 0.0 {
            (f, self.cv)
        } else {
            (0.0, 0.0)
        }
    }

    /// Percentile factor max(1 + z·CV, 0) (SPEC §4; floored so a limit never changes sign).
    #[inline]
    pub fn percentile_factor<T: Real>(&self, z: T) -> T {
        let f = z * self.cv + 1.0;
        if f.re() > 0.0 {
            f
        } else {
            T::from(0.0)
        }
    }
}

#[inline]
fn clamp<T: Real>(x: T, range: [f64; 2]) -> (T, bool) {
    let r = x.re();
    if r < range[0] {
        (T::from(range[0]), true)
    } else if r > range[1] {
        (T::from(range[1]), true)
    } else {
        (x, false)
    }
}

/// A strength database: every joint's two directions. Immutable once loaded.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StrengthDb {
    /// Short name ("default-male").
    pub name: String,
    /// Free text: what population, how built.
    pub description: String,
    /// Where it was loaded from (a path or "builtin:NAME").
    pub source_name: String,
    /// Body-size scaling of logistic and constant surfaces.
    pub body_scaling: BodyScaling,
    /// `[joint index][0 = model-positive (upper), 1 = model-negative (lower)]`.
    entries: [[DirectionStrength; 2]; 6],
}

/// Largest strength database file read, bytes: the bundled ones are under 20 kB; 16 MB only
/// refuses what is not a database (e.g. a device read without end).
pub const MAX_DATABASE_FILE_BYTES: u64 = 16_000_000;

impl StrengthDb {
    /// A database shipped with dynlift (see [`BUILTIN_NAMES`]); embedded, works from any cwd.
    pub fn builtin(name: &str) -> Result<StrengthDb> {
        // Each built-in database is parsed and validated once per process and cloned after:
        // a study builds problems for every task and its files, a server for every request
        // (about 0.2 ms a parse against microseconds a clone).
        static PARSED: [std::sync::OnceLock<StrengthDb>; BUILTIN_NAMES.len()] =
            [const { std::sync::OnceLock::new() }; BUILTIN_NAMES.len()];
        let Some(slot) = BUILTIN_NAMES.iter().position(|n| *n == name) else {
            return Self::parse_builtin(name); // the unknown name's error
        };
        if let Some(db) = PARSED[slot].get() {
            return Ok(db.clone());
        }
        let db = Self::parse_builtin(name)?;
        Ok(PARSED[slot].get_or_init(|| db).clone())
    }

    /// Parse built-in database `name` from its embedded text.
    fn parse_builtin(name: &str) -> Result<StrengthDb> {
        let text = builtin_text(name).ok_or_else(|| {
            Error::input(
                "strength database",
                "name",
                format!(
                    "unknown built-in database {name:?}; allowed: {}",
                    BUILTIN_NAMES.join(", ")
                ),
            )
        })?;
        StrengthDb::from_toml_str(text, &format!("builtin:{name}"))
    }

    /// Load a database file (at most `MAX_DATABASE_FILE_BYTES`, 16 MB). A directory is refused
    /// by name (not the operating system's bare "Is a directory").
    pub fn from_file(path: &std::path::Path) -> Result<StrengthDb> {
        if path.is_dir() {
            return Err(Error::input(
                path.display().to_string(),
                "strength database",
                "is a directory; expected a strength database TOML file",
            ));
        }
        let text =
            crate::error::read_text_limited(path, MAX_DATABASE_FILE_BYTES, "strength database")?;
        StrengthDb::from_toml_str(&text, &path.display().to_string())
    }

    /// Parse and validate a database from TOML text; `source_name` names it in errors.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<StrengthDb> {
        parse_db(text, source_name)
    }

    /// Build a database from its parts (validated as a file would be).
    pub fn from_entries(
        name: &str,
        description: &str,
        body_scaling: BodyScaling,
        entries: Vec<DirectionStrength>,
    ) -> Result<StrengthDb> {
        let db_text = write_toml(name, description, &body_scaling, entries.iter());
        StrengthDb::from_toml_str(&db_text, name)
    }

    /// The entry of `joint` in the model-positive (`positive = true`) or negative direction.
    pub fn entry(&self, joint: StrengthJoint, positive: bool) -> &DirectionStrength {
        &self.entries[joint.index()][usize::from(!positive)]
    }

    /// The entry of `joint` in anatomical `direction`, if the joint has it.
    pub fn entry_for(
        &self,
        joint: StrengthJoint,
        direction: Direction,
    ) -> Option<&DirectionStrength> {
        self.entries[joint.index()]
            .iter()
            .find(|e| e.direction == direction)
    }

    /// All 12 entries in joint order, positive direction first.
    pub fn entries(&self) -> impl Iterator<Item = &DirectionStrength> {
        self.entries.iter().flatten()
    }

    /// A copy with one entry replaced (same joint and direction).
    pub fn with_entry(&self, entry: DirectionStrength) -> Result<StrengthDb> {
        let mut entries: Vec<DirectionStrength> = self.entries().cloned().collect();
        for e in &mut entries {
            if e.joint == entry.joint && e.direction == entry.direction {
                *e = entry.clone();
            }
        }
        StrengthDb::from_entries(&self.name, &self.description, self.body_scaling, entries)
    }

    /// Limits at anatomical flexion angle (rad), anatomical flexion velocity (rad/s), for
    /// z-score z; both sides combined for bilateral joints; already body-size scaled for
    /// `body`. `upper` limits a model-positive torque (e.g. hip extension), `lower` a
    /// model-negative one. No allocation; exact derivatives for dual numbers.
    #[inline]
    pub fn limits<T: Real>(
        &self,
        joint: StrengthJoint,
        body: &BodySize,
        flexion_angle_rad: T,
        flexion_velocity_rad_s: T,
        z: T,
    ) -> TorqueLimits<T> {
        let scale = self.body_scaling.ratio(body);
        let m_g_h = body.mass_kg * GRAVITY_M_S2 * body.stature_m;
        let [pos, neg] = &self.entries[joint.index()];
        let (up, out_up) = pos.peak_torque(flexion_angle_rad, flexion_velocity_rad_s, scale, m_g_h);
        let (lo, out_lo) = neg.peak_torque(flexion_angle_rad, flexion_velocity_rad_s, scale, m_g_h);
        TorqueLimits {
            lower: -(lo * neg.percentile_factor(z)),
            upper: up * pos.percentile_factor(z),
            out_of_range: out_up || out_lo,
        }
    }

    /// [`Self::limits`] in f64 with the derivatives of both limits w.r.t. (flexion angle,
    /// flexion velocity, z), written out by hand for the solve's derivative path (the same
    /// values as on f64, the same derivatives as on dual numbers: tests in this module and
    /// tests/lifting.rs).
    #[inline]
    pub fn limits_with_gradient(
        &self,
        joint: StrengthJoint,
        body: &BodySize,
        flexion_angle_rad: f64,
        flexion_velocity_rad_s: f64,
        z: f64,
    ) -> TorqueLimitsWithGradient {
        let scale = self.body_scaling.ratio(body);
        let m_g_h = body.mass_kg * GRAVITY_M_S2 * body.stature_m;
        let [pos, neg] = &self.entries[joint.index()];
        let (up, dup, out_up) =
            pos.peak_torque_with_gradient(flexion_angle_rad, flexion_velocity_rad_s, scale, m_g_h);
        let (lo, dlo, out_lo) =
            neg.peak_torque_with_gradient(flexion_angle_rad, flexion_velocity_rad_s, scale, m_g_h);
        let (fu, dfu) = pos.percentile_factor_with_slope(z);
        let (fl, dfl) = neg.percentile_factor_with_slope(z);
        TorqueLimitsWithGradient {
            lower: -(lo * fl),
            upper: up * fu,
            d_lower: [-(dlo[0] * fl), -(dlo[1] * fl), -(lo * dfl)],
            d_upper: [dup[0] * fu, dup[1] * fu, up * dfu],
            out_of_range: out_up || out_lo,
        }
    }

    /// Limits at the 50th percentile (z = 0).
    #[inline]
    pub fn limits_median<T: Real>(
        &self,
        joint: StrengthJoint,
        body: &BodySize,
        flexion_angle_rad: T,
        flexion_velocity_rad_s: T,
    ) -> TorqueLimits<T> {
        self.limits(
            joint,
            body,
            flexion_angle_rad,
            flexion_velocity_rad_s,
            T::from(0.0),
        )
    }

    /// The reference body of the scaling, if any.
    pub fn reference_body(&self) -> Option<BodySize> {
        match self.body_scaling {
            BodyScaling::None => None,
            BodyScaling::MassStature { reference } => Some(reference),
        }
    }

    /// The database as TOML text in the file format (loadable with [`StrengthDb::from_toml_str`]).
    pub fn to_toml_string(&self) -> String {
        write_toml(
            &self.name,
            &self.description,
            &self.body_scaling,
            self.entries(),
        )
    }
}

// ---------------------------------------------------------------------------------------------
// Writing

fn toml_string(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

fn write_toml<'a>(
    name: &str,
    description: &str,
    scaling: &BodyScaling,
    entries: impl Iterator<Item = &'a DirectionStrength>,
) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# dynlift strength database (format in data/strength/README.md)."
    );
    let _ = writeln!(s, "format = {}", toml_string(FORMAT_TAG));
    let _ = writeln!(s, "name = {}", toml_string(name));
    let _ = writeln!(s, "description = {}", toml_string(description));
    let _ = writeln!(s);
    let _ = writeln!(s, "[body_scaling]");
    match scaling {
        BodyScaling::None => {
            let _ = writeln!(s, "method = \"none\"");
        }
        BodyScaling::MassStature { reference } => {
            let _ = writeln!(s, "method = \"mass-stature\"");
            let _ = writeln!(s, "reference_mass_kg = {:?}", reference.mass_kg);
            let _ = writeln!(s, "reference_stature_m = {:?}", reference.stature_m);
        }
    }
    for e in entries {
        let _ = writeln!(s);
        let _ = writeln!(s, "[[surface]]");
        let _ = writeln!(s, "joint = {}", toml_string(e.joint.name()));
        let _ = writeln!(s, "direction = {}", toml_string(e.direction.name()));
        let _ = writeln!(
            s,
            "model_sign = {}",
            toml_string(if e.model_sign > 0.0 { "+" } else { "-" })
        );
        let _ = writeln!(s, "kind = {}", toml_string(e.surface.kind_name()));
        let _ = writeln!(s, "cv = {:?}", e.cv);
        let _ = writeln!(s, "sides = {}", e.sides);
        let _ = writeln!(s, "angle_convention = \"flexion\"");
        let _ = writeln!(
            s,
            "velocity_convention = {}",
            toml_string(e.velocity_convention.name())
        );
        let _ = writeln!(
            s,
            "units = {{ angle = \"rad\", velocity = \"rad/s\", torque = \"N·m\" }}"
        );
        let _ = writeln!(
            s,
            "angle_range_rad = [{:?}, {:?}]",
            e.angle_range_rad[0], e.angle_range_rad[1]
        );
        let _ = writeln!(
            s,
            "velocity_range_rad_s = [{:?}, {:?}]",
            e.velocity_range_rad_s[0], e.velocity_range_rad_s[1]
        );
        let _ = writeln!(s, "source = {}", toml_string(&e.source));
        match &e.surface {
            Surface::Logistic { c } => {
                let _ = writeln!(s, "[surface.coefficients]");
                for (i, v) in c.iter().enumerate() {
                    let _ = writeln!(s, "c{} = {:?}", i + 1, v);
                }
            }
            Surface::Anderson2007 { c } => {
                let _ = writeln!(s, "[surface.coefficients]");
                for (i, v) in c.iter().enumerate() {
                    let _ = writeln!(s, "c{} = {:?}", i + 1, v);
                }
            }
            Surface::Constant { torque_nm } => {
                let _ = writeln!(s, "[surface.coefficients]");
                let _ = writeln!(s, "torque_nm = {torque_nm:?}");
            }
        }
    }
    s
}

// ---------------------------------------------------------------------------------------------
// Reading and validation

struct Ctx<'a> {
    source: &'a str,
    prefix: String,
}

impl Ctx<'_> {
    fn err(&self, field: &str, message: impl Into<String>) -> Error {
        let f = if self.prefix.is_empty() {
            field.to_string()
        } else {
            format!("{}.{}", self.prefix, field)
        };
        Error::input(self.source, f, message)
    }

    fn str<'t>(&self, t: &'t toml::Table, key: &str) -> Result<&'t str> {
        match t.get(key) {
            Some(toml::Value::String(s)) => Ok(s),
            Some(other) => Err(self.err(key, format!("expected a string, found {other}"))),
            None => Err(self.err(key, "missing (a string is required)")),
        }
    }

    fn opt_str<'t>(&self, t: &'t toml::Table, key: &str) -> Result<Option<&'t str>> {
        match t.get(key) {
            None => Ok(None),
            Some(_) => self.str(t, key).map(Some),
        }
    }

    fn num(&self, t: &toml::Table, key: &str) -> Result<f64> {
        let v = match t.get(key) {
            Some(toml::Value::Float(x)) => *x,
            Some(toml::Value::Integer(i)) => *i as f64,
            Some(other) => return Err(self.err(key, format!("expected a number, found {other}"))),
            None => return Err(self.err(key, "missing (a number is required)")),
        };
        if !v.is_finite() {
            return Err(self.err(key, format!("{v} is not a finite number")));
        }
        Ok(v)
    }

    fn range(&self, t: &toml::Table, key: &str, unit: &str) -> Result<[f64; 2]> {
        let arr = match t.get(key) {
            Some(toml::Value::Array(a)) => a,
            Some(other) => {
                return Err(self.err(key, format!("expected [min, max] in {unit}, found {other}")))
            }
            None => return Err(self.err(key, format!("missing (required: [min, max] in {unit})"))),
        };
        let nums: Vec<f64> = arr
            .iter()
            .filter_map(|v| match v {
                toml::Value::Float(x) => Some(*x),
                toml::Value::Integer(i) => Some(*i as f64),
                _ => None,
            })
            .collect();
        if nums.len() != 2 || arr.len() != 2 || nums.iter().any(|x| !x.is_finite()) {
            return Err(self.err(
                key,
                format!("expected two finite numbers [min, max] in {unit}"),
            ));
        }
        if nums[0] >= nums[1] {
            return Err(self.err(
                key,
                format!(
                    "min {} ≥ max {} {unit}: the range must have min < max",
                    nums[0], nums[1]
                ),
            ));
        }
        Ok([nums[0], nums[1]])
    }

    fn table<'t>(&self, t: &'t toml::Table, key: &str) -> Result<&'t toml::Table> {
        match t.get(key) {
            Some(toml::Value::Table(tab)) => Ok(tab),
            Some(other) => Err(self.err(key, format!("expected a table, found {other}"))),
            None => Err(self.err(key, "missing (a table is required)")),
        }
    }
}

fn check_keys(ctx: &Ctx, t: &toml::Table, allowed: &[&str]) -> Result<()> {
    for key in t.keys() {
        if !allowed.contains(&key.as_str()) {
            return Err(ctx.err(
                key,
                format!("unknown field; allowed here: {}", allowed.join(", ")),
            ));
        }
    }
    Ok(())
}

fn parse_db(text: &str, source: &str) -> Result<StrengthDb> {
    let root: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        Error::input(source, "TOML syntax", e.to_string().trim().to_string())
    })?;
    let ctx = Ctx {
        source,
        prefix: String::new(),
    };
    check_keys(
        &ctx,
        &root,
        &["format", "name", "description", "body_scaling", "surface"],
    )?;
    if let Some(tag) = ctx.opt_str(&root, "format")? {
        if tag != FORMAT_TAG {
            return Err(ctx.err(
                "format",
                format!("{tag:?} is not supported; expected {FORMAT_TAG:?}"),
            ));
        }
    }
    let name = ctx.str(&root, "name")?.to_string();
    let description = ctx.opt_str(&root, "description")?.unwrap_or("").to_string();

    let scaling_table = ctx.table(&root, "body_scaling")?;
    let sctx = Ctx {
        source,
        prefix: "body_scaling".into(),
    };
    check_keys(
        &sctx,
        scaling_table,
        &["method", "reference_mass_kg", "reference_stature_m"],
    )?;
    let body_scaling = match sctx.str(scaling_table, "method")? {
        "none" => BodyScaling::None,
        "mass-stature" => {
            let mass_kg = sctx.num(scaling_table, "reference_mass_kg")?;
            let stature_m = sctx.num(scaling_table, "reference_stature_m")?;
            if !(20.0..=250.0).contains(&mass_kg) {
                return Err(sctx.err(
                    "reference_mass_kg",
                    format!("{mass_kg} kg is outside 20–250 kg"),
                ));
            }
            if !(1.0..=2.5).contains(&stature_m) {
                return Err(sctx.err(
                    "reference_stature_m",
                    format!("{stature_m} m is outside 1.0–2.5 m"),
                ));
            }
            BodyScaling::MassStature {
                reference: BodySize { mass_kg, stature_m },
            }
        }
        other => {
            return Err(sctx.err(
                "method",
                format!("unknown scaling {other:?}; allowed: \"mass-stature\", \"none\""),
            ))
        }
    };

    let surfaces = match root.get("surface") {
        Some(toml::Value::Array(a)) => a,
        _ => {
            return Err(ctx.err(
                "surface",
                "missing: one [[surface]] table per joint and direction is required",
            ))
        }
    };
    let mut slots: [[Option<DirectionStrength>; 2]; 6] = Default::default();
    for (i, value) in surfaces.iter().enumerate() {
        let mut ectx = Ctx {
            source,
            prefix: format!("surface[{i}]"),
        };
        let t = match value {
            toml::Value::Table(t) => t,
            _ => return Err(ectx.err("", "expected a table")),
        };
        let entry = parse_entry(&mut ectx, t)?;
        let slot = &mut slots[entry.joint.index()][usize::from(entry.model_sign < 0.0)];
        if slot.is_some() {
            return Err(ectx.err(
                "direction",
                format!("{} {} appears twice", entry.joint, entry.direction),
            ));
        }
        *slot = Some(entry);
    }
    let mut missing = Vec::new();
    for joint in StrengthJoint::ALL {
        for (k, dir) in joint.directions().into_iter().enumerate() {
            if slots[joint.index()][k].is_none() {
                missing.push(format!("{joint} {dir}"));
            }
        }
    }
    if !missing.is_empty() {
        return Err(ctx.err(
            "surface",
            format!("missing entries: {}", missing.join(", ")),
        ));
    }
    let entries = slots.map(|pair| pair.map(|e| e.expect("checked above")));
    Ok(StrengthDb {
        name,
        description,
        source_name: source.to_string(),
        body_scaling,
        entries,
    })
}

/// Largest magnitude of a surface coefficient (N·m for torques, rad or rad/s otherwise): far
/// beyond what fits produce (a nearly linear bell reaches ~6e8 for its centre in the built-in
/// databases), and small enough that every evaluation stays finite.
pub const MAX_COEFFICIENT: f64 = 1e12;

/// Largest speed a velocity range may reach, rad/s.
pub const MAX_VELOCITY_RAD_S: f64 = 1000.0;

/// Reject surfaces whose value can overflow or has a pole inside the valid velocity range
/// (a corrupt or mistyped number would otherwise give an infinite strength: no constraint).
fn check_surface_bounded(ctx: &Ctx, surface: &Surface, velocity_range: [f64; 2]) -> Result<()> {
    let coefficients: &[f64] = match surface {
        Surface::Logistic { c } => c,
        Surface::Anderson2007 { c } => c,
        Surface::Constant { torque_nm } => std::slice::from_ref(torque_nm),
    };
    for (i, v) in coefficients.iter().enumerate() {
        if v.abs() > MAX_COEFFICIENT {
            let key = match surface {
                Surface::Constant { .. } => "torque_nm".to_string(),
                _ => format!("c{}", i + 1),
            };
            return Err(ctx.err(
                &key,
                format!("{v} is beyond ±{MAX_COEFFICIENT:e}, not a strength coefficient"),
            ));
        }
    }
    let w_max = velocity_range[0].abs().max(velocity_range[1].abs());
    if w_max > MAX_VELOCITY_RAD_S {
        return Err(ctx.err(
            "velocity_range_rad_s",
            format!("{w_max} rad/s is beyond the allowed ±{MAX_VELOCITY_RAD_S} rad/s"),
        ));
    }
    if let Surface::Anderson2007 { c } = surface {
        // f(ω) = (2·C4·C5 + |ω|·(C5 − 3·C4)) / (2·C4·C5 + |ω|·(2·C5 − 4·C4)): the denominator is
        // linear in |ω|, so it stays positive over the range iff it is positive at the fastest
        // speed; then f, monotone between its end values, is bounded by them.
        let a = 2.0 * c[3] * c[4];
        let den = a + w_max * (2.0 * c[4] - 4.0 * c[3]);
        let num = a + w_max * (c[4] - 3.0 * c[3]);
        let f_end = (num / den).abs().max(1.0) * (1.0 + c[5].abs() * w_max);
        let bounded = den > 1e-9 * a && f_end * c[0] <= MAX_COEFFICIENT;
        if !bounded {
            return Err(ctx.err(
                "c5",
                format!(
                    "with C4 = {} and C5 = {} rad/s the torque–velocity factor has a pole or \
                     explodes within the velocity range ±{w_max} rad/s",
                    c[3], c[4]
                ),
            ));
        }
    }
    Ok(())
}

fn parse_entry(ctx: &mut Ctx, t: &toml::Table) -> Result<DirectionStrength> {
    check_keys(
        ctx,
        t,
        &[
            "joint",
            "direction",
            "model_sign",
            "kind",
            "cv",
            "sides",
            "angle_convention",
            "velocity_convention",
            "units",
            "angle_range_rad",
            "velocity_range_rad_s",
            "source",
            "coefficients",
        ],
    )?;
    let joint_name = ctx.str(t, "joint")?;
    let joint = StrengthJoint::from_name(joint_name).ok_or_else(|| {
        ctx.err(
            "joint",
            format!(
                "unknown joint {joint_name:?}; allowed: spine, shoulder, elbow, hip, knee, ankle"
            ),
        )
    })?;
    let dir_name = ctx.str(t, "direction")?;
    let [d_pos, d_neg] = joint.directions();
    let direction = Direction::from_name(dir_name)
        .filter(|d| *d == d_pos || *d == d_neg)
        .ok_or_else(|| {
            ctx.err(
                "direction",
                format!(
                    "{dir_name:?} is not a direction of the {joint}; allowed: {d_pos}, {d_neg}"
                ),
            )
        })?;
    ctx.prefix = format!("{} ({joint} {direction})", ctx.prefix);
    let model_sign = joint.model_sign_of(direction).expect("checked above");
    if let Some(sign) = ctx.opt_str(t, "model_sign")? {
        let expected = if model_sign > 0.0 { "+" } else { "-" };
        if sign != expected {
            return Err(ctx.err(
                "model_sign",
                format!(
                    "{sign:?} contradicts the model: {joint} {direction} is model {expected} (model-positive {joint} torque is {d_pos})"
                ),
            ));
        }
    }
    let cv = ctx.num(t, "cv")?;
    if !(cv > 0.0 && cv < 1.0) {
        return Err(ctx.err(
            "cv",
            format!("{cv} is outside the allowed range 0 < CV < 1"),
        ));
    }
    let sides = ctx.num(t, "sides")?;
    let allowed_sides: &[f64] = if joint.is_bilateral() {
        &[1.0, 2.0]
    } else {
        &[1.0]
    };
    if !allowed_sides.contains(&sides) {
        return Err(ctx.err(
            "sides",
            format!(
                "{sides} not allowed; the {joint} takes {}",
                if joint.is_bilateral() {
                    "1 (one side, doubled for the model) or 2 (both sides)"
                } else {
                    "1 (the spine is single)"
                }
            ),
        ));
    }
    if let Some(conv) = ctx.opt_str(t, "angle_convention")? {
        if conv != "flexion" {
            return Err(ctx.err(
                "angle_convention",
                format!("{conv:?} is not supported; allowed: \"flexion\" (anatomical flexion angle, ankle dorsiflexion positive)"),
            ));
        }
    }
    let velocity_convention = match ctx.opt_str(t, "velocity_convention")?.unwrap_or("flexion") {
        "flexion" => VelocityConvention::Flexion,
        "shortening" => VelocityConvention::Shortening,
        other => {
            return Err(ctx.err(
                "velocity_convention",
                format!("unknown convention {other:?}; allowed: \"flexion\", \"shortening\""),
            ))
        }
    };
    if let Some(toml::Value::Table(units)) = t.get("units") {
        let uctx = Ctx {
            source: ctx.source,
            prefix: format!("{}.units", ctx.prefix),
        };
        check_keys(&uctx, units, &["angle", "velocity", "torque"])?;
        let allowed: [(&str, &[&str]); 3] = [
            ("angle", &["rad"]),
            ("velocity", &["rad/s"]),
            ("torque", &["N·m", "N m", "Nm", "N*m"]),
        ];
        for (key, ok) in allowed {
            if let Some(u) = uctx.opt_str(units, key)? {
                if !ok.contains(&u) {
                    return Err(uctx.err(key, format!("{u:?} is not supported; use {:?}", ok[0])));
                }
            }
        }
    } else if t.get("units").is_some() {
        return Err(ctx.err("units", "expected a table { angle, velocity, torque }"));
    }
    let angle_range_rad = ctx.range(t, "angle_range_rad", "rad")?;
    let velocity_range_rad_s = ctx.range(t, "velocity_range_rad_s", "rad/s")?;
    let source = ctx.opt_str(t, "source")?.unwrap_or("").to_string();
    let kind = ctx.str(t, "kind")?;
    let coeffs = ctx.table(t, "coefficients")?;
    let cctx = Ctx {
        source: ctx.source,
        prefix: format!("{}.coefficients", ctx.prefix),
    };
    let surface = match kind {
        "logistic" => {
            const KEYS: [&str; 8] = ["c1", "c2", "c3", "c4", "c5", "c6", "c7", "c8"];
            check_keys(&cctx, coeffs, &KEYS)?;
            let mut c = [0.0; 8];
            for (i, k) in KEYS.iter().enumerate() {
                c[i] = cctx.num(coeffs, k)?;
            }
            for k in [3, 6] {
                if c[k] == 0.0 {
                    return Err(cctx.err(KEYS[k], "a logistic width must not be 0"));
                }
            }
            Surface::Logistic { c }
        }
        "anderson2007" => {
            const KEYS: [&str; 6] = ["c1", "c2", "c3", "c4", "c5", "c6"];
            check_keys(&cctx, coeffs, &KEYS)?;
            let mut c = [0.0; 6];
            for (i, k) in KEYS.iter().enumerate() {
                c[i] = cctx.num(coeffs, k)?;
            }
            if c[0] <= 0.0 {
                return Err(cctx.err("c1", format!("{} must be > 0 (peak torque / m·g·h)", c[0])));
            }
            if c[3] <= 0.0 || c[4] <= 0.0 {
                return Err(cctx.err(
                    "c4",
                    "C4 and C5 (velocities at 75 % and 50 % of isometric torque) must be > 0",
                ));
            }
            Surface::Anderson2007 { c }
        }
        "constant" => {
            check_keys(&cctx, coeffs, &["torque_nm"])?;
            let torque_nm = cctx.num(coeffs, "torque_nm")?;
            if torque_nm < 0.0 {
                return Err(cctx.err(
                    "torque_nm",
                    format!("{torque_nm} N·m must be ≥ 0 (a magnitude)"),
                ));
            }
            Surface::Constant { torque_nm }
        }
        other => {
            return Err(ctx.err(
                "kind",
                format!(
                    "unknown surface kind {other:?}; allowed: logistic, anderson2007, constant"
                ),
            ))
        }
    };
    check_surface_bounded(&cctx, &surface, velocity_range_rad_s)?;
    Ok(DirectionStrength {
        joint,
        direction,
        model_sign,
        surface,
        cv,
        sides: sides as u32,
        velocity_convention,
        angle_range_rad,
        velocity_range_rad_s,
        source,
    })
}

#[cfg(test)]
// The checks index the hand-derived, dual and finite-difference arrays by one index.
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use crate::dynamics::dual::Fwd;
    use crate::strength::Surface;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Built-in databases come from a per-process cache after their first parse: every one,
    /// asked for again from several threads, equals a fresh parse of its text; an unknown name
    /// is still an error, every time.
    #[test]
    fn built_in_databases_served_again_equal_a_fresh_parse() {
        std::thread::scope(|scope| {
            for _ in 0..3 {
                scope.spawn(|| {
                    for name in BUILTIN_NAMES {
                        let fresh = StrengthDb::parse_builtin(name).expect("parses");
                        assert_eq!(
                            StrengthDb::builtin(name).expect("built in"),
                            fresh,
                            "{name}"
                        );
                        assert_eq!(
                            StrengthDb::builtin(name).expect("built in"),
                            fresh,
                            "{name}"
                        );
                    }
                });
            }
        });
        for _ in 0..2 {
            assert!(StrengthDb::builtin("no-such-database").is_err());
        }
    }

    type D3 = Fwd<3>;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
    }

    /// The hand-derived limits and derivatives against the generic code on three-direction
    /// duals (values to rounding, derivatives to 1e-12) and against central differences, for
    /// every built-in database (logistic, Anderson and constant surfaces), every joint, at
    /// angles and velocities inside and outside the valid ranges (clamped), concentric and
    /// eccentric, and z-scores down to where the percentile factor floors at 0.
    #[test]
    fn hand_derived_limits_match_duals_and_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let body = BodySize {
            mass_kg: 70.0,
            stature_m: 1.70,
        };
        let (mut clamped, mut floored, mut fd_checked) = (0, 0, 0);
        for name in BUILTIN_NAMES {
            let db = StrengthDb::builtin(name).unwrap();
            for joint in StrengthJoint::ALL {
                let [pos, neg] = &db.entries[joint.index()];
                let lo_q = pos.angle_range_rad[0].min(neg.angle_range_rad[0]) - 0.3;
                let hi_q = pos.angle_range_rad[1].max(neg.angle_range_rad[1]) + 0.3;
                for case in 0..80 {
                    let q = rng.random_range(lo_q..hi_q);
                    let w = rng.random_range(-9.0..9.0) * if case % 3 == 0 { 0.1 } else { 1.0 };
                    let z = rng.random_range(-12.0..3.0);
                    let hand = db.limits_with_gradient(joint, &body, q, w, z);
                    let dual = db.limits(
                        joint,
                        &body,
                        D3::variable(q, 0),
                        D3::variable(w, 1),
                        D3::variable(z, 2),
                    );
                    let what = format!("{name} {joint:?} q {q} w {w} z {z}");
                    assert!(
                        close(hand.lower, dual.lower.re, 1e-12),
                        "{what}: {} vs {}",
                        hand.lower,
                        dual.lower.re
                    );
                    assert!(close(hand.upper, dual.upper.re, 1e-12), "{what}");
                    assert_eq!(hand.out_of_range, dual.out_of_range, "{what}");
                    let plain = db.limits(joint, &body, q, w, z);
                    assert_eq!(
                        (hand.lower, hand.upper),
                        (plain.lower, plain.upper),
                        "{what}"
                    );
                    for i in 0..3 {
                        assert!(
                            close(hand.d_lower[i], dual.lower.eps[i], 1e-12),
                            "{what}: d_lower[{i}] {} vs {}",
                            hand.d_lower[i],
                            dual.lower.eps[i]
                        );
                        assert!(
                            close(hand.d_upper[i], dual.upper.eps[i], 1e-12),
                            "{what}: d_upper[{i}] {} vs {}",
                            hand.d_upper[i],
                            dual.upper.eps[i]
                        );
                    }
                    clamped += usize::from(hand.out_of_range);
                    floored += usize::from(hand.upper == 0.0 || hand.lower == 0.0);
                    // Central differences away from the kinks (range ends, ω = 0, the floors).
                    let h = 1e-6;
                    let at = |v: [f64; 3]| db.limits(joint, &body, v[0], v[1], v[2]);
                    let inside = |e: &DirectionStrength| {
                        let wq = e.surface_velocity(w);
                        let r = (e.angle_range_rad, e.velocity_range_rad_s);
                        (q - r.0[0]).min(r.0[1] - q) > 1e-3 && (wq - r.1[0]).min(r.1[1] - wq) > 1e-3
                    };
                    let smooth = inside(pos)
                        && inside(neg)
                        && w.abs() > 1e-3
                        && (z * pos.cv + 1.0) > 1e-3
                        && (z * neg.cv + 1.0) > 1e-3
                        && hand.upper > 1e-3
                        && hand.lower < -1e-3;
                    if smooth {
                        fd_checked += 1;
                        for i in 0..3 {
                            let (mut a, mut b) = ([q, w, z], [q, w, z]);
                            a[i] += h;
                            b[i] -= h;
                            let (la, lb) = (at(a), at(b));
                            let fd_lo = (la.lower - lb.lower) / (2.0 * h);
                            let fd_hi = (la.upper - lb.upper) / (2.0 * h);
                            assert!(close(hand.d_lower[i], fd_lo, 1e-5), "{what}: fd lower {i}");
                            assert!(close(hand.d_upper[i], fd_hi, 1e-5), "{what}: fd upper {i}");
                        }
                    }
                }
            }
        }
        assert!(
            clamped > 100 && floored > 20 && fd_checked > 1000,
            "clamped {clamped} floored {floored} fd {fd_checked}"
        );
    }

    /// The surfaces' own derivative forms against duals, including a logistic surface that
    /// goes negative (floored at 0) and Anderson's eccentric branch.
    #[test]
    fn hand_derived_surface_slopes_match_duals() {
        let surfaces = [
            Surface::Logistic {
                c: [-40.0, 120.0, 0.3, 0.5, 30.0, 1.0, 2.0, 15.0],
            },
            Surface::Anderson2007 {
                c: [0.15, 0.9, 0.4, 2.0, 5.0, 0.2],
            },
            Surface::Constant { torque_nm: 80.0 },
        ];
        let (mut neg, mut pos) = (0, 0);
        for s in &surfaces {
            for i in 0..400 {
                let q = -2.0 + 4.0 * ((i as f64) * 0.37).sin().abs();
                let w = 6.0 * ((i as f64) * 1.3).cos();
                let (v, d) = s.peak_torque_with_gradient(q, w, 1.1, 1200.0);
                let dual =
                    s.peak_torque(Fwd::<2>::variable(q, 0), Fwd::variable(w, 1), 1.1, 1200.0);
                assert!(close(v, dual.re, 1e-14), "{s:?} {q} {w}");
                for k in 0..2 {
                    assert!(close(d[k], dual.eps[k], 1e-12), "{s:?} {q} {w}: {k}");
                }
                neg += usize::from(v == 0.0);
                pos += usize::from(v > 0.0 && w < 0.0);
            }
        }
        assert!(neg > 10 && pos > 10, "floored {neg}, eccentric {pos}");
    }
}
