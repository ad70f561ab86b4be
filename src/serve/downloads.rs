//! The page's downloads: the task as a TOML file (`dynlift … TASK.toml` reads it back); the
//! HTML report is [`crate::api::task_report`], as `dynlift report TASK.toml` makes it.

use crate::error::{Error, Result};
use crate::lifting::Task;
use serde::{Deserialize, Serialize};

/// A task to download as a file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskFileRequest {
    /// The task (checked).
    pub task: Task,
}

/// The task as TOML text, checked to read back as the same task.
pub fn task_toml(task: &Task) -> Result<String> {
    let text = toml::to_string(task)
        .map_err(|e| Error::Numerical(format!("writing the task as TOML: {e}")))?;
    let back = Task::from_toml_str(&text, "task TOML")?;
    if &back != task {
        return Err(Error::Numerical(
            "the task's TOML does not read back as the same task".to_string(),
        ));
    }
    Ok(format!(
        "# dynlift task, written by `dynlift serve`; run e.g. `dynlift percentile {}.toml`\n{text}",
        task.name
    ))
}
