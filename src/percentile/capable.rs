//! Percent capable by population, as 3DSSPP reports it: the share of each population (sex × age
//! group, each its own strength database) strong enough for a lift, side by side, with each
//! joint's own share; the combined share of a workforce mix; and the heaviest box a given share
//! of a population can lift.
//!
//! A population's share is 100·(1 − Φ(z*)) with z* the task's required z-score against that
//! population's database (SPEC §6); a joint's own share uses the z the lift needs when only that
//! joint's strength limits it (the others unlimited), so it is never below the whole body's.

use super::{
    find_percentile, max_weight, MaxWeightResult, MaxWeightSettings, SearchSettings, SearchStatus,
};
use crate::error::{check_range, Error, Result};
use crate::lifting::formulation::Z_BOUNDS;
use crate::lifting::{PredictOptions, Task};
use crate::strength::{percentile_from_z, z_from_percentile, AgeGroup, Population, PopulationUsed};
use rayon::prelude::*;
use serde::Serialize;

/// One joint's own share of a population.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JointShare {
    /// Joint name ("hip", …).
    pub joint: String,
    /// The z the lift needs when only this joint's strength is limited, if found.
    pub z: Option<f64>,
    /// 100·(1 − Φ(z)), %; `None` if the search found no z.
    pub capable_percent: Option<f64>,
}

/// The share of one population able to do a lift.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PopulationShare {
    /// The population.
    pub population: Population,
    /// Its database and label.
    pub used: PopulationUsed,
    /// Outcome of the percentile search against this population.
    pub status: SearchStatus,
    /// z* against this population.
    pub z: Option<f64>,
    /// Share able to do the lift, % (0–100): 100·(1 − Φ(z*)); 0 when no strength up to the
    /// search's upper bound makes it feasible; `None` if the search failed.
    pub capable_percent: Option<f64>,
    /// Each joint's own share (when asked for).
    pub joints: Vec<JointShare>,
    /// Optimisations run.
    pub solves: usize,
}

/// A workforce: shares of populations that sum to 1.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Workforce {
    /// (population, fraction of the workforce 0–1).
    pub parts: Vec<(Population, f64)>,
}

impl Workforce {
    /// Parse `female=0.4,male=0.6` (populations as [`Population::parse`], `default_age` for a
    /// bare sex; fractions 0–1 summing to 1 within 0.001). Errors name `source`.
    pub fn parse(text: &str, default_age: AgeGroup, source: &str) -> Result<Workforce> {
        // An empty mix is said so (every caller, not only those that check it first).
        crate::lifting::task::check_workforce_not_empty(source, text)?;
        let mut parts: Vec<(Population, f64)> = Vec::new();
        for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let Some((name, value)) = item.split_once('=') else {
                return Err(Error::input(
                    source,
                    "workforce",
                    format!("{item:?} is not POPULATION=FRACTION (e.g. female=0.4,male=0.6)"),
                ));
            };
            let p = Population::parse(name, default_age, source)?;
            let w: f64 = value.trim().parse().map_err(|_| {
                Error::input(
                    source,
                    "workforce",
                    format!("{:?} is not a number (fraction 0–1)", value.trim()),
                )
            })?;
            check_range(
                source,
                &format!("workforce fraction of {name}"),
                w,
                0.0,
                1.0,
                "",
            )?;
            if parts.iter().any(|(q, _)| *q == p) {
                return Err(Error::input(
                    source,
                    "workforce",
                    format!("{} is named twice", p.label()),
                ));
            }
            parts.push((p, w));
        }
        let sum: f64 = parts.iter().map(|(_, w)| w).sum();
        if parts.is_empty() || (sum - 1.0).abs() > 1e-3 {
            return Err(Error::input(
                source,
                "workforce",
                format!(
                    "the fractions sum to {sum}; they must sum to 1 (e.g. female=0.4,male=0.6)"
                ),
            ));
        }
        Ok(Workforce { parts })
    }
}

/// One population's part of a workforce share.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WorkforcePart {
    /// The population.
    pub population: Population,
    /// Its fraction of the workforce, 0–1.
    pub fraction: f64,
    /// Its own share able to do the lift, %.
    pub capable_percent: Option<f64>,
}

/// The combined share of a workforce.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WorkforceShare {
    /// The parts.
    pub parts: Vec<WorkforcePart>,
    /// Σ fraction × share, %; `None` if a part's search failed.
    pub capable_percent: Option<f64>,
}

/// Percent capable of a task for several populations.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CapableResult {
    /// Task name.
    pub task: String,
    /// The subject's own population (from `subject.sex` and `subject.age_years`).
    pub subject_population: Population,
    /// Each population's share, in the order asked.
    pub populations: Vec<PopulationShare>,
    /// The workforce's combined share, if a mix was given.
    pub workforce: Option<WorkforceShare>,
}

/// The share of `population` able to do `task`: the percentile search against the
/// population's database (the task's own database is replaced), with each joint's own share if
/// `settings.per_joint`.
pub fn population_share(
    task: &Task,
    population: Population,
    settings: &SearchSettings,
) -> Result<PopulationShare> {
    let mut t = task.clone();
    t.strength.database = population.database_name();
    let r = find_percentile(&t, settings)?;
    let capable_percent = match r.status {
        SearchStatus::Found | SearchStatus::FeasibleAtLowerBound => r.capable_percent,
        SearchStatus::InfeasibleAtUpperBound { .. } => Some(0.0),
        SearchStatus::Failed { .. } => None,
    };
    let joints = r
        .per_joint
        .iter()
        .map(|j| JointShare {
            joint: j.joint.clone(),
            z: j.z,
            capable_percent: j.z.map(|z| 100.0 - percentile_from_z(z)),
        })
        .collect();
    Ok(PopulationShare {
        population,
        used: t.population_used(),
        status: r.status,
        z: r.z,
        capable_percent,
        joints,
        solves: r.solves,
    })
}

/// The populations `capable` reports by default: women and men of the subject's age group.
pub fn default_populations(task: &Task) -> Result<Vec<Population>> {
    let own = task.subject_population("task [subject]")?;
    Ok(vec![
        Population::new(crate::strength::PopulationSex::Female, own.age),
        Population::new(crate::strength::PopulationSex::Male, own.age),
    ])
}

/// Percent capable of `task` for each of `populations` (in parallel), and, with a
/// `workforce`, its combined share (its populations are added to the list if missing).
pub fn percent_capable(
    task: &Task,
    populations: &[Population],
    settings: &SearchSettings,
    workforce: Option<&Workforce>,
) -> Result<CapableResult> {
    let mut list: Vec<Population> = Vec::new();
    for p in populations.iter().copied().chain(
        workforce
            .iter()
            .flat_map(|w| w.parts.iter().map(|(p, _)| *p)),
    ) {
        if !list.contains(&p) {
            list.push(p);
        }
    }
    let shares: Vec<PopulationShare> = list
        .par_iter()
        .map(|p| population_share(task, *p, settings))
        .collect::<Result<_>>()?;
    let workforce = workforce.map(|w| {
        let parts: Vec<WorkforcePart> = w
            .parts
            .iter()
            .map(|(p, f)| WorkforcePart {
                population: *p,
                fraction: *f,
                capable_percent: shares
                    .iter()
                    .find(|s| s.population == *p)
                    .and_then(|s| s.capable_percent),
            })
            .collect();
        let total: f64 = w.parts.iter().map(|(_, f)| f).sum();
        let capable_percent = parts
            .iter()
            .map(|q| q.capable_percent.map(|c| c * q.fraction))
            .sum::<Option<f64>>()
            .map(|c| c / total);
        WorkforceShare {
            parts,
            capable_percent,
        }
    });
    Ok(CapableResult {
        task: task.name.clone(),
        subject_population: task.subject_population("task [subject]")?,
        populations: shares,
        workforce,
    })
}

/// The heaviest box a given share of a population can lift.
#[derive(Clone, Debug, Serialize)]
pub struct ShareMaxWeight {
    /// The population and its database.
    pub used: PopulationUsed,
    /// The share asked about, % of the population.
    pub capable_percent: f64,
    /// The z-score of the weakest worker of that share: 1 − Φ(z) = share.
    pub z: f64,
    /// The max-weight search at that z against the population's database.
    pub result: MaxWeightResult,
}

/// The heaviest box (N) that `capable_percent` % of `population` can lift in `task` ("75 % of
/// women"): the max-weight search at z = Φ⁻¹(1 − share) against the population's database.
/// The share must give a z inside the search range −3…5 (0.00003 %–99.87 %).
pub fn max_weight_for_share(
    task: &Task,
    population: Population,
    capable_percent: f64,
    options: &PredictOptions,
    max_weight_n: f64,
    tolerance_n: f64,
) -> Result<ShareMaxWeight> {
    check_range(
        "max-weight",
        "capable share",
        capable_percent,
        0.0,
        100.0,
        "%",
    )?;
    let z = z_from_percentile(100.0 - capable_percent)?;
    if !(Z_BOUNDS.0..=Z_BOUNDS.1).contains(&z) {
        return Err(Error::input(
            "max-weight",
            "capable share",
            format!(
                "{capable_percent} % needs z = {z:.2}, outside the strength range z = {}…{} (shares {:.5} %–{:.2} %)",
                Z_BOUNDS.0,
                Z_BOUNDS.1,
                100.0 - percentile_from_z(Z_BOUNDS.1),
                100.0 - percentile_from_z(Z_BOUNDS.0)
            ),
        ));
    }
    let mut t = task.clone();
    t.strength.database = population.database_name();
    let settings = MaxWeightSettings {
        z,
        max_weight_n,
        tolerance_n,
        method: Default::default(),
        predict: options.clone(),
        cancel: super::Cancel::new(),
    };
    let result = max_weight(&t, &settings)?;
    Ok(ShareMaxWeight {
        used: t.population_used(),
        capable_percent,
        z,
        result,
    })
}

impl CapableResult {
    /// The side-by-side table for people: each population's z*, share, and each joint's own
    /// share; then the workforce's combined share.
    pub fn to_table(&self) -> String {
        use std::fmt::Write as _;
        let pct = |v: Option<f64>| v.map_or_else(|| "—".to_string(), |v| format!("{v:.1}"));
        let mut s = String::new();
        writeln!(
            s,
            "percent capable for {} (the subject is {}); each joint's own share has only that joint's strength limited",
            self.task,
            self.subject_population.label()
        )
        .unwrap();
        let joints: Vec<String> = self
            .populations
            .iter()
            .find(|p| !p.joints.is_empty())
            .map(|p| p.joints.iter().map(|j| j.joint.clone()).collect())
            .unwrap_or_default();
        write!(
            s,
            "{:<30} {:>7} {:>9}",
            "population (database)", "z*", "capable %"
        )
        .unwrap();
        for j in &joints {
            write!(s, " {:>8}", j).unwrap();
        }
        writeln!(s).unwrap();
        for p in &self.populations {
            let z = match (&p.status, p.z) {
                (SearchStatus::InfeasibleAtUpperBound { .. }, _) => format!(">{}", Z_BOUNDS.1),
                (SearchStatus::FeasibleAtLowerBound, _) => format!("<{}", Z_BOUNDS.0),
                (_, Some(z)) => format!("{z:.3}"),
                _ => "—".to_string(),
            };
            write!(
                s,
                "{:<30} {:>7} {:>9}",
                p.used.label,
                z,
                pct(p.capable_percent)
            )
            .unwrap();
            for j in &joints {
                let v = p
                    .joints
                    .iter()
                    .find(|x| &x.joint == j)
                    .and_then(|x| x.capable_percent);
                write!(s, " {:>8}", pct(v)).unwrap();
            }
            writeln!(s).unwrap();
        }
        if let Some(w) = &self.workforce {
            let parts: Vec<String> = w
                .parts
                .iter()
                .map(|p| format!("{} × {:.2}", p.population.label(), p.fraction))
                .collect();
            writeln!(
                s,
                "workforce ({}): {} % capable",
                parts.join(" + "),
                pct(w.capable_percent)
            )
            .unwrap();
        }
        s
    }
}
