//! What each endpoint does with its request: the checks the server adds to the library's
//! (built-in databases only, capped solve time), the request's own options checked with their
//! JSON field names (the `api` functions name the CLI's flags; [`api::OptionNames`]), and the
//! `api::…` call.

use super::ServeConfig;
use crate::api;
use crate::api::OptionNames;
use crate::error::{Error, Result};
use crate::lifting::Task;
use crate::percentile::Cancel;
use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::Value;

/// A request type served at `/api/…`.
pub trait Endpoint: DeserializeOwned + Serialize + Send + 'static {
    /// The endpoint's path (also the cache key's prefix).
    const PATH: &'static str;
    /// Whether it runs searches (and so counts against the concurrent-solve cap).
    const HEAVY: bool;
    /// Whether its searches are long (many solves: counted against the long-search cap
    /// instead).
    const LONG: bool = false;
    /// Check and complete the request before it is cached or run.
    fn prepare(&mut self, config: &ServeConfig) -> Result<()>;
    /// The `api::…` call, serialised as the CLI's `--json` prints it.
    fn run(&self) -> Result<Reply>;
    /// [`Endpoint::run`], stopped with `Err(Error::Cancelled)` once `cancel` is set (a newer
    /// request from the same page, or the request deadline). Endpoints whose work is one short
    /// computation ignore it.
    fn run_cancellable(&self, cancel: &Cancel) -> Result<Reply> {
        let _ = cancel;
        self.run()
    }
    /// [`Endpoint::run_cancellable`] with the server's finished searches at hand (`searches`),
    /// for an endpoint that can build on one instead of searching again.
    fn run_with(&self, searches: &Searches, cancel: &Cancel) -> Result<Reply> {
        let _ = searches;
        self.run_cancellable(cancel)
    }
}

/// The server's finished percentile searches without each joint's own z, by their request
/// (as JSON): `/api/percentile` with `per_joint: true` adds the six per-joint solves to the
/// page's headline search instead of running it again. Beside them, the direct searches'
/// minima, by the request of the certified search they are the first step of: the page asks
/// the direct search first (at once after a typed change, per position while a box is held)
/// and then the certified search for the same inputs, which starts from that minimum
/// ([`crate::percentile::SearchSettings::with_direct_minimum`]: the same answer, the direct
/// search's time saved).
pub struct Searches {
    done: super::cache::Cache<Search>,
    minima: super::cache::Cache<Minimum>,
}

impl Searches {
    /// At most `capacity` searches and `max_bytes` (their JSON's length) in all, and as many
    /// direct minima.
    pub(crate) fn new(capacity: usize, max_bytes: usize) -> Searches {
        Searches {
            done: super::cache::Cache::new(capacity, max_bytes),
            minima: super::cache::Cache::new(capacity, max_bytes),
        }
    }
}

/// A direct search's minimum kept in [`Searches`] and what it weighs (its search's JSON length,
/// bytes: the minimum-z motion and the probe's are of its motion's size).
#[derive(Clone)]
struct Minimum {
    minimum: std::sync::Arc<crate::percentile::DirectMinimum>,
    bytes: usize,
}

impl super::cache::Weigh for Minimum {
    fn bytes(&self) -> usize {
        self.bytes
    }
}

/// One finished search kept in [`Searches`] and what it weighs (its JSON's length, bytes).
#[derive(Clone)]
struct Search {
    result: std::sync::Arc<crate::percentile::PercentileResult>,
    bytes: usize,
}

impl super::cache::Weigh for Search {
    fn bytes(&self) -> usize {
        self.bytes
    }
}

/// What an endpoint answers.
#[derive(Clone, Debug, PartialEq)]
pub enum Reply {
    /// JSON, as the CLI's `--json` prints it.
    Json(Value),
    /// A file to download: its type, name and text.
    File {
        /// The `Content-Type`.
        content_type: &'static str,
        /// The file name offered to the browser.
        filename: String,
        /// The file's text.
        text: String,
    },
}

/// A file name safe in a `Content-Disposition` header: letters, digits, `-`, `_`, `.` kept,
/// anything else `_`.
fn download_name(stem: &str, suffix: &str) -> String {
    let clean: String = stem
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{}{suffix}", clean.trim_start_matches('.'))
}

/// Source name of a request's task in error messages.
const TASK_SOURCE: &str = "task";

/// Complete and check a task from a request: the subject's own database when none is named,
/// only built-in databases (a request names no file), the solve-time cap, every range.
pub(crate) fn prepare_task(task: &mut Task, config: &ServeConfig) -> Result<()> {
    task.base_dir = None;
    if task.name.is_empty() {
        task.name = "task".to_string();
    }
    if task.strength.database.trim().is_empty() {
        let source = format!("{TASK_SOURCE}: [subject]");
        task.strength.database = task.subject_population(&source)?.database_name();
    }
    if !crate::strength::BUILTIN_NAMES.contains(&task.strength.database.as_str()) {
        return Err(Error::input(
            TASK_SOURCE,
            "strength.database",
            format!(
                "{:?} is not a built-in database (the server reads no files); allowed: {}",
                task.strength.database,
                crate::strength::BUILTIN_NAMES.join(", ")
            ),
        ));
    }
    task.validate(TASK_SOURCE)?;
    task.check_runnable(TASK_SOURCE)?;
    let o = &mut task.optimisation;
    o.max_time_s = o.max_time_s.min(config.max_solve_time_s);
    Ok(())
}

fn json<T: Serialize>(v: &T) -> Result<Reply> {
    to_value(v).map(Reply::Json)
}

fn to_value<T: Serialize>(v: &T) -> Result<Value> {
    serde_json::to_value(v).map_err(|e| Error::Numerical(format!("serialising the answer: {e}")))
}

impl Endpoint for api::PercentileRequest {
    const PATH: &'static str = "/api/percentile";
    const HEAVY: bool = true;
    fn prepare(&mut self, config: &ServeConfig) -> Result<()> {
        prepare_task(&mut self.task, config)?;
        self.check_options(OptionNames::RequestFields)
    }
    fn run(&self) -> Result<Reply> {
        self.run_cancellable(&Cancel::new())
    }
    fn run_cancellable(&self, cancel: &Cancel) -> Result<Reply> {
        json(&api::WithPopulation::new(
            api::percentile_cancellable(self, cancel)?,
            &self.task,
        ))
    }
    /// The search without each joint's own z from `searches` (or run and kept there), then,
    /// when asked, the six per-joint solves added to it: the same answer as one search with
    /// them (`crate::percentile::add_per_joint`), without searching twice.
    fn run_with(&self, searches: &Searches, cancel: &Cancel) -> Result<Reply> {
        let mut headline = self.clone();
        headline.per_joint = false;
        let to_key = |r: &api::PercentileRequest| {
            serde_json::to_string(r)
                .map_err(|e| Error::Numerical(format!("serialising the request: {e}")))
        };
        let key = to_key(&headline)?;
        let found = match searches.done.get(&key) {
            Some(s) => s.result,
            None => {
                // The certified search of these inputs, whose first step a direct search is.
                let certified_key = to_key(&api::PercentileRequest {
                    method: crate::percentile::Method::Certified,
                    ..headline.clone()
                })?;
                let mut settings = headline.settings()?.with_cancel(cancel.clone());
                if headline.method == crate::percentile::Method::Certified {
                    if let Some(m) = searches.minima.get(&certified_key) {
                        settings = settings.with_direct_minimum(m.minimum);
                    }
                }
                let mut r = crate::percentile::find_percentile(&headline.task, &settings)?;
                let bytes = serde_json::to_vec(&r).map_or(usize::MAX, |v| v.len());
                if let Some(minimum) = r.direct_minimum.take() {
                    searches
                        .minima
                        .insert(certified_key, Minimum { minimum, bytes });
                }
                let result = std::sync::Arc::new(r);
                searches.done.insert(
                    key,
                    Search {
                        result: result.clone(),
                        bytes,
                    },
                );
                result
            }
        };
        let mut result = (*found).clone();
        if self.per_joint {
            let settings = self.settings()?.with_cancel(cancel.clone());
            crate::percentile::add_per_joint(&self.task, &settings, &mut result)?;
        }
        json(&api::WithPopulation::new(result, &self.task))
    }
}

impl Endpoint for api::CapableRequest {
    const PATH: &'static str = "/api/capable";
    const HEAVY: bool = true;
    fn prepare(&mut self, config: &ServeConfig) -> Result<()> {
        prepare_task(&mut self.task, config)?;
        self.check_options(OptionNames::RequestFields)
    }
    fn run(&self) -> Result<Reply> {
        json(&api::capable(self)?)
    }
    fn run_cancellable(&self, cancel: &Cancel) -> Result<Reply> {
        json(&api::capable_cancellable(self, cancel)?)
    }
}

impl Endpoint for api::MaxWeightRequest {
    const PATH: &'static str = "/api/max-weight";
    const HEAVY: bool = true;
    const LONG: bool = true;
    fn prepare(&mut self, config: &ServeConfig) -> Result<()> {
        prepare_task(&mut self.task, config)?;
        self.check_options(OptionNames::RequestFields)
    }
    fn run(&self) -> Result<Reply> {
        self.run_cancellable(&Cancel::new())
    }
    fn run_cancellable(&self, cancel: &Cancel) -> Result<Reply> {
        json(&api::WithPopulation::new(
            api::max_weight_cancellable(self, cancel)?,
            &self.task,
        ))
    }
}

impl Endpoint for api::PredictRequest {
    const PATH: &'static str = "/api/predict";
    const HEAVY: bool = true;
    fn prepare(&mut self, config: &ServeConfig) -> Result<()> {
        prepare_task(&mut self.task, config)?;
        self.check_options(OptionNames::RequestFields)
    }
    fn run(&self) -> Result<Reply> {
        json(&api::predict(self)?)
    }
    fn run_cancellable(&self, cancel: &Cancel) -> Result<Reply> {
        json(&api::predict_cancellable(self, cancel)?)
    }
}

impl Endpoint for api::NioshRequest {
    const PATH: &'static str = "/api/niosh";
    const HEAVY: bool = false;
    fn prepare(&mut self, config: &ServeConfig) -> Result<()> {
        prepare_task(&mut self.task, config)?;
        self.check_options(OptionNames::RequestFields)
    }
    fn run(&self) -> Result<Reply> {
        json(&api::niosh(self)?)
    }
}

impl Endpoint for api::ModelRequest {
    const PATH: &'static str = "/api/model";
    const HEAVY: bool = false;
    fn prepare(&mut self, _config: &ServeConfig) -> Result<()> {
        if self.source.is_empty() {
            self.source = "subject".to_string();
        }
        Ok(())
    }
    fn run(&self) -> Result<Reply> {
        json(&api::model(self)?)
    }
}

impl Endpoint for super::MotionRequest {
    const PATH: &'static str = "/api/motion";
    const HEAVY: bool = false;
    fn prepare(&mut self, config: &ServeConfig) -> Result<()> {
        prepare_task(&mut self.task, config)
    }
    fn run(&self) -> Result<Reply> {
        super::motion::motion(self).map(Reply::Json)
    }
}

impl Endpoint for super::TaskFileRequest {
    const PATH: &'static str = "/api/task-toml";
    const HEAVY: bool = false;
    fn prepare(&mut self, config: &ServeConfig) -> Result<()> {
        // The file keeps the task's own solve-time cap.
        let max_time_s = self.task.optimisation.max_time_s;
        prepare_task(&mut self.task, config)?;
        self.task.optimisation.max_time_s = max_time_s;
        Ok(())
    }
    fn run(&self) -> Result<Reply> {
        Ok(Reply::File {
            content_type: "application/toml; charset=utf-8",
            filename: download_name(&self.task.name, ".toml"),
            text: super::downloads::task_toml(&self.task)?,
        })
    }
}

impl Endpoint for super::ReportRequest {
    const PATH: &'static str = "/api/report";
    const HEAVY: bool = true;
    const LONG: bool = true;
    fn prepare(&mut self, config: &ServeConfig) -> Result<()> {
        prepare_task(&mut self.task, config)
    }
    fn run(&self) -> Result<Reply> {
        Ok(Reply::File {
            content_type: "text/html; charset=utf-8",
            filename: download_name(&self.task.name, "-report.html"),
            text: api::task_report(self)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn download_names_are_plain() {
        assert_eq!(download_name("lift 1", ".toml"), "lift_1.toml");
        assert_eq!(download_name("..\\a\"b", ".toml"), "_a_b.toml");
        assert_eq!(
            download_name("ok-1_2.x", "-report.html"),
            "ok-1_2.x-report.html"
        );
    }
}
