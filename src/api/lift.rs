//! The questions about one task: the motion at a given strength, the percentile it needs, the
//! share of the population that can, the heaviest box (a study of many tasks: [`super::study`]).

use crate::error::{check_range, Error, Result};
use crate::lifting::task::{check_z, MAX_BOX_WEIGHT_N};
use crate::lifting::{PredictOptions, Prediction, Task};
use crate::percentile::RequiredZ;
use crate::percentile::{
    capable, find_percentile, CapableResult, MaxWeightMethod, MaxWeightResult, Method,
    PercentileResult, SearchSettings, Workforce,
};
use crate::strength::{Population, PopulationUsed};

use super::OptionNames;
use serde::{Deserialize, Serialize};

/// The motion of a task at a given strength.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PredictRequest {
    /// The task (checked).
    pub task: Task,
    /// The worker's strength z-score (−3 to 5).
    pub z: f64,
}

impl PredictRequest {
    /// Check the request's own option (`z`), errors named by `names`.
    pub fn check_options(&self, names: OptionNames) -> Result<()> {
        let (source, field) = names.of("--z", "z", "z");
        check_z(source, field, self.z).map(|_| ())
    }
}

/// An answer with the strength population it was computed against: the `--json` of
/// `percentile` and `max-weight` (and `/api/percentile`, `/api/max-weight`), the answer's fields
/// with one more, `population`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WithPopulation<T> {
    /// The answer.
    #[serde(flatten)]
    pub answer: T,
    /// The population its strength is against.
    pub population: PopulationUsed,
}

impl<T> WithPopulation<T> {
    /// `answer` for `task` (its strength database names the population).
    pub fn new(answer: T, task: &Task) -> WithPopulation<T> {
        WithPopulation {
            answer,
            population: task.population_used(),
        }
    }
}

/// The motion of a task at strength z (`dynlift predict --json`, `/api/predict`): the
/// prediction's fields, the population, and, when no feasible motion was found, how the asked
/// z stands against the lift's required z*.
#[derive(Clone, Debug, Serialize)]
pub struct PredictResponse {
    /// The prediction (`is_feasible()` says whether dynlift's own check passed).
    #[serde(flatten)]
    pub prediction: Prediction,
    /// The population its strength is against.
    pub population: PopulationUsed,
    /// Only when the prediction is not feasible and the certified search found a z*: the asked
    /// z against it (below z*: not strong enough; at or above: this solve missed a motion
    /// that exists).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub required_z: Option<RequiredZ>,
}

impl PredictResponse {
    /// The one-line answer when no feasible motion was found: "z = 0.5 is below this lift's
    /// required z* = 0.695 …" when the search knows z*, else that the solve did not reach a
    /// feasible point. `None` when the prediction is feasible.
    pub fn infeasible_statement(&self) -> Option<String> {
        let p = &self.prediction;
        if p.is_feasible() {
            return None;
        }
        Some(match &self.required_z {
            Some(r) => r.statement(),
            None => format!(
                "the motion at z = {:.3} did not reach a feasible point",
                p.z
            ),
        })
    }
}

/// The effort-optimal motion of a task at strength z; when it is not feasible, the certified
/// search says whether the asked z is below the lift's z* (one more search, only then).
pub fn predict(request: &PredictRequest) -> Result<PredictResponse> {
    predict_cancellable(request, &crate::percentile::Cancel::new())
}

/// [`predict`], whose certified search (run only when the motion is not feasible) stops with
/// `Err(Error::Cancelled)` once `cancel` (or a clone) is cancelled from another thread; the
/// first solve always runs to its end. For a server whose request has been superseded.
pub fn predict_cancellable(
    request: &PredictRequest,
    cancel: &crate::percentile::Cancel,
) -> Result<PredictResponse> {
    request.check_options(OptionNames::Flags)?;
    let z = request.z;
    let options = PredictOptions::from_task(&request.task)?;
    let prediction = crate::lifting::predict(&request.task, z, &options, None)?;
    let required_z = if prediction.is_feasible() {
        None
    } else {
        crate::percentile::required_z_cancellable(&request.task, z, &options, cancel)?
    };
    Ok(PredictResponse {
        prediction,
        population: request.task.population_used(),
        required_z,
    })
}

/// The strength percentile a task needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PercentileRequest {
    /// The task (checked).
    pub task: Task,
    /// Search method (default: the library's, certified).
    #[serde(default = "default_method")]
    pub method: Method,
    /// Step of the enumeration (1e-4 to 1; default 0.01).
    #[serde(default = "default_step")]
    pub step: f64,
    /// Lowest z searched (−3 to 5; default −3).
    #[serde(default = "default_z_low")]
    pub z_low: f64,
    /// Highest z searched (−3 to 5; default 5).
    #[serde(default = "default_z_high")]
    pub z_high: f64,
    /// Also each joint's own required z (six extra solves; default true).
    #[serde(default = "default_true")]
    pub per_joint: bool,
    /// The certified search also starts from the other formulation and, where Ipopt is built
    /// in, from Ipopt (several times slower; default false).
    #[serde(default)]
    pub thorough: bool,
}

fn default_method() -> Method {
    Method::default()
}
fn default_step() -> f64 {
    0.01
}
fn default_z_low() -> f64 {
    crate::lifting::task::Z_RANGE.0
}
fn default_z_high() -> f64 {
    crate::lifting::task::Z_RANGE.1
}
fn default_true() -> bool {
    true
}

impl PercentileRequest {
    /// The default search (the library's default method, the whole z range, each joint's own
    /// z) of `task`.
    pub fn new(task: Task) -> PercentileRequest {
        PercentileRequest {
            task,
            method: default_method(),
            step: default_step(),
            z_low: default_z_low(),
            z_high: default_z_high(),
            per_joint: true,
            thorough: false,
        }
    }

    /// The search settings, checked (flag names in errors).
    pub fn settings(&self) -> Result<SearchSettings> {
        self.settings_named(OptionNames::Flags)
    }

    /// Check the request's own options (`step`, `z_low`, `z_high`), errors named by `names`.
    pub fn check_options(&self, names: OptionNames) -> Result<()> {
        self.settings_named(names).map(|_| ())
    }

    /// [`Self::settings`] with the options named in errors by `names`.
    fn settings_named(&self, names: OptionNames) -> Result<SearchSettings> {
        let mut s = SearchSettings::for_task(&self.task, self.method)?;
        let (source, field) = names.of("--step", "step", "step");
        s.step = check_range(source, field, self.step, 1e-4, 1.0, "")?;
        let (source, field) = names.of("--z-low", "z_low", "z_low");
        s.z_low = check_z(source, field, self.z_low)?;
        let (source, field) = names.of("--z-high", "z_high", "z_high");
        s.z_high = check_z(source, field, self.z_high)?;
        if s.z_low >= s.z_high {
            let (source, field) = names.of("--z-low, --z-high", "z_low", "z_low, z_high");
            return Err(Error::input(
                source,
                field,
                format!("{} is not below {}", s.z_low, s.z_high),
            ));
        }
        s.per_joint = self.per_joint;
        s.other_formulation_start = self.thorough;
        s.ipopt_starts = self.thorough;
        Ok(s)
    }
}

/// The smallest z (and its percentile) at which the task is possible, the limiting joints and
/// the motion at z*.
pub fn percentile(request: &PercentileRequest) -> Result<PercentileResult> {
    find_percentile(&request.task, &request.settings()?)
}

/// [`percentile`], stopped when `cancel` (or a clone of it) is cancelled from another thread:
/// then `Err(Error::Cancelled)` (checked between solves and inside each solve), never a
/// partial result. For a server whose request has been superseded.
pub fn percentile_cancellable(
    request: &PercentileRequest,
    cancel: &crate::percentile::Cancel,
) -> Result<PercentileResult> {
    find_percentile(
        &request.task,
        &request.settings()?.with_cancel(cancel.clone()),
    )
}

/// The share of each population strong enough for a task, as 3DSSPP reports it
/// (`dynlift capable`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CapableRequest {
    /// The task (checked).
    pub task: Task,
    /// Every population (women and men of every age group), not only the subject's age group.
    #[serde(default)]
    pub all: bool,
    /// A workforce mix whose combined share is given, e.g. `female=0.4,male=0.6`.
    #[serde(default)]
    pub workforce: Option<String>,
    /// Also each joint's own share (six more solves per population; default true).
    #[serde(default = "default_true")]
    pub per_joint: bool,
}

impl CapableRequest {
    /// Check the request's own options (`workforce`), errors named by `names`.
    pub fn check_options(&self, names: OptionNames) -> Result<()> {
        self.workforce_named(names).map(|_| ())
    }

    /// The workforce mix, parsed against the subject's age group; errors named by `names`.
    fn workforce_named(&self, names: OptionNames) -> Result<Option<Workforce>> {
        let Some(w) = self.workforce.as_deref() else {
            return Ok(None);
        };
        let own = self.task.subject_population("task [subject]")?;
        let (source, _) = names.of("--workforce", "workforce", "workforce");
        Workforce::parse(w, own.age, source)
            .map(Some)
            .map_err(|e| match (names, e) {
                // A part of the mix (a population's name) is named as part of `workforce`.
                (
                    OptionNames::RequestFields,
                    Error::Input {
                        source_name,
                        field,
                        message,
                    },
                ) if !field.starts_with("workforce") => {
                    Error::input(source_name, format!("workforce ({field})"), message)
                }
                (_, e) => e,
            })
    }
}

/// The share of each population strong enough for a task (`dynlift capable --json`): the
/// certified search against each population's database, side by side, with each joint's own
/// share and the workforce's combined share.
pub fn capable(request: &CapableRequest) -> Result<CapableResult> {
    capable_cancellable(request, &crate::percentile::Cancel::new())
}

/// [`capable()`], stopped with `Err(Error::Cancelled)` once `cancel` (or a clone) is cancelled
/// from another thread; never a partial result.
pub fn capable_cancellable(
    request: &CapableRequest,
    cancel: &crate::percentile::Cancel,
) -> Result<CapableResult> {
    let task = &request.task;
    let mut settings =
        SearchSettings::for_task(task, Method::Certified)?.with_cancel(cancel.clone());
    settings.per_joint = request.per_joint;
    let workforce = request.workforce_named(OptionNames::Flags)?;
    let populations = if request.all {
        Population::ALL.to_vec()
    } else {
        capable::default_populations(task)?
    };
    capable::percent_capable(task, &populations, &settings, workforce.as_ref())
}

/// The heaviest box a worker of a given strength can lift in a task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MaxWeightRequest {
    /// The task (its box weight is replaced by the search).
    pub task: Task,
    /// The worker's strength z-score (−3 to 5).
    pub z: f64,
    /// Upper end of the search, N (1–1000; default 1000).
    #[serde(default = "default_max_n")]
    pub max_n: f64,
    /// Search tolerance, N (0.01–100; default 0.5).
    #[serde(default = "default_tolerance_n")]
    pub tolerance_n: f64,
    /// The search: `"secant"` (default) or `"bisect"`.
    #[serde(default)]
    pub method: MaxWeightMethod,
}

fn default_max_n() -> f64 {
    MAX_BOX_WEIGHT_N
}
fn default_tolerance_n() -> f64 {
    0.5
}

impl MaxWeightRequest {
    /// Check the request's own options (`z`, `max_n`, `tolerance_n`), errors named by `names`.
    pub fn check_options(&self, names: OptionNames) -> Result<()> {
        self.options_named(names).map(|_| ())
    }

    /// z, the top of the weight range (N) and the tolerance (N), checked; errors named by
    /// `names`.
    fn options_named(&self, names: OptionNames) -> Result<(f64, f64, f64)> {
        let (source, field) = names.of("--z", "z", "z");
        let z = check_z(source, field, self.z)?;
        let (source, field) = names.of("--max-n", "max_n", "max_n");
        let max_n = check_range(source, field, self.max_n, 1.0, MAX_BOX_WEIGHT_N, "N")?;
        let (source, field) = names.of("--tolerance-n", "tolerance_n", "tolerance_n");
        let tol = check_range(source, field, self.tolerance_n, 0.01, 100.0, "N")?;
        Ok((z, max_n, tol))
    }
}

/// The heaviest feasible box weight, by the request's search (default: a root-find on the
/// required z-score as a function of the weight; see [`crate::percentile::max_weight()`]).
pub fn max_weight(request: &MaxWeightRequest) -> Result<MaxWeightResult> {
    max_weight_cancellable(request, &crate::percentile::Cancel::new())
}

/// [`max_weight`], stopped with `Err(Error::Cancelled)` once `cancel` (or a clone) is
/// cancelled from another thread (checked between the weights tried and inside each solve);
/// never a partial result. For a server whose request has been superseded or dropped.
pub fn max_weight_cancellable(
    request: &MaxWeightRequest,
    cancel: &crate::percentile::Cancel,
) -> Result<MaxWeightResult> {
    let (z, max_n, tol) = request.options_named(OptionNames::Flags)?;
    let settings = crate::percentile::MaxWeightSettings::for_task(&request.task, z)?
        .with_weights(max_n, tol)?
        .with_method(request.method)
        .with_cancel(cancel.clone());
    crate::percentile::max_weight(&request.task, &settings)
}
