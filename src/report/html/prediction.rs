//! The report of one prediction: dynlift's answer, percent capable, NIOSH beside it, the
//! animation, each joint's own required z, the figures, the task's inputs and the solver.

use super::animation::{animation_html, AnimationFrame, ANIMATION_JS};
use super::page::{escape, figures_html, js, num, page};
use crate::dynamics::body_series::BodySeries;
use crate::dynamics::BodyPoints;
use crate::files::result_dir::{LimitSpanRecord, PredictionRecord, ResultDir};
use crate::files::results::columns;
use crate::lifting::Task;
use crate::niosh::task::TaskNiosh;
use crate::niosh::{LiftEnd, NioshResult};
use crate::percentile::CapableResult;
use crate::{Error, Result};
use std::fmt::Write as _;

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
    /// "infeasible_at_upper_bound", "failed"; "prediction" for a single prediction, and
    /// "prediction_infeasible" for one that fails dynlift's own check).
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
    pub per_joint: Vec<(String, Option<f64>, bool)>,
    /// The z the motion shown (animation and figures) was computed at; for a search it may lie
    /// just above z* (at z* itself the feasible set is a point).
    pub motion_z: Option<f64>,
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
    /// The final solve as the result directory records it: dynlift's verdict, the backend and
    /// its own word, iterations, time, problem size, effort, violations per family.
    pub prediction: PredictionRecord,
    /// Search method, solves and total time, s (absent for a single prediction).
    pub search: Option<(String, usize, f64)>,
}

/// Everything one prediction's report shows.
#[derive(Clone, Debug)]
pub struct PredictionReport {
    /// The task (inputs table, NIOSH inputs, box size).
    pub task: Task,
    /// dynlift's answer.
    pub answer: Answer,
    /// The NIOSH lifting equation for the same task, if it was evaluated (the caller's:
    /// [`crate::niosh::task::task_niosh`]).
    pub niosh: Option<TaskNiosh>,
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
pub(super) fn caption(stem: &str) -> String {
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
                per_joint: e
                    .per_joint
                    .iter()
                    .map(|j| {
                        let at_bound = j.details.get("at_lower_bound");
                        (
                            j.joint.clone(),
                            j.z,
                            at_bound.and_then(|v| v.as_bool()) == Some(true),
                        )
                    })
                    .collect(),
                motion_z: Some(p.z),
            },
            None => {
                let z = Some(p.z);
                // A prediction dynlift's own check did not pass is the solver's last motion,
                // not a lift possible at z: said so, never as an answer.
                let status = if p.status.kind == "feasible" {
                    "prediction"
                } else {
                    "prediction_infeasible"
                };
                Answer {
                    status: status.into(),
                    z,
                    percentile: z.map(crate::strength::percentile_from_z),
                    capable_percent: z.map(|z| 100.0 - crate::strength::percentile_from_z(z)),
                    limiting: spans(&p.active_limits),
                    per_joint: Vec::new(),
                    motion_z: z,
                }
            }
        };
        let search = search_record.and_then(|e| Some((e.method.clone()?, e.solves?, e.time_s?)));
        let solver = SolverInfo {
            prediction: p.clone(),
            search,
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
        Ok(PredictionReport {
            task: r.task.clone(),
            answer,
            niosh: None,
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

/// A headline: `template` with `{z}` (z to three places, as the text output, the figure titles
/// and the per-joint table print it), `{p}` (percentile) and `{c}` (capable share) filled in,
/// then the limiting direction.
fn headline(template: &str, z: f64, a: &Answer) -> String {
    format!(
        "{}; limiting: <b>{}</b>.",
        template
            .replace("{z}", &num(Some(z), 3))
            .replace("{p}", &num(a.percentile, 1))
            .replace("{c}", &num(a.capable_percent, 1)),
        escape(&a.limiting_direction())
    )
}

pub(super) fn answer_sentence(a: &Answer) -> (String, bool) {
    let lim = a.limiting_direction();
    match (a.status.as_str(), a.z) {
        ("found", Some(z)) => (
            headline(
                "This lift needs the <b>{p}th</b> strength percentile (z = <b>{z}</b>): <b>{c} %</b> of the population can do it",
                z,
                a,
            ),
            false,
        ),
        ("feasible_at_lower_bound", Some(z)) => (
            format!(
                "Feasible already at the search's lowest strength, z = {} ({}th percentile): practically everyone can do this lift.",
                num(Some(z), 3),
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
            headline(
                "Predicted lift at z = <b>{z}</b> ({p}th strength percentile; {c} % of the population is at least this strong)",
                z,
                a,
            ),
            false,
        ),
        ("prediction_infeasible", Some(z)) => (
            format!(
                "No feasible lift was found at z = {} ({}th strength percentile): the motion shown is the solver's last one, which fails dynlift's own check (its violations are under \"Solver status and timings\"). It is not an answer.",
                num(Some(z), 3),
                num(a.percentile, 1)
            ),
            true,
        ),
        (s, _) => (format!("The search did not find an answer ({}).", escape(s)), true),
    }
}

/// The one place that says which z the motion shown was computed at (`#motion-z`), in the
/// words of the text output.
pub(super) fn motion_z_note(a: &Answer) -> String {
    let Some(m) = a.motion_z else {
        return String::new();
    };
    let at = match a.z {
        Some(z) if a.status != "prediction" && (m - z).abs() >= 5e-4 => format!(
            "z = {}, {} z* = {} (at z* itself the feasible set is a point)",
            num(Some(m), 3),
            if m > z { "just above" } else { "beside" },
            num(Some(z), 3)
        ),
        _ => format!("z = {}", num(Some(m), 3)),
    };
    format!(
        "<p id=\"motion-z\" data-z=\"{}\">The motion shown (animation and figures) was computed at {at}.</p>",
        js(m, 4)
    )
}

pub(super) fn task_table(t: &Task) -> String {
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
            "{:.1} N ({:.1} kg), depth {:.2} m, height {:.2} m, held {:.2} m above its bottom",
            t.box_.weight_n,
            t.box_mass_kg(),
            t.box_.depth_m,
            t.box_.height_m,
            t.box_.grip_height_m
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

pub(super) fn li_class(li: f64) -> &'static str {
    if li > 1.0 {
        "li-high"
    } else {
        "li-ok"
    }
}

pub(super) fn niosh_block(n: &Option<TaskNiosh>) -> String {
    let Some(TaskNiosh { input, result: n }) = n else {
        return "<p>The NIOSH equation could not be evaluated for this task.</p>".into();
    };
    let g = n.governing_result();
    let travel = input.travel_cm();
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
pub(super) fn capable_table(c: &CapableResult) -> String {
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
            num(p.z, 3),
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

pub(super) fn per_joint_table(a: &Answer) -> String {
    if a.per_joint.is_empty() {
        return "<p class=\"note\">Not computed (run the percentile search with per-joint requirements).</p>".into();
    }
    let max = a
        .per_joint
        .iter()
        .filter_map(|j| j.1)
        .fold(f64::NEG_INFINITY, f64::max);
    let mut s = String::from("<table id=\"per-joint\"><thead><tr><th>joint</th><th>own required z</th><th>percentile</th></tr></thead><tbody>");
    for (j, z, at_bound) in &a.per_joint {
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
            if *at_bound {
                format!("≤ {} (not limiting)", num(*z, 3))
            } else {
                num(*z, 3)
            },
            num(z.map(crate::strength::percentile_from_z), 1)
        )
        .unwrap();
    }
    write!(
        s,
        "</tbody></table><p class=\"note\">Each joint's own required z: the smallest strength at which the lift is possible when only that joint's strength limit is enforced. The whole-body z* = {} is at least the largest of them, because all limits hold at once.</p>",
        num(a.z, 3)
    )
    .unwrap();
    s
}

pub(super) fn solver_table(info: &SolverInfo) -> String {
    let s = &info.prediction;
    let mut o = String::from("<table id=\"solver\"><tbody>");
    let row = |o: &mut String, k: &str, v: String| {
        write!(o, "<tr><td>{k}</td><td>{v}</td></tr>").unwrap();
    };
    row(&mut o, "Motion at z*", escape(&s.status.kind));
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
    if let Some((m, n, t)) = &info.search {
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
    // A single prediction was asked at a given z: that z is assumed, not required.
    let prediction = a.status.starts_with("prediction");
    let label = if prediction {
        "Strength assumed:"
    } else {
        "Required strength"
    };
    let rest = if a.status == "prediction_infeasible" {
        ". <b>No feasible motion was found at it</b>: no required strength follows from this prediction (<code>dynlift percentile</code> searches for it).".to_string()
    } else {
        format!(
            ": <span class=\"big\">{} %</span> of the population is {}.",
            num(a.capable_percent, 1),
            if prediction {
                "at least this strong"
            } else {
                "strong enough"
            }
        )
    };
    write!(
        b,
        "<p>{label} <span class=\"big\">z = {}</span> ({}th percentile){rest}</p>",
        num(a.z, 3),
        num(a.percentile, 1)
    )
    .unwrap();
    if a.limiting.is_empty() {
        b.push_str("<p>No strength limit binds.</p>");
    } else {
        b.push_str(if prediction {
            "<p>Strength limits binding in the motion shown:</p><ul>"
        } else {
            "<p>Binding strength limits at z*:</p><ul>"
        });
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
    b.push_str(&niosh_block(&r.niosh));
    b.push_str("</section></div>");
    let lift = format!("{}{}", motion_z_note(a), animation_html(r));
    for (heading, content) in [
        ("The predicted lift", lift),
        ("Each joint's required strength", per_joint_table(a)),
        ("Figures", figures_html(&r.figures)),
        ("Task inputs", task_table(&r.task)),
        ("Solver status and timings", solver_table(&r.solver)),
    ] {
        write!(
            b,
            "<section><h2>{}</h2>{content}</section>",
            escape(heading)
        )
        .unwrap();
    }
    Ok(page(
        &format!("dynlift report: {}", r.task.name),
        &b,
        ANIMATION_JS,
    ))
}
