//! The population databases (one per sex × age group) and the `male-paper-sources` database,
//! built from the default's sources, Anderson et al. (2007) Table 3's other rows and the
//! published sex and age ratios below. Every number is named here and in
//! `data/strength/README.md`; what is carried over from another group says why.

use super::{
    anderson_row, fitted_entry_at, worst_relative_error, BuiltDatabase, FitReport, SourceSurface,
    REFERENCE_BODY,
};
use crate::strength::db::{BodyScaling, DirectionStrength, StrengthDb};
use crate::strength::population::{AgeGroup, Population, PopulationSex};
use crate::strength::surface::Surface;
use crate::strength::{BodySize, Direction, StrengthJoint};
use crate::Result;
use rayon::prelude::*;

/// Reference body of the female databases: 62 kg, 1.63 m (m·h = 101 kg·m, 0.770 × the male
/// reference body's). An assumption: the body sizes of the women and men behind the published
/// female/male ratios (Stockdale 2011, Bohannon 1997) are not in reach; this is a typical adult
/// woman beside the male reference body's typical man. Anderson's rows are normalised by m·g·h,
/// so for hip, knee and ankle the choice changes nothing.
pub const FEMALE_REFERENCE_BODY: BodySize = BodySize {
    mass_kg: 62.0,
    stature_m: 1.63,
};

/// A CV below this is taken as an artefact of a small group, not a population's spread:
/// reference values of isometric strength have CVs of 20–30 % (Benfica et al. 2018, Braz J Phys
/// Ther 22:355, meta-analysis of 46 studies). Such a row's CV is replaced by the mean CV of the
/// same sex, joint and direction in the other two age groups.
pub const MIN_PLAUSIBLE_CV: f64 = 0.10;

/// Worst error a shipped logistic fit may have, relative to its source's peak (the bound
/// `tests/strength.rs` holds the default's fits to). A population's entry whose fit is worse is
/// stored in Anderson's own form instead.
pub const MAX_FIT_ERROR: f64 = 0.10;

/// Stockdale (2011, PhD thesis, University of Iowa; abstract): maximum peak torques, mean (SD),
/// N·m, 15 men and 21 women: (male mean, male SD, female mean, female SD).
pub const STOCKDALE_TRUNK_EXTENSION: [f64; 4] = [328.5, 52.0, 197.5, 58.0];
/// Stockdale (2011): trunk flexion, as [`STOCKDALE_TRUNK_EXTENSION`].
pub const STOCKDALE_TRUNK_FLEXION: [f64; 4] = [182.0, 40.3, 111.8, 32.0];
/// Stockdale (2011): hip extension (one leg), as [`STOCKDALE_TRUNK_EXTENSION`].
pub const STOCKDALE_HIP_EXTENSION: [f64; 4] = [181.0, 71.0, 130.0, 52.0];
/// Stockdale (2011): hip flexion (one leg), as [`STOCKDALE_TRUNK_EXTENSION`].
pub const STOCKDALE_HIP_FLEXION: [f64; 4] = [183.0, 57.0, 106.0, 38.0];

/// Bohannon (1997, Arch Phys Med Rehabil 78:26, hand-held dynamometry, 106 men and 125 women),
/// dominant elbow flexion force, mean (SD), N: (men 20–29, men 70–79, women 20–29, women 70–79)
/// means, then the same SDs (the values as quoted from the paper's tables by a secondary source;
/// the paper itself was not in reach).
pub const BOHANNON_ELBOW_FLEXION_N: [[f64; 4]; 2] =
    [[285.0, 237.0, 155.0, 130.0], [38.0, 40.0, 21.0, 27.0]];

/// Laubach (1976, Aviat Space Environ Med 47:534, review of 9 studies): women's upper-extremity
/// strength averaged 55.8 % of men's (range 35–79 %).
pub const LAUBACH_UPPER_EXTREMITY_FEMALE_RATIO: f64 = 0.558;

/// Representative age of each group for interpolating Bohannon's decades, years: 25 for 18–25
/// (his 20–29 decade), 60 for 55–65 (midway, linear in age between his 20–29 and 70–79
/// decades: an assumption), 75 for over 65 (his 70–79 decade).
pub const GROUP_AGE_YEARS: [f64; 3] = [25.0, 60.0, 75.0];

fn sex_column(sex: PopulationSex) -> &'static str {
    match sex {
        PopulationSex::Female => "F",
        PopulationSex::Male => "M",
    }
}

/// Anderson's (joint, direction) names of the hip, knee and ankle directions.
pub fn anderson_names(
    joint: StrengthJoint,
    direction: Direction,
) -> Option<(&'static str, &'static str)> {
    let j = match joint {
        StrengthJoint::Hip => "hip",
        StrengthJoint::Knee => "knee",
        StrengthJoint::Ankle => "ankle",
        _ => return None,
    };
    let d = match direction {
        Direction::Extension | Direction::Plantarflexion => "ext",
        Direction::Flexion | Direction::Dorsiflexion => "flex",
    };
    Some((j, d))
}

/// The CV used for an Anderson row: SD(C1)/mean(C1), or, below [`MIN_PLAUSIBLE_CV`], the mean
/// raw CV of the same sex, joint and direction in the other two age groups. Returns (CV used,
/// raw CV, true if replaced).
pub fn anderson_cv(
    joint: &str,
    dir: &str,
    sex: PopulationSex,
    age: AgeGroup,
) -> Result<(f64, f64, bool)> {
    let (_, raw) = anderson_row(joint, dir, sex_column(sex), age.anderson_column())?;
    if raw >= MIN_PLAUSIBLE_CV {
        return Ok((raw, raw, false));
    }
    let mut sum = 0.0;
    for other in AgeGroup::ALL.into_iter().filter(|g| *g != age) {
        sum += anderson_row(joint, dir, sex_column(sex), other.anderson_column())?.1;
    }
    Ok((sum / 2.0, raw, true))
}

/// Age factor of the trunk, relative to the same sex's 18–25 group: the mean, over Anderson's
/// six hip, knee and ankle directions, of C1(group)/C1(18–25) of the same sex. Carried over
/// because no trunk strength by age with numbers is in reach: the trunk muscles are taken to age
/// like the lower-limb muscles of the same people.
pub fn trunk_age_factor(sex: PopulationSex, age: AgeGroup) -> Result<f64> {
    let mut sum = 0.0;
    for j in ["hip", "knee", "ankle"] {
        for d in ["ext", "flex"] {
            let (old, _) = anderson_row(j, d, sex_column(sex), age.anderson_column())?;
            let (young, _) = anderson_row(j, d, sex_column(sex), "18-25")?;
            sum += old[0] / young[0];
        }
    }
    Ok(sum / 6.0)
}

/// Age factor of the arms (shoulder and elbow), relative to the same sex's 20–29 decade:
/// Bohannon's elbow flexion, linear in age between his 20–29 and 70–79 decades at
/// [`GROUP_AGE_YEARS`]. The shoulder is given the elbow's factor (carried over: no shoulder
/// strength by age with numbers is in reach).
pub fn arm_age_factor(sex: PopulationSex, age: AgeGroup) -> f64 {
    let m = BOHANNON_ELBOW_FLEXION_N[0];
    let (young, old) = match sex {
        PopulationSex::Male => (m[0], m[1]),
        PopulationSex::Female => (m[2], m[3]),
    };
    let years = GROUP_AGE_YEARS[AgeGroup::ALL.iter().position(|g| *g == age).unwrap_or(0)];
    let t = (years - GROUP_AGE_YEARS[0]) / (GROUP_AGE_YEARS[2] - GROUP_AGE_YEARS[0]);
    1.0 - (1.0 - old / young) * t
}

/// Women's strength as a fraction of men's for the joints not in Anderson's table (absolute
/// torques, each sex's typical body): trunk extension and flexion from Stockdale (2011), the
/// elbow from Bohannon (1997)'s elbow flexion at 20–29 (extension given the same ratio), the
/// shoulder from Laubach (1976)'s upper-extremity average. With the female reference body this
/// is the torque of a [`FEMALE_REFERENCE_BODY`] woman relative to a [`REFERENCE_BODY`] man.
pub fn female_ratio(joint: StrengthJoint, direction: Direction) -> (f64, String) {
    match (joint, direction) {
        (StrengthJoint::Spine, Direction::Extension) => {
            let s = STOCKDALE_TRUNK_EXTENSION;
            (
                s[2] / s[0],
                format!(
                    "Stockdale (2011) trunk extension, women {} / men {} N·m",
                    s[2], s[0]
                ),
            )
        }
        (StrengthJoint::Spine, _) => {
            let s = STOCKDALE_TRUNK_FLEXION;
            (
                s[2] / s[0],
                format!(
                    "Stockdale (2011) trunk flexion, women {} / men {} N·m",
                    s[2], s[0]
                ),
            )
        }
        (StrengthJoint::Elbow, _) => {
            let b = BOHANNON_ELBOW_FLEXION_N[0];
            (
                b[2] / b[0],
                format!(
                    "Bohannon (1997) dominant elbow flexion at 20–29 years, women {} / men {} N{}",
                    b[2],
                    b[0],
                    if direction == Direction::Extension {
                        " (elbow flexion's ratio, assumed for extension)"
                    } else {
                        ""
                    }
                ),
            )
        }
        _ => (
            LAUBACH_UPPER_EXTREMITY_FEMALE_RATIO,
            "Laubach (1976): women's upper-extremity strength 55.8 % of men's (mean of 9 studies)"
                .to_string(),
        ),
    }
}

/// CV of a population's spine, shoulder or elbow direction: women's trunk from Stockdale
/// (2011) (SD/mean); women's arms and every man's as the default (arms 0.277: Bohannon's
/// elbow-flexion SD/mean is the same for both sexes at 20–29, 0.135 and 0.133, so the men's CV
/// carries over to women). Older groups carry over their sex's 18–25 CV (no spread by age in
/// reach; Bohannon's elbow-flexion SD/mean grows with age, so the older groups' arm CVs may be
/// too small).
fn upper_cv(
    sex: PopulationSex,
    joint: StrengthJoint,
    direction: Direction,
    default_cv: f64,
) -> (f64, String) {
    match (sex, joint) {
        (PopulationSex::Female, StrengthJoint::Spine) => {
            let s = if direction == Direction::Extension {
                STOCKDALE_TRUNK_EXTENSION
            } else {
                STOCKDALE_TRUNK_FLEXION
            };
            (
                s[3] / s[2],
                format!(
                    "CV {:.3} = SD/mean of Stockdale (2011)'s women ({} / {} N·m)",
                    s[3] / s[2],
                    s[3],
                    s[2]
                ),
            )
        }
        _ => (
            default_cv,
            format!("CV {default_cv:.3} carried over from default-male"),
        ),
    }
}

/// A copy of `e` with its torque multiplied by `k` (exact for every surface kind: the logistic
/// surface is linear in c1, c2, c5, c8), a new CV and provenance.
pub fn scaled_entry(e: &DirectionStrength, k: f64, cv: f64, source: String) -> DirectionStrength {
    let surface = match &e.surface {
        Surface::Logistic { c } => {
            let mut c = *c;
            for i in [0, 1, 4, 7] {
                c[i] *= k;
            }
            Surface::Logistic { c }
        }
        Surface::Anderson2007 { c } => {
            let mut c = *c;
            c[0] *= k;
            Surface::Anderson2007 { c }
        }
        Surface::Constant { torque_nm } => Surface::Constant {
            torque_nm: torque_nm * k,
        },
    };
    DirectionStrength {
        surface,
        cv,
        source,
        ..e.clone()
    }
}

/// Isometric maximum of a source surface over its valid angle range for [`REFERENCE_BODY`],
/// one side, N·m.
pub fn isometric_maximum(src: &SourceSurface) -> f64 {
    let n = 401;
    (0..n)
        .map(|i| {
            let q = src.angle_range_rad[0]
                + (src.angle_range_rad[1] - src.angle_range_rad[0]) * i as f64 / (n - 1) as f64;
            src.peak_torque(q, 0.0, &REFERENCE_BODY)
        })
        .fold(0.0, f64::max)
}

/// The reference body of a population's database.
pub fn reference_body(sex: PopulationSex) -> BodySize {
    match sex {
        PopulationSex::Female => FEMALE_REFERENCE_BODY,
        PopulationSex::Male => REFERENCE_BODY,
    }
}

/// The source surface of an Anderson row for a population (its C1…C6 and CV rule).
pub fn population_anderson_source(
    base: &SourceSurface,
    population: Population,
) -> Result<Option<SourceSurface>> {
    let Some((j, d)) = anderson_names(base.joint, base.direction) else {
        return Ok(None);
    };
    let (c, _) = anderson_row(
        j,
        d,
        sex_column(population.sex),
        population.age.anderson_column(),
    )?;
    let (cv, raw, replaced) = anderson_cv(j, d, population.sex, population.age)?;
    let m_g_h_ref = REFERENCE_BODY.mass_kg * crate::GRAVITY_M_S2 * REFERENCE_BODY.stature_m;
    let cv_text = if replaced {
        format!(
            "CV {cv:.3}: the row's SD(C1)/mean(C1) = {raw:.3} is below {MIN_PLAUSIBLE_CV} (implausible for a population; reference strength CVs are 20–30 %, Benfica et al. 2018), so the mean of the same sex's other two age groups is used"
        )
    } else {
        format!("CV = SD(C1)/mean(C1) = {cv:.3}")
    };
    Ok(Some(SourceSurface {
        amplitude_nm: c[0] * m_g_h_ref,
        angle_shape: super::AngleShape::Cosine { c2: c[1], c3: c[2] },
        velocity_c4_c5_c6: [c[3], c[4], c[5]],
        anderson_c: Some(c),
        cv,
        provenance: format!(
            "Anderson, Madigan & Nussbaum (2007) J Biomech 40:3105 Table 3, {j} {d}, {} {}: C1..C6 = {c:?}; {cv_text}; one side; valid ranges as default-male",
            if population.sex == PopulationSex::Female { "females" } else { "males" },
            population.age.anderson_column()
        ),
        ..base.clone()
    }))
}

/// One population's database (not men 18–25, which is `default-male`): hip, knee and ankle
/// fitted to the population's Anderson rows at its reference body; spine, shoulder and elbow
/// the default's surfaces times the sex ratio and the age factor.
pub fn population_database(
    population: Population,
    base_sources: &[SourceSurface],
    default_db: &StrengthDb,
) -> Result<BuiltDatabase> {
    let body = reference_body(population.sex);
    let sources: Vec<Option<SourceSurface>> = base_sources
        .iter()
        .map(|b| population_anderson_source(b, population))
        .collect::<Result<_>>()?;
    let fitted: Vec<Option<(DirectionStrength, crate::strength::LogisticFit)>> = sources
        .par_iter()
        .map(|s| s.as_ref().map(|s| fitted_entry_at(s, &body)).transpose())
        .collect::<Result<_>>()?;
    let mut entries = Vec::new();
    let mut fits = Vec::new();
    for (base, (src, fit)) in base_sources.iter().zip(sources.iter().zip(fitted)) {
        match (src, fit) {
            (Some(src), Some((entry, fit))) => {
                entries.push(entry);
                fits.push((src.clone(), fit));
            }
            _ => {
                let e = default_db
                    .entry_for(base.joint, base.direction)
                    .expect("every direction exists");
                let (sex_k, sex_text) = match population.sex {
                    PopulationSex::Female => {
                        let (k, t) = female_ratio(base.joint, base.direction);
                        (k, format!(" × {k:.3} for women ({t}; a {} kg, {} m woman against the {} kg, {} m man of default-male)", body.mass_kg, body.stature_m, REFERENCE_BODY.mass_kg, REFERENCE_BODY.stature_m))
                    }
                    PopulationSex::Male => (1.0, String::new()),
                };
                let (age_k, age_text) = match (population.age, base.joint) {
                    (AgeGroup::Young, _) => (1.0, String::new()),
                    (_, StrengthJoint::Spine) => {
                        let k = trunk_age_factor(population.sex, population.age)?;
                        (k, format!(" × {k:.3} for age {} (the mean C1 ratio of Anderson's six hip/knee/ankle rows, same sex, to 18–25; carried over: no trunk strength by age with numbers in reach)", population.age.label()))
                    }
                    (_, joint) => {
                        let k = arm_age_factor(population.sex, population.age);
                        (k, format!(" × {k:.3} for age {} (Bohannon 1997 dominant elbow flexion, same sex, 70–79 against 20–29 years, linear in age at {} years{})", population.age.label(), GROUP_AGE_YEARS[AgeGroup::ALL.iter().position(|g| *g == population.age).unwrap_or(0)], if joint == StrengthJoint::Shoulder { "; carried over to the shoulder: no shoulder strength by age in reach" } else { "" }))
                    }
                };
                let (cv, cv_text) = upper_cv(population.sex, base.joint, base.direction, e.cv);
                let k = sex_k * age_k;
                entries.push(scaled_entry(
                    e,
                    k,
                    cv,
                    format!(
                        "default-male's {} {} surface{}{}; {cv_text}; velocity shape as default-male (carried over). default-male: {}",
                        base.joint, base.direction, sex_text, age_text, e.source
                    ),
                ));
            }
        }
    }
    let name = population.database_name();
    let description = format!(
        "Dynamic joint strength of {} ({}), both sides combined for bilateral joints; hip, knee, ankle fitted to Anderson et al. (2007)'s {} {} rows; spine, shoulder, elbow default-male's surfaces scaled by published sex and age ratios; reference body {} kg, {} m. See data/strength/README.md.",
        population.label(),
        if population.sex == PopulationSex::Female { "women" } else { "men" },
        if population.sex == PopulationSex::Female { "female" } else { "male" },
        population.age.anderson_column(),
        body.mass_kg,
        body.stature_m
    );
    let scaling = BodyScaling::MassStature { reference: body };
    let mut db = StrengthDb::from_entries(&name, &description, scaling, entries)?;
    // A fit worse than the bound the default's fits are held to is replaced by Anderson's own
    // form (no fit error; its velocity factor has a kink at ω = 0 that the logistic rounds off).
    let mut reports = Vec::new();
    for (src, fit) in fits {
        let err = worst_relative_error(&db, &src);
        if err > MAX_FIT_ERROR {
            let e = db
                .entry_for(src.joint, src.direction)
                .expect("every direction exists");
            let c = src.anderson_c.expect("fitted entries are Anderson rows");
            db = db.with_entry(DirectionStrength {
                surface: Surface::Anderson2007 { c },
                source: format!(
                    "Anderson's own form (kind anderson2007, no fit): the SPEC §4 logistic fit's worst error was {:.1} % of peak, above the {:.0} % bound of the shipped fits. {}",
                    100.0 * err,
                    100.0 * MAX_FIT_ERROR,
                    src.provenance
                ),
                ..e.clone()
            })?;
        }
        reports.push(FitReport {
            joint: src.joint,
            direction: src.direction,
            worst_relative_error: err,
            fit,
        });
    }
    let fits = reports;
    Ok(BuiltDatabase {
        file_name: format!("{name}.toml"),
        db,
        fits,
    })
}

/// `male-paper-sources`: default-male with the trunk and hip magnitudes and spreads of the 2019
/// paper's own source, Stockdale (2011): each surface scaled so that its isometric maximum over
/// the valid angle range is Stockdale's male maximum peak torque (for the reference body, whose
/// size against Stockdale's men is not in reach), CV = Stockdale's SD/mean. Angle and velocity
/// shapes stay the default's (the paper's logistic coefficients are not in reach); knee, ankle,
/// shoulder and elbow stay the default's (Frey-Law 2012, Looft 2014, Hussain & Frey-Law 2016
/// give no numbers in reach).
pub fn paper_sources_database(
    base_sources: &[SourceSurface],
    default_db: &StrengthDb,
) -> Result<BuiltDatabase> {
    let mut db = default_db.clone();
    for (joint, direction, s, what) in [
        (
            StrengthJoint::Spine,
            Direction::Extension,
            STOCKDALE_TRUNK_EXTENSION,
            "trunk extension",
        ),
        (
            StrengthJoint::Spine,
            Direction::Flexion,
            STOCKDALE_TRUNK_FLEXION,
            "trunk flexion",
        ),
        (
            StrengthJoint::Hip,
            Direction::Extension,
            STOCKDALE_HIP_EXTENSION,
            "hip extension (one leg)",
        ),
        (
            StrengthJoint::Hip,
            Direction::Flexion,
            STOCKDALE_HIP_FLEXION,
            "hip flexion (one leg)",
        ),
    ] {
        let src = base_sources
            .iter()
            .find(|b| b.joint == joint && b.direction == direction)
            .expect("every direction exists");
        let e = default_db
            .entry_for(joint, direction)
            .expect("every direction exists");
        let max = isometric_maximum(src);
        let k = s[0] / max;
        let cv = s[1] / s[0];
        db = db.with_entry(scaled_entry(
            e,
            k,
            cv,
            format!(
                "Stockdale (2011, PhD thesis, Univ. of Iowa) male {what}: maximum peak torque {} N·m (SD {}), 15 men; default-male's surface × {k:.4} so that its isometric maximum over the valid angle range ({max:.1} N·m for the reference body) becomes {} N·m; CV = {} / {} = {cv:.3}; angle and velocity shape as default-male. default-male: {}",
                s[0], s[1], s[0], s[1], s[0], e.source
            ),
        ))?;
    }
    let db = StrengthDb::from_entries(
        "male-paper-sources",
        "As default-male, but trunk and hip extension and flexion take the magnitudes and spreads of the 2019 paper's own source (Stockdale 2011: maximum peak torques of 15 men); every other entry as default-male. See data/strength/README.md.",
        db.body_scaling,
        db.entries().cloned().collect(),
    )?;
    Ok(BuiltDatabase {
        file_name: "male-paper-sources.toml".into(),
        db,
        fits: Vec::new(),
    })
}

/// Every population database except men 18–25 (`default-male`), in [`Population::ALL`] order.
pub fn population_databases(
    base_sources: &[SourceSurface],
    default_db: &StrengthDb,
) -> Result<Vec<BuiltDatabase>> {
    Population::ALL
        .into_iter()
        .filter(|p| p.database_name() != "default-male")
        .map(|p| population_database(p, base_sources, default_db))
        .collect()
}
