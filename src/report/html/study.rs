//! The report of a study: the table of all subjects with NIOSH beside each, the study
//! figures, and each subject's own figures.

use super::page::{escape, figures_html, js, num, page};
use super::prediction::{caption, li_class};
use crate::files::result_dir::StudyDir;
use crate::niosh::task::TaskNiosh;
use crate::percentile::study::{RowStatus, StudyRow};
use crate::Error;
use crate::Result;
use std::fmt::Write as _;

/// One subject of a study report.
#[derive(Clone, Debug)]
pub struct StudySubject {
    /// The study table's row.
    pub row: StudyRow,
    /// The NIOSH equation for the subject's task, if it was evaluated (the caller's:
    /// [`crate::niosh::task::task_niosh`]).
    pub niosh: Option<TaskNiosh>,
    /// The subject's figures: caption and SVG text.
    pub figures: Vec<(String, String)>,
}

/// Everything a study report shows.
#[derive(Clone, Debug)]
pub struct StudyReport {
    /// Heading.
    pub title: String,
    /// One entry per task, in table order.
    pub subjects: Vec<StudySubject>,
    /// The study figures (z per subject, stick diagrams): caption and SVG text.
    pub figures: Vec<(String, String)>,
}

impl StudyReport {
    /// Assemble a study report from a study directory read back.
    pub fn from_study_dir(s: &StudyDir) -> StudyReport {
        let subjects = s
            .rows
            .iter()
            .zip(&s.tasks)
            .map(|(row, t)| StudySubject {
                row: row.clone(),
                niosh: None,
                figures: t
                    .as_ref()
                    .map(|t| {
                        t.figures
                            .iter()
                            .map(|(st, svg)| (caption(st), svg.clone()))
                            .collect()
                    })
                    .unwrap_or_default(),
            })
            .collect();
        let figures = s
            .figures
            .iter()
            .map(|(st, svg)| {
                let cap = match st.as_str() {
                    "study_z" => {
                        "Each subject's required strength z* (percentile on the right axis)"
                    }
                    "study_sticks" => "Each subject's predicted lift, on one scale",
                    other => other,
                };
                (cap.to_string(), svg.clone())
            })
            .collect();
        StudyReport {
            title: format!("Study: {}", s.dir.display()),
            subjects,
            figures,
        }
    }
}

/// The HTML report of a study (see the module documentation).
pub fn study_html(r: &StudyReport) -> Result<String> {
    if r.subjects.is_empty() {
        return Err(Error::input("report", "rows", "the study has no tasks"));
    }
    let mut b = String::new();
    write!(
        b,
        "<header><h1>{}</h1><p class=\"sub\">{} tasks</p></header>",
        escape(&r.title),
        r.subjects.len()
    )
    .unwrap();
    b.push_str("<section><h2>All subjects</h2><table id=\"study\"><thead><tr><th>task</th><th>box N</th><th>T s</th><th>hands start z, y m</th><th>hands end z, y m</th><th>z*</th><th>percentile</th><th>capable %</th><th>limiting</th><th>NIOSH RWL kg</th><th>NIOSH LI</th><th>solves</th><th>ms</th></tr></thead><tbody>");
    for s in &r.subjects {
        let row = &s.row;
        let g = s.niosh.as_ref().map(|n| *n.result.governing_result());
        let [z0, y0, z1, y1] = row.hands_m;
        write!(
            b,
            "<tr data-task=\"{}\" data-z=\"{}\"><td><a href=\"#subject-{}\">{}</a></td><td>{:.1}</td><td>{:.2}</td><td>{:.3}, {:.3}</td><td>{:.3}, {:.3}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"{}\">{}</td><td>{}</td><td>{:.0}</td></tr>",
            escape(&row.task),
            row.z.map_or("null".into(), |v| js(v, 4)),
            escape(&row.task),
            escape(&row.task),
            row.box_weight_n,
            row.duration_s,
            z0,
            y0,
            z1,
            y1,
            num(row.z, 3),
            num(row.percentile, 1),
            num(row.capable_percent, 1),
            escape(if row.status == RowStatus::Found { &row.limiting } else { row.status.name() }),
            num(g.map(|g| g.rwl_kg), 1),
            g.map_or("", |g| li_class(g.lifting_index)),
            num(g.map(|g| g.lifting_index), 2),
            row.solves,
            row.time_ms
        )
        .unwrap();
    }
    b.push_str("</tbody></table><p class=\"note\">z*: the smallest strength z-score at which the subject's lift is possible; capable: the share of the population at least that strong. NIOSH: the revised lifting equation for the same task (governing end).</p></section>");
    b.push_str("<section><h2>Study figures</h2>");
    b.push_str(&figures_html(&r.figures));
    b.push_str("</section><section><h2>Each subject</h2>");
    for s in &r.subjects {
        write!(
            b,
            "<details id=\"subject-{}\"><summary>{}: z* = {} ({}th percentile), limiting {}</summary>{}</details>",
            escape(&s.row.task),
            escape(&s.row.task),
            num(s.row.z, 3),
            num(s.row.percentile, 1),
            escape(&s.row.limiting),
            if s.figures.is_empty() {
                "<p class=\"note\">No figures (no prediction was written for this task).</p>".to_string()
            } else {
                figures_html(&s.figures)
            }
        )
        .unwrap();
    }
    b.push_str("</section>");
    let script = "document.documentElement.setAttribute('data-js-ready', '1');";
    Ok(page(&r.title, &b, script))
}
