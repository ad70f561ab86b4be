//! A report a safety engineer can read: one self-contained HTML file (inline CSS, inline SVG, a
//! little vanilla JavaScript; no network, no external scripts or fonts) with the task, dynlift's
//! answer in one line, the predicted lift animated (box, ground reaction at the ZMP, foot support
//! region; play/pause and a scrubber), the figures, each joint's own required z, the revised NIOSH
//! lifting equation for the same task beside dynlift's answer, and the solver's status and
//! timings. A study report has the table of all subjects and each subject's figures.
//!
//! The generators take plain data ([`PredictionReport`], [`StudyReport`]); reading result
//! directories is `crate::files::result_dir`. The key numbers are also written as `data-*`
//! attributes (`#answer`, `#niosh`) so that tools and tests can read them from the DOM.

use crate::dynamics::body_series::BodySeries;
use crate::dynamics::BodyPoints;
use crate::files::result_dir::{LimitSpanRecord, ResultDir, StudyDir};
use crate::files::results::columns;
use crate::lifting::Task;
use crate::niosh::{LiftEnd, NioshOriginDestination, NioshResult};
use crate::percentile::study::StudyRow;
use crate::percentile::CapableResult;
use crate::{Error, Result};
use std::fmt::Write as _;

/// One frame of the animation: the body's points, the ground reaction and the ZMP.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnimationFrame {
    /// Time, s.
    pub t_s: f64,
    /// Joint and landmark positions, `[z, y]`, m.
    pub points: BodyPoints,
    /// Ground reaction on the feet, `[horizontal, vertical]`, N.
    pub grf_n: [f64; 2],
    /// Zero-moment point, forward of the ankle, m.
    pub zmp_m: f64,
}

/// A strength limit that binds over a span of the lift.
#[derive(Clone, Debug, PartialEq)]
pub struct LimitSpan {
    /// Anatomical direction, e.g. "hip extension".
    pub direction: String,
    /// Start and end of the span, s.
    pub start_s: f64,
    /// End of the span, s.
    pub end_s: f64,
}

/// dynlift's answer for a task.
#[derive(Clone, Debug, PartialEq)]
pub struct Answer {
    /// The search's status word ("found", "feasible_at_lower_bound",
    /// "infeasible_at_upper_bound", "failed"; "prediction" for a single prediction).
    pub status: String,
    /// Required strength z-score z* (for a single prediction: its z).
    pub z: Option<f64>,
    /// Percentile of z*, %.
    pub percentile: Option<f64>,
    /// Share of the population at or above z*, %.
    pub capable_percent: Option<f64>,
    /// Strength limits binding at z*.
    pub limiting: Vec<LimitSpan>,
    /// Each strength-limited joint's own required z (the others unlimited); empty if not run.
    pub per_joint: Vec<(String, Option<f64>)>,
}

impl Answer {
    /// The limiting direction: the binding limit with the longest total span (as in the study
    /// table), or "none".
    pub fn limiting_direction(&self) -> String {
        let mut totals: Vec<(&str, f64)> = Vec::new();
        for a in &self.limiting {
            let d = a.end_s - a.start_s;
            match totals.iter_mut().find(|(n, _)| *n == a.direction) {
                Some(t) => t.1 += d,
                None => totals.push((&a.direction, d)),
            }
        }
        totals
            .into_iter()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map_or_else(|| "none".to_string(), |t| t.0.to_string())
    }
}

/// The solver's status and timings.
#[derive(Clone, Debug, PartialEq)]
pub struct SolverInfo {
    /// dynlift's verdict on the motion at z* ("feasible", "infeasible", …).
    pub status: String,
    /// The backend's own word.
    pub solver_status: String,
    /// Backend name.
    pub backend: String,
    /// Iterations of the final solve.
    pub iterations: usize,
    /// Wall time of the final solve, s.
    pub solve_time_s: f64,
    /// Design variables and constraint rows.
    pub n_vars: usize,
    /// Constraint rows.
    pub n_cons: usize,
    /// Effort integral of the motion, s.
    pub effort: f64,
    /// Largest violation per constraint family (our check).
    pub violations: Vec<(String, f64)>,
    /// Search method, solves and total time, s (absent for a single prediction).
    pub search: Option<(String, usize, f64)>,
    /// A strength surface was evaluated outside its valid range.
    pub strength_out_of_range: bool,
}

/// Everything one prediction's report shows.
#[derive(Clone, Debug)]
pub struct PredictionReport {
    /// The task (inputs table, NIOSH inputs, box size).
    pub task: Task,
    /// dynlift's answer.
    pub answer: Answer,
    /// The NIOSH lifting equation for the same task, if it could be evaluated.
    pub niosh: Option<NioshOriginDestination>,
    /// Animation frames (at least 2).
    pub frames: Vec<AnimationFrame>,
    /// Foot support region, heel and toe, forward of the ankle, m.
    pub fsr_m: (f64, f64),
    /// Body weight, N (scales the ground-reaction arrow).
    pub body_weight_n: f64,
    /// Figures: caption and SVG text (inlined).
    pub figures: Vec<(String, String)>,
    /// Solver status and timings.
    pub solver: SolverInfo,
    /// Percent capable by population (women and men of the subject's age group), when the
    /// report was made from a task; `None` for a result directory read back.
    pub capable: Option<CapableResult>,
}

/// Caption of a prediction figure by file stem.
fn caption(stem: &str) -> String {
    match stem {
        "stick" => "Stick-figure snapshots of the predicted lift",
        "angles" => "Joint angles (anatomical, degrees)",
        "torques" => {
            "Joint torques against the dynamic and static strength limits (active limits shaded)"
        }
        "grf" => "Ground reaction force and zero-moment point",
        s => s,
    }
    .to_string()
}

impl PredictionReport {
    /// Assemble a report from a result directory read back (`summary.json`, CSVs, figures)
    /// and the body at each of its motion samples ([`crate::dynamics::body_series`] of
    /// `r.motion`'s joint positions).
    pub fn from_result_dir(r: &ResultDir, body: &BodySeries) -> Result<PredictionReport> {
        let src = r.dir.join("summary.json").display().to_string();
        if body.points.len() != r.motion.time_s.len() {
            return Err(Error::input(
                "body series",
                "points",
                format!(
                    "{} samples; expected {}, one per motion sample of {}",
                    body.points.len(),
                    r.motion.time_s.len(),
                    r.dir.display()
                ),
            ));
        }
        let p = &r.summary.prediction;
        let spans = |v: &[LimitSpanRecord]| -> Vec<LimitSpan> {
            v.iter()
                .map(|l| LimitSpan {
                    direction: l.direction.clone(),
                    start_s: l.start_s,
                    end_s: l.end_s,
                })
                .collect()
        };
        let search_record = r.summary.extra.as_ref();
        let answer = match search_record.filter(|e| e.is_percentile_search()) {
            Some(e) => Answer {
                status: e
                    .status
                    .as_ref()
                    .map(|s| s.kind.clone())
                    .ok_or_else(|| Error::input(&src, "extra.status", "missing"))?,
                z: e.z,
                percentile: e.percentile,
                capable_percent: e.capable_percent,
                limiting: spans(&e.limiting),
                per_joint: e.per_joint.iter().map(|j| (j.joint.clone(), j.z)).collect(),
            },
            None => {
                let z = Some(p.z);
                Answer {
                    status: "prediction".into(),
                    z,
                    percentile: z.map(crate::strength::percentile_from_z),
                    capable_percent: z.map(|z| 100.0 - crate::strength::percentile_from_z(z)),
                    limiting: spans(&p.active_limits),
                    per_joint: Vec::new(),
                }
            }
        };
        let search = search_record.and_then(|e| Some((e.method.clone()?, e.solves?, e.time_s?)));
        let solver = SolverInfo {
            status: p.status.kind.clone(),
            solver_status: p.solver_status.clone(),
            backend: p.backend.clone(),
            iterations: p.iterations,
            solve_time_s: p.solve_time_s,
            n_vars: p.n_vars,
            n_cons: p.n_cons,
            effort: p.effort,
            violations: p.violations.clone(),
            search,
            strength_out_of_range: p.strength_out_of_range,
        };
        let gsrc = r.dir.join("ground.csv").display().to_string();
        let col = |name: &str| {
            r.ground
                .column(name)
                .ok_or_else(|| Error::input(&gsrc, name, "column missing"))
        };
        let (gt, gh, gv, zmp) = (
            col(columns::TIME)?,
            col(columns::GRF_HORIZONTAL)?,
            col(columns::GRF_VERTICAL)?,
            col(columns::ZMP)?,
        );
        let (heel, toe) = (col(columns::FSR_HEEL)?, col(columns::FSR_TOE)?);
        let fsr_m = (
            heel.first().copied().unwrap_or(0.0),
            toe.first().copied().unwrap_or(0.0),
        );
        let frames = frames_from(&r.motion.time_s, &body.points, &gt, &gh, &gv, &zmp);
        let niosh = crate::niosh::task::niosh_for_task(&r.task).ok();
        Ok(PredictionReport {
            task: r.task.clone(),
            answer,
            niosh,
            frames,
            fsr_m,
            body_weight_n: body.body_weight_n,
            figures: r
                .figures
                .iter()
                .map(|(s, svg)| (caption(s), svg.clone()))
                .collect(),
            solver,
            capable: None,
        })
    }
}

/// Frames of the motion samples, with the ground reaction of the ground sample nearest in time.
fn frames_from(
    t: &[f64],
    points: &[BodyPoints],
    gt: &[f64],
    gh: &[f64],
    gv: &[f64],
    zmp: &[f64],
) -> Vec<AnimationFrame> {
    t.iter()
        .zip(points)
        .map(|(&t, p)| {
            let k = (0..gt.len())
                .min_by(|&a, &b| (gt[a] - t).abs().total_cmp(&(gt[b] - t).abs()))
                .unwrap_or(0);
            let g = |v: &[f64]| v.get(k).copied().unwrap_or(f64::NAN);
            AnimationFrame {
                t_s: t,
                points: *p,
                grf_n: [g(gh), g(gv)],
                zmp_m: g(zmp),
            }
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// HTML helpers

/// Escape text for HTML content and attribute values.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

fn num(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(v) if v.is_finite() => format!("{v:.digits$}"),
        Some(v) if v.is_infinite() => "∞".into(),
        _ => "—".into(),
    }
}

/// A JSON number for embedding (non-finite → null).
fn js(v: f64, digits: usize) -> String {
    if v.is_finite() {
        let s = format!("{v:.digits$}");
        if s.starts_with("-0") && s.trim_start_matches(['-', '0', '.']).is_empty() {
            "0".into()
        } else {
            s
        }
    } else {
        "null".into()
    }
}

/// An SVG figure for inlining: from its `<svg` on, and nothing executable.
fn inline_svg(svg: &str) -> Option<&str> {
    let start = svg.find("<svg")?;
    let body = &svg[start..];
    let lower = body.to_ascii_lowercase();
    if lower.contains("<script")
        || lower.contains("<foreignobject")
        || lower.contains("javascript:")
    {
        return None;
    }
    Some(body)
}

const CSS: &str = r#"
:root { --ink:#1d1d1f; --muted:#5a5a60; --line:#d8d8de; --accent:#0072b2; --warn:#d55e00; --ok:#009e73; }
* { box-sizing: border-box; }
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif; color: var(--ink); margin: 0; padding: 0 1.5rem 3rem; max-width: 1200px; margin: auto; line-height: 1.4; }
h1 { font-size: 1.6rem; margin: 1.2rem 0 0.2rem; }
h2 { font-size: 1.2rem; margin: 2rem 0 0.6rem; border-bottom: 1px solid var(--line); padding-bottom: 0.2rem; }
h3 { font-size: 1rem; margin: 1rem 0 0.4rem; }
.sub { color: var(--muted); margin: 0; }
.answer { font-size: 1.25rem; background: #eef5fb; border-left: 6px solid var(--accent); padding: 0.8rem 1rem; margin: 1rem 0; }
.answer.bad { background: #fbefe8; border-color: var(--warn); }
.cols { display: grid; grid-template-columns: 1fr 1fr; gap: 1.5rem; }
@media (max-width: 800px) { .cols { grid-template-columns: 1fr; } }
.card { border: 1px solid var(--line); border-radius: 6px; padding: 0.6rem 1rem; }
table { border-collapse: collapse; font-size: 0.9rem; }
th, td { padding: 0.25rem 0.6rem; border-bottom: 1px solid var(--line); text-align: right; }
th:first-child, td:first-child { text-align: left; }
th { background: #f4f4f6; font-weight: 600; }
tr.max td { font-weight: 700; }
.big { font-size: 1.6rem; font-weight: 700; }
.li-high { color: var(--warn); }
.li-ok { color: var(--ok); }
figure { margin: 1rem 0; }
figure svg { width: 100%; height: auto; display: block; }
figcaption { color: var(--muted); font-size: 0.9rem; }
#anim-svg { width: 100%; max-width: 760px; height: auto; max-height: min(70vh, 600px); border: 1px solid var(--line); border-radius: 6px; background: #fff; display: block; }
.controls { display: flex; gap: 0.8rem; align-items: center; margin: 0.5rem 0; max-width: 760px; }
.controls input[type=range] { flex: 1; }
.controls button { font-size: 1rem; padding: 0.3rem 1rem; min-width: 6rem; }
.legend { color: var(--muted); font-size: 0.85rem; }
.legend span { display: inline-block; margin-right: 1rem; }
.sw { display: inline-block; width: 1.2em; height: 0.25em; vertical-align: middle; margin-right: 0.3em; }
.note { color: var(--muted); font-size: 0.85rem; }
details { margin: 0.4rem 0; border: 1px solid var(--line); border-radius: 6px; padding: 0.3rem 0.8rem; }
summary { cursor: pointer; font-weight: 600; }
code { background: #f4f4f6; padding: 0 0.2em; border-radius: 3px; }
"#;

fn page(title: &str, body: &str, script: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<meta name=\"generator\" content=\"dynlift {}\">\n<title>{}</title>\n<style>{CSS}</style>\n</head>\n<body>\n<script>window.addEventListener('error', function (e) {{ document.documentElement.setAttribute('data-js-error', String(e.message)); }});</script>\n{body}\n<footer class=\"note\"><p>Generated by dynlift {} (Xiang et al. 2019, Multibody Syst Dyn 46:63–76). This file is self-contained: no network access, no external scripts or fonts.</p></footer>\n<script>{script}</script>\n</body>\n</html>\n",
        env!("CARGO_PKG_VERSION"),
        escape(title),
        env!("CARGO_PKG_VERSION"),
    )
}

fn answer_sentence(a: &Answer) -> (String, bool) {
    let lim = a.limiting_direction();
    match (a.status.as_str(), a.z) {
        ("found", Some(z)) => (
            format!(
                "This lift needs the <b>{}th</b> strength percentile (z = <b>{}</b>): <b>{} %</b> of the population can do it; limiting: <b>{}</b>.",
                num(a.percentile, 1),
                num(Some(z), 2),
                num(a.capable_percent, 1),
                escape(&lim)
            ),
            false,
        ),
        ("feasible_at_lower_bound", Some(z)) => (
            format!(
                "Feasible already at the search's lowest strength, z = {} ({}th percentile): practically everyone can do this lift.",
                num(Some(z), 2),
                num(a.percentile, 2)
            ),
            false,
        ),
        ("infeasible_at_upper_bound", _) => (
            format!(
                "No strength percentile within the search range makes this lift possible (blocking: {}).",
                escape(&lim)
            ),
            true,
        ),
        ("prediction", Some(z)) => (
            format!(
                "Predicted lift at z = <b>{}</b> ({}th strength percentile; {} % of the population is at least this strong); limiting: <b>{}</b>.",
                num(Some(z), 2),
                num(a.percentile, 1),
                num(a.capable_percent, 1),
                escape(&lim)
            ),
            false,
        ),
        (s, _) => (format!("The search did not find an answer ({}).", escape(s)), true),
    }
}

fn task_table(t: &Task) -> String {
    let mut s = String::from("<table id=\"task-inputs\"><tbody>");
    let row = |s: &mut String, k: &str, v: String| {
        write!(s, "<tr><td>{}</td><td>{}</td></tr>", escape(k), v).unwrap();
    };
    row(&mut s, "Task", escape(&t.name));
    if !t.description.is_empty() {
        row(&mut s, "Description", escape(&t.description));
    }
    row(
        &mut s,
        "Worker",
        format!(
            "{:?}, stature {:.3} m, mass {:.1} kg",
            t.subject.sex, t.subject.stature_m, t.subject.mass_kg
        ),
    );
    row(
        &mut s,
        "Box",
        format!(
            "{:.1} N ({:.1} kg), depth {:.2} m",
            t.box_.weight_n,
            t.box_mass_kg(),
            t.box_.depth_m
        ),
    );
    row(&mut s, "Duration", format!("{:.2} s", t.lift.duration_s));
    let h = |p: &crate::lifting::HandPosition| {
        format!(
            "{:.3} m forward of the ankle, {:.3} m above the floor",
            p.z_m, p.y_m
        )
    };
    row(&mut s, "Hands at start", h(&t.lift.hand_start));
    row(&mut s, "Hands at end", h(&t.lift.hand_end));
    row(&mut s, "Postures tracked", escape(&t.postures.source));
    row(&mut s, "Strength database", escape(&t.strength.database));
    let n = &t.niosh;
    row(
        &mut s,
        "Work organisation (NIOSH)",
        format!(
            "{} lifts/min, {:?} work duration, {:?} coupling, asymmetry {}°",
            n.frequency_lifts_per_min, n.work_duration, n.coupling, n.asymmetry_deg
        ),
    );
    let o = &t.optimisation;
    row(
        &mut s,
        "Optimisation",
        format!(
            "{:?} formulation, {} backend, {} control points, {} grid points",
            o.formulation, o.backend, o.control_points, o.grid_points
        ),
    );
    s.push_str("</tbody></table>");
    s
}

fn li_class(li: f64) -> &'static str {
    if li > 1.0 {
        "li-high"
    } else {
        "li-ok"
    }
}

fn niosh_block(task: &Task, n: &Option<NioshOriginDestination>) -> String {
    let Some(n) = n else {
        return "<p>The NIOSH equation could not be evaluated for this task.</p>".into();
    };
    let g = n.governing_result();
    let input = crate::niosh::task::niosh_task(task);
    let travel = (input.destination.vertical_cm - input.origin.vertical_cm).abs();
    let mut s = format!(
        "<div id=\"niosh\" data-rwl-kg=\"{}\" data-li=\"{}\" data-governing=\"{}\">",
        js(g.rwl_kg, 4),
        js(g.lifting_index, 4),
        match n.governing {
            LiftEnd::Origin => "origin",
            LiftEnd::Destination => "destination",
        }
    );
    write!(
        s,
        "<p>Recommended weight limit <span class=\"big\">{} kg</span> for a {:.1} kg load: lifting index <span class=\"big {}\">{}</span> (at the {}).</p>",
        num(Some(g.rwl_kg), 1),
        input.load_kg,
        li_class(g.lifting_index),
        num(Some(g.lifting_index), 2),
        match n.governing {
            LiftEnd::Origin => "origin",
            LiftEnd::Destination => "destination",
        }
    )
    .unwrap();
    s.push_str("<table><thead><tr><th></th><th>H cm</th><th>V cm</th><th>D cm</th><th>HM</th><th>VM</th><th>DM</th><th>AM</th><th>FM</th><th>CM</th><th>RWL kg</th><th>LI</th></tr></thead><tbody>");
    let row = |s: &mut String, name: &str, loc: &crate::niosh::HandLocation, r: &NioshResult| {
        write!(
            s,
            "<tr><td>{name}</td><td>{:.1}</td><td>{:.1}</td><td>{:.1}</td><td>{:.3}</td><td>{:.3}</td><td>{:.3}</td><td>{:.3}</td><td>{:.3}</td><td>{:.3}</td><td>{}</td><td class=\"{}\">{}</td></tr>",
            loc.horizontal_cm, loc.vertical_cm, travel, r.hm, r.vm, r.dm, r.am, r.fm, r.cm,
            num(Some(r.rwl_kg), 2), li_class(r.lifting_index), num(Some(r.lifting_index), 2)
        )
        .unwrap();
    };
    row(&mut s, "origin", &input.origin, &n.origin);
    row(&mut s, "destination", &input.destination, &n.destination);
    write!(
        s,
        "</tbody></table><p class=\"note\">RWL = 23 kg · HM · VM · DM · AM · FM · CM (Waters et al. 1993). H is measured from the midpoint between the ankles, which is dynlift's ankle point; V is the hand height, D the vertical travel. Frequency {} lifts/min, {:?} work duration, {:?} coupling (task fields <code>[niosh]</code>; defaults 1/min, short, fair). LI &gt; 1: an increased risk of lifting-related low-back pain for some workers.</p></div>",
        input.frequency_lifts_per_min, input.work_duration, input.coupling
    )
    .unwrap();
    s
}

/// The share of each population able to do the lift (3DSSPP's percent capable), with each
/// joint's own share, as computed by `percentile::capable`.
fn capable_table(c: &CapableResult) -> String {
    let joints: Vec<&str> = c
        .populations
        .first()
        .map(|p| p.joints.iter().map(|j| j.joint.as_str()).collect())
        .unwrap_or_default();
    let mut s = String::from("<h3>Percent capable by population</h3><table id=\"capable\"><thead><tr><th>population (database)</th><th>z*</th><th>capable %</th>");
    for j in &joints {
        write!(s, "<th>{} only</th>", escape(j)).unwrap();
    }
    s.push_str("</tr></thead><tbody>");
    for p in &c.populations {
        write!(
            s,
            "<tr data-database=\"{}\" data-capable=\"{}\"><td>{}</td><td>{}</td><td>{}</td>",
            escape(&p.used.database),
            p.capable_percent.map_or("null".into(), |v| js(v, 3)),
            escape(&p.used.label),
            num(p.z, 2),
            num(p.capable_percent, 1)
        )
        .unwrap();
        for j in &p.joints {
            write!(s, "<td>{}</td>", num(j.capable_percent, 1)).unwrap();
        }
        s.push_str("</tr>");
    }
    s.push_str("</tbody></table><p class=\"note\">Each population's share is 100·(1 − Φ(z*)) with z* the lift's required z against that population's strength database, scaled to this subject's body size (data/strength/README.md); a joint's own share has only that joint's strength limited.</p>");
    s
}

fn per_joint_table(a: &Answer) -> String {
    if a.per_joint.is_empty() {
        return "<p class=\"note\">Not computed (run the percentile search with per-joint requirements).</p>".into();
    }
    let max = a
        .per_joint
        .iter()
        .filter_map(|j| j.1)
        .fold(f64::NEG_INFINITY, f64::max);
    let mut s = String::from("<table id=\"per-joint\"><thead><tr><th>joint</th><th>own required z</th><th>percentile</th></tr></thead><tbody>");
    for (j, z) in &a.per_joint {
        write!(
            s,
            "<tr{} data-joint=\"{}\" data-z=\"{}\"><td>{}</td><td>{}</td><td>{}</td></tr>",
            if *z == Some(max) {
                " class=\"max\""
            } else {
                ""
            },
            escape(j),
            z.map_or("null".into(), |z| js(z, 4)),
            escape(j),
            num(*z, 2),
            num(z.map(crate::strength::percentile_from_z), 1)
        )
        .unwrap();
    }
    write!(
        s,
        "</tbody></table><p class=\"note\">Each joint's own required z: the smallest strength at which the lift is possible when only that joint's strength limit is enforced. The whole-body z* = {} is at least the largest of them, because all limits hold at once.</p>",
        num(a.z, 2)
    )
    .unwrap();
    s
}

fn solver_table(s: &SolverInfo) -> String {
    let mut o = String::from("<table id=\"solver\"><tbody>");
    let row = |o: &mut String, k: &str, v: String| {
        write!(o, "<tr><td>{k}</td><td>{v}</td></tr>").unwrap();
    };
    row(&mut o, "Motion at z*", escape(&s.status));
    row(
        &mut o,
        "Final solve",
        format!(
            "{} backend: {}; {} iterations, {:.1} ms; {} variables, {} constraints",
            escape(&s.backend),
            escape(&s.solver_status),
            s.iterations,
            s.solve_time_s * 1e3,
            s.n_vars,
            s.n_cons
        ),
    );
    if let Some((m, n, t)) = &s.search {
        row(
            &mut o,
            "Percentile search",
            format!(
                "method {}, {} solves, {:.0} ms in total",
                escape(m),
                n,
                t * 1e3
            ),
        );
    }
    row(&mut o, "Effort integral", format!("{:.4} s", s.effort));
    let v: Vec<String> = s
        .violations
        .iter()
        .map(|(f, v)| format!("{} {v:.1e}", escape(f)))
        .collect();
    row(&mut o, "Largest violation per family", v.join(", "));
    if s.strength_out_of_range {
        row(
            &mut o,
            "Note",
            "a strength surface was evaluated outside its valid range (clamped)".into(),
        );
    }
    o.push_str("</tbody></table>");
    o
}

fn figures_html(figs: &[(String, String)]) -> String {
    let mut s = String::new();
    for (cap, svg) in figs {
        if let Some(svg) = inline_svg(svg) {
            write!(
                s,
                "<figure>{svg}<figcaption>{}</figcaption></figure>",
                escape(cap)
            )
            .unwrap();
        }
    }
    s
}

/// The animation's data as JSON: times, points per frame (hip, shoulder, elbow, hand, knee,
/// ankle, mtp, toe, heel as z,y pairs), GRF, ZMP, FSR, box depth, body weight.
fn animation_json(r: &PredictionReport) -> String {
    let mut s = String::from("{\"t\":[");
    let frames = &r.frames;
    s.push_str(
        &frames
            .iter()
            .map(|f| js(f.t_s, 4))
            .collect::<Vec<_>>()
            .join(","),
    );
    s.push_str("],\"p\":[");
    let pts = frames
        .iter()
        .map(|f| {
            let b = &f.points;
            let v: Vec<String> = [
                b.hip, b.shoulder, b.elbow, b.hand, b.knee, b.ankle, b.mtp, b.toe, b.heel,
            ]
            .iter()
            .flat_map(|p| [js(p[0], 4), js(p[1], 4)])
            .collect();
            format!("[{}]", v.join(","))
        })
        .collect::<Vec<_>>()
        .join(",");
    s.push_str(&pts);
    s.push_str("],\"grf\":[");
    s.push_str(
        &frames
            .iter()
            .map(|f| format!("[{},{}]", js(f.grf_n[0], 1), js(f.grf_n[1], 1)))
            .collect::<Vec<_>>()
            .join(","),
    );
    s.push_str("],\"zmp\":[");
    s.push_str(
        &frames
            .iter()
            .map(|f| js(f.zmp_m, 4))
            .collect::<Vec<_>>()
            .join(","),
    );
    write!(
        s,
        "],\"fsr\":[{},{}],\"box\":{},\"bw\":{}}}",
        js(r.fsr_m.0, 4),
        js(r.fsr_m.1, 4),
        js(r.task.box_.depth_m, 4),
        js(r.body_weight_n, 1)
    )
    .unwrap();
    s
}

/// The world box the animation shows: every point, the box and the GRF arrow, with a margin;
/// `(z_min, y_min, z_max, y_max)`, m.
fn animation_bounds(r: &PredictionReport) -> (f64, f64, f64, f64) {
    let (mut z0, mut y0, mut z1, mut y1) = (r.fsr_m.0.min(-0.2), 0.0f64, r.fsr_m.1, 1.0f64);
    let d = r.task.box_.depth_m;
    let scale = 0.5 / r.body_weight_n.max(1.0);
    for f in &r.frames {
        let b = &f.points;
        for p in [
            b.hip, b.shoulder, b.elbow, b.hand, b.knee, b.ankle, b.mtp, b.toe, b.heel,
        ] {
            if p[0].is_finite() && p[1].is_finite() {
                z0 = z0.min(p[0]);
                z1 = z1.max(p[0]);
                y0 = y0.min(p[1]);
                y1 = y1.max(p[1]);
            }
        }
        // Box around the hand, head above the shoulder.
        z0 = z0.min(b.hand[0] - d / 2.0);
        z1 = z1.max(b.hand[0] + d / 2.0);
        y1 = y1.max(b.hand[1] + d).max(b.shoulder[1] + 0.3);
        if f.grf_n[0].is_finite() && f.grf_n[1].is_finite() {
            let tip = f.zmp_m + scale * f.grf_n[0];
            z0 = z0.min(tip);
            z1 = z1.max(tip);
            y1 = y1.max(scale * f.grf_n[1]);
        }
    }
    let m = 0.15;
    (z0 - m, y0 - 0.05, z1 + m, y1 + m)
}

const ANIMATION_JS: &str = r#"
(function () {
  var D = JSON.parse(document.getElementById('anim-data').textContent);
  var n = D.t.length, cur = 0, playing = false, timer = null, playT = 0, advanced = 0;
  var root = document.getElementById('anim');
  var btn = document.getElementById('play'), scrub = document.getElementById('scrub');
  var readout = document.getElementById('time');
  function el(id) { return document.getElementById(id); }
  function P(k, j) { return [D.p[k][2 * j], -D.p[k][2 * j + 1]]; }
  function pts(k, idx) { return idx.map(function (j) { var p = P(k, j); return p[0].toFixed(4) + ',' + p[1].toFixed(4); }).join(' '); }
  function draw(k) {
    cur = k;
    el('trunk').setAttribute('points', pts(k, [0, 1]));
    el('arm').setAttribute('points', pts(k, [1, 2, 3]));
    el('leg').setAttribute('points', pts(k, [0, 4, 5, 6, 7]));
    el('foot').setAttribute('points', pts(k, [5, 8, 6]));
    var hip = P(k, 0), sh = P(k, 1), dz = sh[0] - hip[0], dy = sh[1] - hip[1], L = Math.sqrt(dz * dz + dy * dy) || 1;
    el('head').setAttribute('cx', (sh[0] + 0.13 * dz / L).toFixed(4));
    el('head').setAttribute('cy', (sh[1] + 0.13 * dy / L).toFixed(4));
    var h = P(k, 3), d = D.box;
    el('box').setAttribute('x', (h[0] - d / 2).toFixed(4));
    el('box').setAttribute('y', (h[1] - d).toFixed(4));
    var z = D.zmp[k], g = D.grf[k], s = 0.5 / D.bw;
    if (z !== null && g[0] !== null && g[1] !== null) {
      el('grf').setAttribute('x1', z.toFixed(4)); el('grf').setAttribute('y1', '0');
      el('grf').setAttribute('x2', (z + s * g[0]).toFixed(4)); el('grf').setAttribute('y2', (-s * g[1]).toFixed(4));
      el('zmp').setAttribute('cx', z.toFixed(4));
    }
    readout.textContent = 't = ' + D.t[k].toFixed(2) + ' s';
    scrub.value = String(k);
    root.setAttribute('data-frame', String(k));
  }
  function nearest(t) {
    var k = 0; while (k < n - 1 && D.t[k + 1] <= t) { k++; } return k;
  }
  function tick() {
    playT += 0.033;
    var T = D.t[n - 1];
    if (playT > T + 0.3) { playT = 0; }
    var k = nearest(Math.min(playT, T));
    if (k !== cur) { advanced++; root.setAttribute('data-frames-advanced', String(advanced)); }
    draw(k);
  }
  function play() { if (playing) return; playing = true; playT = D.t[cur]; btn.textContent = 'Pause'; root.setAttribute('data-playing', '1'); timer = setInterval(tick, 33); }
  function pause() { playing = false; btn.textContent = 'Play'; root.setAttribute('data-playing', '0'); if (timer) { clearInterval(timer); timer = null; } }
  btn.addEventListener('click', function () { if (playing) pause(); else play(); });
  scrub.addEventListener('input', function () { pause(); draw(parseInt(scrub.value, 10)); });
  scrub.max = String(n - 1);
  draw(0);
  root.setAttribute('data-frame-count', String(n));
  root.setAttribute('data-frames-advanced', '0');
  if (location.hash === '#autoplay') play();
  document.documentElement.setAttribute('data-js-ready', '1');
})();
"#;

fn animation_html(r: &PredictionReport) -> String {
    let (z0, y0, z1, y1) = animation_bounds(r);
    let (w, h) = (z1 - z0, y1 - y0);
    let d = r.task.box_.depth_m;
    format!(
        r##"<div id="anim" data-frame="0">
<svg id="anim-svg" viewBox="{:.4} {:.4} {:.4} {:.4}" xmlns="http://www.w3.org/2000/svg" role="img" aria-label="Animated stick figure of the predicted lift">
<defs><marker id="arrowhead" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="5" markerHeight="5" orient="auto-start-reverse"><path d="M0,0 L10,5 L0,10 z" fill="#d55e00"/></marker></defs>
<line x1="{:.4}" y1="0" x2="{:.4}" y2="0" stroke="#785f46" stroke-width="0.012"/>
<line id="fsr" x1="{:.4}" y1="0.008" x2="{:.4}" y2="0.008" stroke="#009e73" stroke-width="0.016"/>
<rect id="box" x="0" y="0" width="{d:.4}" height="{d:.4}" fill="#e69f00" fill-opacity="0.35" stroke="#a86f00" stroke-width="0.008"/>
<polyline id="leg" fill="none" stroke="#1d1d1f" stroke-width="0.03" stroke-linecap="round" stroke-linejoin="round"/>
<polyline id="foot" fill="none" stroke="#1d1d1f" stroke-width="0.02" stroke-linejoin="round"/>
<polyline id="trunk" fill="none" stroke="#1d1d1f" stroke-width="0.045" stroke-linecap="round"/>
<polyline id="arm" fill="none" stroke="#0072b2" stroke-width="0.025" stroke-linecap="round" stroke-linejoin="round"/>
<circle id="head" r="0.1" fill="#fff" stroke="#1d1d1f" stroke-width="0.02"/>
<line id="grf" stroke="#d55e00" stroke-width="0.015" marker-end="url(#arrowhead)"/>
<circle id="zmp" cy="0" r="0.018" fill="#d55e00"/>
</svg>
<div class="controls"><button id="play" type="button">Play</button><input id="scrub" type="range" min="0" max="0" step="1" value="0" aria-label="time"><span id="time">t = 0.00 s</span></div>
<p class="legend"><span><i class="sw" style="background:#1d1d1f"></i>body</span><span><i class="sw" style="background:#0072b2"></i>arms</span><span><i class="sw" style="background:#e69f00"></i>box ({d:.2} m, on the hands)</span><span><i class="sw" style="background:#d55e00"></i>ground reaction at the ZMP (0.5 m = body weight)</span><span><i class="sw" style="background:#009e73"></i>foot support region</span></p>
<script type="application/json" id="anim-data">{}</script>
</div>"##,
        z0,
        -y1,
        w,
        h,
        z0,
        z1,
        r.fsr_m.0,
        r.fsr_m.1,
        animation_json(r)
    )
}

/// The HTML report of one prediction (see the module documentation).
pub fn prediction_html(r: &PredictionReport) -> Result<String> {
    if r.frames.len() < 2 {
        return Err(Error::input(
            "report",
            "frames",
            "the motion has fewer than 2 samples: nothing to animate",
        ));
    }
    let a = &r.answer;
    let (sentence, bad) = answer_sentence(a);
    let mut b = String::new();
    write!(
        b,
        "<header><h1>Lifting report: {}</h1><p class=\"sub\">{}</p></header>",
        escape(&r.task.name),
        escape(&r.task.description)
    )
    .unwrap();
    write!(
        b,
        "<p id=\"answer\" class=\"answer{}\" data-status=\"{}\" data-z=\"{}\" data-percentile=\"{}\" data-capable=\"{}\" data-limiting=\"{}\">{}</p>",
        if bad { " bad" } else { "" },
        escape(&a.status),
        a.z.map_or("null".into(), |v| js(v, 4)),
        a.percentile.map_or("null".into(), |v| js(v, 3)),
        a.capable_percent.map_or("null".into(), |v| js(v, 3)),
        escape(&a.limiting_direction()),
        sentence
    )
    .unwrap();
    b.push_str("<div class=\"cols\"><section class=\"card\"><h2>dynlift: dynamic strength</h2>");
    write!(
        b,
        "<p id=\"population\" data-database=\"{}\">Strength against: {}.</p>",
        escape(&r.task.population_used().database),
        escape(&r.task.population_used().label)
    )
    .unwrap();
    write!(
        b,
        "<p>Required strength <span class=\"big\">z = {}</span> ({}th percentile): <span class=\"big\">{} %</span> of the population is strong enough.</p>",
        num(a.z, 2),
        num(a.percentile, 1),
        num(a.capable_percent, 1)
    )
    .unwrap();
    if a.limiting.is_empty() {
        b.push_str("<p>No strength limit binds.</p>");
    } else {
        b.push_str("<p>Binding strength limits at z*:</p><ul>");
        for l in &a.limiting {
            write!(
                b,
                "<li>{} from {:.2} s to {:.2} s</li>",
                escape(&l.direction),
                l.start_s,
                l.end_s
            )
            .unwrap();
        }
        b.push_str("</ul>");
    }
    if let Some(c) = &r.capable {
        b.push_str(&capable_table(c));
    }
    b.push_str("<p class=\"note\">The smallest strength (z-score of the population's joint strength) at which the predicted effort-optimal lift satisfies every joint's dynamic strength limit, balance (ZMP in the foot support region) and the hand positions.</p></section>");
    b.push_str("<section class=\"card\"><h2>NIOSH revised lifting equation</h2>");
    b.push_str(&niosh_block(&r.task, &r.niosh));
    b.push_str("</section></div>");
    b.push_str("<section><h2>The predicted lift</h2>");
    b.push_str(&animation_html(r));
    b.push_str("</section>");
    b.push_str("<section><h2>Each joint's required strength</h2>");
    b.push_str(&per_joint_table(a));
    b.push_str("</section>");
    b.push_str("<section><h2>Figures</h2>");
    b.push_str(&figures_html(&r.figures));
    b.push_str("</section>");
    b.push_str("<section><h2>Task inputs</h2>");
    b.push_str(&task_table(&r.task));
    b.push_str("</section><section><h2>Solver status and timings</h2>");
    b.push_str(&solver_table(&r.solver));
    b.push_str("</section>");
    Ok(page(
        &format!("dynlift report: {}", r.task.name),
        &b,
        ANIMATION_JS,
    ))
}

/// One subject of a study report.
#[derive(Clone, Debug)]
pub struct StudySubject {
    /// The study table's row.
    pub row: StudyRow,
    /// The NIOSH equation for the subject's task, if its task could be read.
    pub niosh: Option<NioshOriginDestination>,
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
                niosh: t
                    .as_ref()
                    .and_then(|t| crate::niosh::task::niosh_for_task(&t.task).ok()),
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
        let g = s.niosh.as_ref().map(|n| *n.governing_result());
        write!(
            b,
            "<tr data-task=\"{}\" data-z=\"{}\"><td><a href=\"#subject-{}\">{}</a></td><td>{:.1}</td><td>{:.2}</td><td>{:.3}, {:.3}</td><td>{:.3}, {:.3}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"{}\">{}</td><td>{}</td><td>{:.0}</td></tr>",
            escape(&row.task),
            row.z.map_or("null".into(), |v| js(v, 4)),
            escape(&row.task),
            escape(&row.task),
            row.box_weight_n,
            row.duration_s,
            row.hands_m[0],
            row.hands_m[1],
            row.hands_m[2],
            row.hands_m[3],
            num(row.z, 3),
            num(row.percentile, 1),
            num(row.capable_percent, 1),
            escape(if row.status == crate::percentile::study::RowStatus::Found { &row.limiting } else { row.status.name() }),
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
            num(s.row.z, 2),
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
