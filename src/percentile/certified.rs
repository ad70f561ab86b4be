//! The certified search ([`Method::Certified`], the default): z* with its bracket and the
//! evidence behind it (SPEC §6).
//!
//! 1. The direct search (minimum z from the generic start, probing below its minimum) gives a
//!    first z_hi with a motion our own check calls feasible. If it finds none, bisection decides.
//!    Where the settings carry that minimum, found before for the same inputs
//!    ([`super::SearchSettings::with_direct_minimum`], e.g. from a [`Method::Direct`] search),
//!    it is taken as it is.
//! 2. Certification: with z_lo = z_hi − [`BRACKET_TOLERANCE`], every start of a named, diverse
//!    set solves the minimum-z problem with z restricted to [z_low, z_lo]:
//!    - `generic`, `squat`, `stoop`, `mixed`, `free`: the initial motions of [`named_start`]
//!      (predicted postures);
//!    - `tucked`: the `free` start's postures with the arms at their strength ranges' flexion
//!      edge ([`tucked_start`]);
//!    - `neighbour`: the best motion found so far (at z_hi, the neighbouring z);
//!    - `effort`: the other method's way — the effort-optimal problem at z_lo (as bisection
//!      solves it), warm-started from the neighbour, its result then handed to the
//!      minimum-z problem;
//!    - `ipopt-generic`, `ipopt-neighbour` (only when asked for, [`SearchSettings::ipopt_starts`],
//!      where Ipopt is built in, cargo feature `ipopt`, and the task uses another backend):
//!      the minimum-z problem solved by Ipopt from the generic guess and from the best motion.
//!
//!    The `effort` start runs first; where it stalls infeasible, every other SQP minimum-z
//!    start of the round stops when an accepted iterate reaches its stall point
//!    ([`super::stall::JoinTarget`]): it ends as [`StartOutcome::Joined`], evidence as a
//!    stalled start is (measured on the study: most starts settle on that same point).
//!
//!    Each SQP minimum-z start (not `effort`, not the Ipopt starts) first takes
//!    [`COARSE_ITERATIONS`] iterations on the same problem over a coarser grid
//!    ([`coarse_grid_points`]: a subset of the task's rows, so a relaxation), and its watched
//!    solve on the task's grid starts where they end; the evidence counts them and says so.
//!
//!    A start that reaches [`CERTIFY_MAX_ITERATIONS`] without the stall watch stopping it is
//!    still progressing: it is continued from its end point, up to the task's own cap in all.
//!
//!    A start that ends at a point our check calls feasible has found a motion below z_hi:
//!    z* moves there (z_hi := its z, the bracket is re-established at the new z_lo, and the
//!    starts that depend on the best motion run again). A start that ends infeasible is
//!    evidence that z ≤ z_lo is infeasible, and stays evidence at any lower z_lo: the feasible
//!    set only shrinks as z falls (strength limits widen with z).
//! 3. The effort-optimal motion at z*: solved from the minimum-z point just above z*
//!    ([`EFFORT_ABOVE_Z_STAR`]: at z* itself the feasible set is a point), then, at that
//!    motion's z, from every feasible motion any start found in any round (not only the
//!    lowest of each round; capped at [`FEASIBLE_EFFORT_ITERATIONS`]), and from the initial
//!    motions of [`NAMED_EFFORT_STARTS`] (capped likewise). The first solve and the named
//!    starts' solves (at z* + the first step of [`EFFORT_ABOVE_Z_STAR`]) run beside the
//!    first certification round, from the first z_hi, and are solved again only if a round
//!    moves z* or the motion's z is another (then the solves made beside the round are
//!    counted but unused); with the Ipopt starts, also by Ipopt cold and from the chosen
//!    motion. The reported motion is the lowest-effort feasible one of these solves: it guarantees the
//!    lowest effort among the minimum-z point's, every feasible motion's and the generic
//!    start's effort solves at its z — not among the other named starts' (`squat`, `stoop`,
//!    `mixed`, `free`), whose effort solves are not run (their cost, see
//!    [`NAMED_EFFORT_STARTS`]).

use super::{Method, Search, SearchSettings, SearchStatus, EFFORT_AT_Z_STAR_ITERATIONS};
use crate::error::Result;
use crate::lifting::formulation::{Family, Goal};
use crate::lifting::predict::{
    checked_point, named_start, solve_problem_with, Prediction, PredictionStatus, TaskProblems,
};
use crate::lifting::Task;
use crate::solver::Backend;
use serde::Serialize;
use std::time::Instant;

/// Width of the certified bracket, z_hi − z_lo.
pub const BRACKET_TOLERANCE: f64 = 0.01;
/// Iteration cap of each certification solve. A start that has not reached a feasible point by
/// then ends as evidence ("iteration_limit"), its end point (and the best feasible iterate it
/// passed, see [`super::stall::StallWatch::feasible_iterate`]) still judged by our check.
/// Measured on the example of issue #12 (uncapped), the starts that found a lower z converged
/// in 18–36 iterations; a cap of 30 lost its lowest z (−1.16 → −1.05). Measured 2026-12-15 on
/// every start solved to the end at z_lo on the study and the first 140 random tasks
/// (BENCHMARKS.md): 40 lost the lowest z of the first round on random-088 (−1.863 → −1.814) and
/// random-110 (−1.641 → −1.607), whose starts reach it after 41–49 iterations; 50 loses none.
/// A start at the cap that the stall watch has not stopped (still progressing) is continued
/// from its end point up to the task's own cap (`optimisation.max_iterations`) in all: with a
/// hard cap the outcome was fragile to round-off (random-139's `free` and `stoop` starts ended
/// at 50 after a change in the evaluation's round-off, z* −1.1035 → −0.9879; continued they
/// converge 24–26 iterations later, z* −1.1031; measured on the 200 random tasks, 14 starts
/// were continued, no z* rose, two fell).
pub const CERTIFY_MAX_ITERATIONS: usize = 50;
/// The named starts whose initial motions also start an effort solve at z* (step 3 of the
/// module doc), each capped at [`EFFORT_AT_Z_STAR_ITERATIONS`] iterations. Only `generic`:
/// measured 2026-12-15 (BENCHMARKS.md, "The motion at z*, fourth session"), all five named
/// starts raised the certified search's cost on the study to a median 4.5× the direct search's
/// (target ≤ 3×), while on random-120 the generic start alone closes the gap to within 2e-7
/// relative of the lowest named start (1.529849 against the former 1.530457).
pub const NAMED_EFFORT_STARTS: &[&str] = &["generic"];
/// Iteration cap of the effort solve at z* from each feasible motion a start found (step 3 of
/// the module doc). Measured 2026-12-15 (BENCHMARKS.md, "Seventh session") on random tasks
/// 0–39 and the study, uncapped: every one of these solves that ended feasible did so within
/// 22 iterations, while 8 (of 83 effort solves at z* from feasible motions and the `generic`
/// start) ran to the task's 150-iteration cap without a feasible point.
pub const FEASIBLE_EFFORT_ITERATIONS: usize = 30;
/// The z above z* at which the certified search solves the effort problem for the motion it
/// reports (step 3 of the module doc), in turn until one is feasible: z* + 0.002, then
/// z* + 0.01. Not z* itself, as the direct search first tries ([`super::EFFORT_AT_STEPS`]):
/// there the feasible set is a point and the effort solve ill-posed. Measured 2026-12-15 on
/// random tasks 0–39 and the study (58 decided tasks, BENCHMARKS.md "Seventh session"): the
/// 15-iteration solve at z* ended infeasible on 46 of 58 (556 iterations in all), each then
/// solved again at z* + 0.002 (468 more); measured 2026-12-16 (BENCHMARKS.md, "Eighth
/// session"), going there at once is the larger part of the cost it saves.
pub const EFFORT_ABOVE_Z_STAR: [f64; 2] = [0.002, 0.01];
/// Fewest starts that must end without a feasible motion below z_hi for a bracket.
pub const MIN_EVIDENCE: usize = 3;
/// Most times z* may move down during certification (each move re-runs the starts that depend
/// on the best motion).
pub const MAX_MOVES: usize = 4;
/// Iterations each SQP minimum-z certification start first takes on the coarse grid
/// ([`coarse_grid_points`]) from its initial motion; its watched solve on the task's own grid
/// then starts where they end. The coarse problem has the same variables and a subset of the
/// rows (those of every third grid point: 11 of the default 31), so an iteration costs about
/// half, and at an infeasible z its elastic step QPs have a third of the rows to walk.
/// Measured 2026-12-17 on the study and the 200 random tasks (BENCHMARKS.md, "The elastic weight
/// and a coarse grid first, sixteenth session"): 2, 3 and 4 iterations took 9–10 % less CPU on the study and
/// random-000…039; 3 on all 219 tasks 12 % less wall time and 11 % fewer iterations on the
/// task's grid, and 7 z* moved, 4 up (at most +0.0042) and 3 down (at most −0.022).
pub const COARSE_ITERATIONS: usize = 3;

/// The bracket of a certified z*.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Bracket {
    /// A z at which dynlift's own check found a motion feasible (= z*).
    pub z_hi: f64,
    /// z_hi − tolerance: no start of the evidence found a feasible motion at z ≤ z_lo.
    pub z_lo: f64,
    /// z_hi − z_lo.
    pub tolerance: f64,
}

/// How one start of the certification ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum StartOutcome {
    /// Found a motion our check calls feasible at `z` (≤ the bound searched): z* moved there.
    FeasibleBelow {
        /// The z of the feasible motion.
        z: f64,
    },
    /// Ended at a point our check calls infeasible; the most violated family and its size.
    Infeasible {
        /// Most violated constraint family.
        family: Family,
        /// Its violation, in the row's unit.
        violation: f64,
    },
    /// Stopped early at a point our check calls infeasible: for [`super::stall::STALL_ITERATIONS`] accepted
    /// iterates up to `iterate` neither the violation nor z had improved (see
    /// [`super::stall::StallWatch`]); the most violated family and its size there.
    Stalled {
        /// Most violated constraint family.
        family: Family,
        /// Its violation, in the row's unit.
        violation: f64,
        /// The accepted iterate at which the start was stopped.
        iterate: usize,
    },
    /// Stopped at a point our check calls infeasible, where an earlier start of the same round
    /// (`start`) had stalled: an accepted iterate came within
    /// [`super::stall::JOIN_TOLERANCE`] of that start's stall point in every variable (see
    /// [`super::stall::JoinTarget`]); the most violated family and its size there.
    Joined {
        /// The start whose stall point this one reached.
        start: String,
        /// Most violated constraint family.
        family: Family,
        /// Its violation, in the row's unit.
        violation: f64,
        /// The accepted iterate at which the start was stopped.
        iterate: usize,
    },
    /// The direct search from this start (the minimum-z problem, z free) stopped at its local
    /// minimum `z`, above the bound: no lower feasible point was found from it, at this or
    /// any lower bound.
    MinimumAbove {
        /// The z the minimum-z solve stopped at.
        z: f64,
    },
    /// The start could not be built (e.g. the posture predictor found no posture).
    NotBuilt {
        /// Why.
        reason: String,
    },
}

/// One start of the certification and how it ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StartEvidence {
    /// The start's name (`generic`, `squat`, `stoop`, `mixed`, `free`, `neighbour`, `effort`;
    /// with Ipopt built in, `ipopt-generic` and `ipopt-neighbour`).
    pub start: String,
    /// The start searched z ≤ this bound.
    pub z_bound: f64,
    /// How it ended.
    pub outcome: StartOutcome,
    /// The backend's status word.
    pub solver_status: String,
    /// Solver iterations.
    pub iterations: usize,
    /// Wall time of the start's solves, s.
    pub time_s: f64,
}

impl StartEvidence {
    /// True when this start found no feasible motion at z ≤ `z_bound`.
    pub fn is_infeasible(&self) -> bool {
        matches!(
            self.outcome,
            StartOutcome::Infeasible { .. }
                | StartOutcome::Stalled { .. }
                | StartOutcome::Joined { .. }
                | StartOutcome::MinimumAbove { .. }
        )
    }
}

/// The names of all certification starts, in the order tried.
///
/// `mixed` left this list on 2026-12-16 (on the study and the 200 random tasks it tuned on it
/// alone found the lowest z on one task of 219, by 0.0021) and came back on 2026-12-17: on 400
/// random tasks drawn from two other seeds (tests/random_tasks.rs, `DYNLIFT_RANDOM_SEED`), it
/// alone found z* on four, 0.025–0.075 below the other starts' (BENCHMARKS.md, "Tasks nobody
/// tuned for, nineteenth session"), for about 13 % more solving.
pub const CERTIFICATION_STARTS: [&str; 8] = [
    "generic",
    "squat",
    "stoop",
    "mixed",
    "free",
    "neighbour",
    "effort",
    TUCKED_START,
];

/// The start drawn from the other formulation (issue #12), when asked for
/// ([`SearchSettings::other_formulation_start`]): the other parameterisation (`paper` for a
/// `reduced` task and back) solves the minimum-z problem at z ≤ z_lo from its generic start;
/// its motion, mapped into the task's own parameterisation, starts the task's minimum-z solve.
/// About one paper-formulation solve more per round (2–3× a reduced one), so it is opt-in.
pub const OTHER_FORMULATION_START: &str = "other-formulation";

/// The certification starts solved by Ipopt when asked for ([`SearchSettings::ipopt_starts`]),
/// where this build has it (cargo feature `ipopt`) and the task's own backend is another: the minimum-z problem from the generic guess and from the
/// best motion so far (an interior point takes another path from the same start than the SQP).
pub const IPOPT_STARTS: [&str; 2] = ["ipopt-generic", "ipopt-neighbour"];

/// Iteration cap of an Ipopt certification start. Ipopt starts are not watched for stalls (an
/// interior point's violation need not fall from iterate to iterate).
pub const IPOPT_CERTIFY_MAX_ITERATIONS: usize = 100;

/// Whether the certification adds [`IPOPT_STARTS`] (and Ipopt effort solves at z*): asked for
/// ([`SearchSettings::ipopt_starts`]), Ipopt is built in, and the task's backend is another.
pub fn uses_ipopt_starts(settings: &SearchSettings) -> bool {
    settings.ipopt_starts
        && Backend::Ipopt.is_available()
        && settings.predict.solver.backend != Backend::Ipopt
}

/// Every certification start the search runs with `settings`, in the order tried:
/// [`CERTIFICATION_STARTS`], then [`IPOPT_STARTS`] where [`uses_ipopt_starts`].
pub fn certification_starts(settings: &SearchSettings) -> Vec<&'static str> {
    let mut v = CERTIFICATION_STARTS.to_vec();
    if settings.other_formulation_start {
        v.push(OTHER_FORMULATION_START);
    }
    if uses_ipopt_starts(settings) {
        v.extend(IPOPT_STARTS);
    }
    v
}

/// The order a round hands its starts to the thread pool: the longest first (0), so that the
/// shorter ones fill the other thread while it runs. Measured (BENCHMARKS.md, "Per
/// certification start", eleventh session): `tucked` takes 28 % of the starts' time on the
/// study and 36 % on random-000…139, the most of any default start (its step QPs keep the
/// most rows elastic); `other-formulation` solves the slower paper formulation first. The
/// sort is stable: the rest keep the list's order.
fn start_weight_rank(name: &str) -> u8 {
    match name {
        OTHER_FORMULATION_START => 0,
        "tucked" => 1,
        _ => 2,
    }
}

/// Starts built from the best motion so far: run again whenever z* moves.
fn follows_best(name: &str) -> bool {
    matches!(name, "neighbour" | "effort" | "ipopt-neighbour")
}

/// What the certification produced, attached to a [`super::PercentileResult`].
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Certificate {
    /// The bracket (none when z* is at the search's lower bound or no z was found).
    pub bracket: Option<Bracket>,
    /// Every start tried and how it ended (the latest run of each start last).
    pub evidence: Vec<StartEvidence>,
    /// How often z* moved below the first z_hi, and by how much in all.
    pub moves: usize,
    /// The first z_hi (the direct search's answer).
    pub first_z_hi: Option<f64>,
}

impl Certificate {
    /// The final run of each named start (the evidence that holds at the final z_lo).
    pub fn final_evidence(&self) -> Vec<&StartEvidence> {
        let mut out: Vec<&StartEvidence> = Vec::new();
        for e in self.evidence.iter().rev() {
            if !out.iter().any(|o| o.start == e.start) {
                out.push(e);
            }
        }
        out.reverse();
        out
    }

    /// One line on how sure the answer is.
    pub fn statement(&self) -> String {
        let Some(b) = self.bracket else {
            return "not certified: no bracket (see the status)".into();
        };
        let last = self.final_evidence();
        let infeasible: Vec<&str> = last
            .iter()
            .filter(|e| e.is_infeasible())
            .map(|e| e.start.as_str())
            .collect();
        let not_built: Vec<&str> = last
            .iter()
            .filter(|e| matches!(e.outcome, StartOutcome::NotBuilt { .. }))
            .map(|e| e.start.as_str())
            .collect();
        let mut s = format!(
            "certified to {:.3}: a motion is feasible at z = {:.3} (dynlift's own check); none of {} starts ({}) found one at z ≤ {:.3}",
            b.tolerance,
            b.z_hi,
            infeasible.len(),
            infeasible.join(", "),
            b.z_lo
        );
        if !not_built.is_empty() {
            s.push_str(&format!(" ({} not built)", not_built.join(", ")));
        }
        if let (Some(first), true) = (self.first_z_hi, self.moves > 0) {
            s.push_str(&format!(
                "; z* moved {} time(s) from {:.3}",
                self.moves, first
            ));
        }
        s.push_str(". The search is local: a lower z* is not excluded, only not found.");
        s
    }
}

impl Search<'_> {
    /// The certified search (see the module doc). Also returns the spline variables of the
    /// best motion the last round started its `neighbour` and `effort` starts from.
    pub(super) fn certified(&mut self) -> Result<(super::Outcome, Certificate, Vec<f64>)> {
        let mut cert = Certificate::default();
        let n = self.spline_len;
        let all_starts = certification_starts(self.settings);
        // 1. The direct search (it falls back to bisection when it finds nothing feasible),
        // on this thread, while the pool predicts the posture starts' postures: they do not
        // depend on z, and the direct search leaves the other core idle.
        // Where the settings carry the direct search's minimum for these inputs (a direct
        // search's, made before), it is taken instead: the same outcome, its time saved.
        let min_z = self.problems.problem(Goal::MinZ)?;
        let mut predicted = None;
        let given = (self.settings.direct_minimum.clone())
            .filter(|d| d.is_for(self.problems.task(), self.settings));
        let direct = match given {
            Some(given) => {
                predicted = Some(StartPostures::predicted(&min_z, &all_starts));
                Ok(self.given_direct_min(&given))
            }
            None => rayon::in_place_scope(|scope| {
                let (predicted, names) = (&mut predicted, &all_starts);
                scope.spawn(move |_| *predicted = Some(StartPostures::predicted(&min_z, names)));
                self.direct_min()
            }),
        };
        let (status, z, prediction) = direct?;
        let (Some(mut z_hi), Some(mut best)) = (z, prediction) else {
            return Ok(((status, z, None), cert, Vec::new()));
        };
        cert.first_z_hi = Some(z_hi);
        // The direct search is the generic start's evidence: its minimum-z solve (and its
        // probes below) stopped at z_hi.
        cert.evidence.push(StartEvidence {
            start: "generic".into(),
            z_bound: z_hi,
            outcome: StartOutcome::MinimumAbove { z: z_hi },
            solver_status: best.solver_status.clone(),
            iterations: best.iterations,
            time_s: best.solve_time_s,
        });
        if status == SearchStatus::FeasibleAtLowerBound {
            let at = self.best_effort_at(z_hi, &best, &[], None)?;
            return Ok(((status, Some(z_hi), at), cert, best.x[..n].to_vec()));
        }
        // 2. Certification, in rounds: every pending start at the same z_lo (in parallel);
        //    the lowest feasible motion found moves z* and starts the next round.
        let mut feasible_found: Vec<Prediction> = Vec::new();
        let mut pending: Vec<&str> = all_starts[1..].to_vec();
        // The direct search's last probe, a feasibility solve at z_hi − 0.005 from the motion
        // at z_hi that found nothing, is the first round's `neighbour` evidence (the feasible
        // set at z_lo lies inside the one it searched).
        if let Some((z_probe, probe, stalled)) = self.failed_probe.take() {
            if (z_probe - (z_hi - super::DIRECT_PROBE_STEP)).abs() < 1e-12 {
                let (family, violation) = probe.worst_violation();
                let outcome = match stalled {
                    Some(iterate) => StartOutcome::Stalled {
                        family,
                        violation,
                        iterate,
                    },
                    None => StartOutcome::Infeasible { family, violation },
                };
                cert.evidence.push(StartEvidence {
                    start: "neighbour".into(),
                    z_bound: z_probe,
                    outcome,
                    solver_status: format!(
                        "{} (the direct search's probe at z = {z_probe:.4}, z fixed)",
                        probe.solver_status
                    ),
                    iterations: probe.iterations,
                    time_s: probe.solve_time_s,
                });
                pending.retain(|n| *n != "neighbour");
            }
        }
        let mut neighbour_x = best.x[..n].to_vec();
        // The task in the other formulation, made once for every round's start; its problems
        // share the task's model and strength database.
        let other = other_task(self.problems.task(), &pending);
        // The posture starts' predicted postures, made beside the direct search.
        let postures = predicted.expect("the scope ran its predictions");
        // Step 3's first solve (the effort-optimal motion just above z_hi, from `best`) and
        // the named starts' effort solves (at z_hi + EFFORT_ABOVE_Z_STAR[0], where that first
        // solve usually ends), run beside the first round: they are what the search needs
        // next whenever that round moves nothing (19 of 20 positions of a drag), and the
        // round's starts leave a core idle while its `effort` start runs alone and while its
        // longest one ends. Used only if z_hi and `best` are still the ones they were solved
        // from (the named solves only at the z of the motion chosen); otherwise solved again
        // (their solves counted either way). Set in the first round.
        let mut ahead: Option<(Option<Prediction>, Vec<NamedEffort>)> = None;
        while !pending.is_empty() {
            let z_lo = z_hi - BRACKET_TOLERANCE;
            if z_lo < self.settings.z_low {
                break;
            }
            neighbour_x = best.x[..n].to_vec();
            let round = || {
                run_round(
                    &self.problems,
                    &postures,
                    other.as_ref(),
                    self.settings,
                    &pending,
                    z_lo,
                    &neighbour_x,
                )
            };
            let results = if ahead.is_none() {
                let warm = self.with_z(&best)?;
                let (problems, settings) = (&self.problems, self.settings);
                let mut effort = None;
                // The round on this thread (its posture cache is not shared), the solve on
                // the pool.
                let mut named = None;
                let results = rayon::in_place_scope(|scope| {
                    let (effort, warm) = (&mut effort, &warm);
                    scope.spawn(move |_| {
                        *effort = Some(super::effort_above_in(
                            problems,
                            settings,
                            z_hi,
                            warm,
                            &EFFORT_ABOVE_Z_STAR,
                        ));
                    });
                    // The named starts' effort solves of step 3 at the z that solve is first
                    // tried at (where it is feasible, as on most tasks, its motion's z): they
                    // need nothing else, and they fill the core the round leaves idle while
                    // its `effort` start runs alone. Unused where the motion's z is another.
                    let named = &mut named;
                    scope.spawn(move |_| {
                        *named = Some(named_effort_solves(
                            problems,
                            settings,
                            z_hi + EFFORT_ABOVE_Z_STAR[0],
                        ));
                    });
                    round()
                });
                let (effort, solves) = effort.expect("the scope ran its solve")?;
                let named = named.expect("the scope ran its solves")?;
                self.solves += solves + named.len();
                ahead = Some((effort, named));
                results?
            } else {
                round()?
            };
            pending.clear();
            let mut lowest: Option<Prediction> = None;
            let mut converged: Vec<String> = Vec::new();
            for (ev, found, solves, minimum) in results {
                self.solves += solves;
                if minimum {
                    converged.push(ev.start.clone());
                }
                cert.evidence.push(ev);
                // Every feasible motion is kept for the effort solves at z* (step 3); the
                // lowest below z_hi moves z*.
                if let Some(p) = found.filter(|p| p.is_feasible()) {
                    if p.z < z_hi - 1e-9 && lowest.as_ref().is_none_or(|l| p.z < l.z) {
                        if let Some(l) = lowest.replace(p) {
                            feasible_found.push(l);
                        }
                    } else {
                        feasible_found.push(p);
                    }
                }
            }
            let Some(p) = lowest else { break };
            if cert.moves >= MAX_MOVES {
                // Keep the lower motion, but stop searching: the bracket is then made at the
                // new z_hi with the evidence gathered so far (the statement says so).
                z_hi = p.z.max(self.settings.z_low);
                feasible_found.push(std::mem::replace(&mut best, p));
                cert.moves += 1;
                break;
            }
            z_hi = p.z.max(self.settings.z_low);
            feasible_found.push(std::mem::replace(&mut best, p));
            cert.moves += 1;
            // The starts built from the best motion run again from the new one. An infeasible
            // start's evidence holds at the lower z_lo (the feasible set shrinks as z falls).
            // A start whose minimum-z solve converged (a local minimum of z, not a capped,
            // stopped or kept iterate) at a z above the new z_lo is evidence as the direct
            // search's own minimum is for `generic`: from it, nothing lower was found at its
            // bound, which covers the new one. Every other start that found a feasible motion
            // runs again at the new bound.
            for &dep in &all_starts {
                if follows_best(dep) {
                    pending.push(dep);
                    continue;
                }
                let Some(latest) = cert.evidence.iter().rev().find(|e| e.start == dep) else {
                    continue;
                };
                let StartOutcome::FeasibleBelow { z } = latest.outcome else {
                    continue;
                };
                if converged.iter().any(|c| c == dep) && z >= z_hi - 1e-12 {
                    let ev = StartEvidence {
                        start: dep.into(),
                        z_bound: latest.z_bound,
                        outcome: StartOutcome::MinimumAbove { z },
                        solver_status: format!(
                            "{} (its minimum-z solve at z ≤ {:.4} converged at z = {z:.4}; not solved again)",
                            latest.solver_status, latest.z_bound
                        ),
                        iterations: 0,
                        time_s: 0.0,
                    };
                    cert.evidence.push(ev);
                } else {
                    pending.push(dep);
                }
            }
        }
        let z_lo = z_hi - BRACKET_TOLERANCE;
        // Certified when every start that could be built ended without a feasible motion at
        // or below z_lo, and at least MIN_EVIDENCE of them did.
        let built: Vec<&StartEvidence> = cert
            .final_evidence()
            .into_iter()
            .filter(|e| !matches!(e.outcome, StartOutcome::NotBuilt { .. }))
            .collect();
        let certified = cert.moves <= MAX_MOVES
            && built.len() >= MIN_EVIDENCE
            && built
                .iter()
                .all(|e| e.z_bound >= z_lo - 1e-12 && e.is_infeasible());
        if z_lo >= self.settings.z_low && certified {
            cert.bracket = Some(Bracket {
                z_hi,
                z_lo,
                tolerance: BRACKET_TOLERANCE,
            });
        }
        // 3. The effort-optimal motion at z*: the first solve's result from beside the first
        // round if nothing has moved since.
        let first = ahead.filter(|_| cert.moves == 0);
        let at = self.best_effort_at(z_hi, &best, &feasible_found, first)?;
        let status = if z_hi <= self.settings.z_low + 1e-9 {
            SearchStatus::FeasibleAtLowerBound
        } else {
            SearchStatus::Found
        };
        Ok(((status, Some(z_hi), at), cert, neighbour_x))
    }

    /// The effort-optimal motion at z (or just above, see [`Search::effort_at`]) from the
    /// minimum-z point `best` and from every other feasible point `others`; the feasible one of
    /// least effort at the lowest z tried. `first`: the solve from `best` when it was already
    /// run (beside the first certification round, from this `best` at this z), with the named
    /// starts' effort solves made beside it ([`named_effort_solves`]; used where their z is
    /// the chosen motion's, else solved again here).
    fn best_effort_at(
        &mut self,
        z: f64,
        best: &Prediction,
        others: &[Prediction],
        first: Option<(Option<Prediction>, Vec<NamedEffort>)>,
    ) -> Result<Option<Prediction>> {
        use rayon::prelude::*;
        let (mut chosen, solved_ahead) = match first {
            Some((p, named)) => (p, named),
            None => (
                self.effort_above(z, &self.with_z(best)?, &EFFORT_ABOVE_Z_STAR)?,
                Vec::new(),
            ),
        };
        if let Some(c) = chosen.clone().filter(|c| c.is_feasible()) {
            // Every other start, at the chosen motion's z (fixed, so the solves are
            // independent and run in parallel; the lowest feasible effort wins, ties to the
            // earlier start): each feasible motion found, capped at
            // FEASIBLE_EFFORT_ITERATIONS, then each named start's initial motion, capped as
            // the solve at z* is (solved already beside the first round when it ran from the
            // same motion at the same z).
            let n = self.spline_len;
            let mut warm: Vec<(Vec<f64>, usize, Option<Prediction>)> = others
                .iter()
                .map(|o| {
                    (
                        o.x[..n].to_vec(),
                        self.settings
                            .predict
                            .solver
                            .max_iterations
                            .min(FEASIBLE_EFFORT_ITERATIONS),
                        None,
                    )
                })
                .collect();
            // The named starts as solved beside the first round where that was at this z (all
            // of them, one call), else to be solved here.
            let named: Vec<(Vec<f64>, usize, Option<Prediction>)> =
                if solved_ahead.first().is_some_and(|a| a.z == c.z) {
                    solved_ahead
                        .into_iter()
                        .map(|a| (a.x0, a.cap, Some(a.prediction)))
                        .collect()
                } else {
                    named_effort_starts(&self.problems, self.settings, c.z)?
                        .into_iter()
                        .map(|s| (s.x0, s.cap, None))
                        .collect()
                };
            for start in named {
                if !warm.iter().any(|(x, _, _)| *x == start.0) {
                    warm.push(start);
                }
            }
            self.solves += warm.iter().filter(|w| w.2.is_none()).count();
            self.check_cancel()?;
            let (problems, settings) = (&self.problems, self.settings);
            let results: Vec<Prediction> = warm
                .into_par_iter()
                .map(|(x0, cap, done)| match done {
                    Some(p) => Ok(p),
                    None => effort_solve(problems, settings, c.z, &x0, cap),
                })
                .collect::<Result<_>>()?;
            self.check_cancel()?;
            let mut lowest = c;
            for p in results {
                if p.is_feasible() && p.effort < lowest.effort {
                    lowest = p;
                }
            }
            chosen = Some(lowest);
        }
        // Ipopt's effort optimum at the same z, cold and from the chosen motion: the interior
        // point can end in a lower local optimum (measured on s09 with strength ranges
        // enforced: 0.9152 against the SQP's 0.9178).
        if uses_ipopt_starts(self.settings) {
            let Some(c) = chosen.clone().filter(|c| c.is_feasible()) else {
                return Ok(chosen);
            };
            let mut options = self.settings.predict.clone();
            options.solver.backend = Backend::Ipopt;
            options.solver.max_iterations = options
                .solver
                .max_iterations
                .min(IPOPT_CERTIFY_MAX_ITERATIONS);
            let n = self.spline_len;
            let mut best = c;
            for warm in [None, Some(best.x[..n].to_vec())] {
                let mut problem = self.problems.problem(Goal::Effort { z: best.z })?;
                let x0 = warm.unwrap_or_else(|| problem.initial_guess(best.z));
                self.solves += 1;
                self.check_cancel()?;
                let solve =
                    super::cancel::cancellable(&self.settings.cancel, &crate::solver::solve);
                let p = solve_problem_with(&mut problem, &x0, &options, &solve);
                self.check_cancel()?;
                if p.is_feasible() && p.effort < best.effort {
                    best = p;
                }
            }
            chosen = Some(best);
        }
        Ok(chosen)
    }

    /// A prediction's spline variables with its z appended (minimum-z points already carry
    /// z last; effort points carry none), as [`Search::effort_at`] expects.
    fn with_z(&self, p: &Prediction) -> Result<Vec<f64>> {
        let n = self.spline_len;
        let mut x = p.x[..n].to_vec();
        x.push(p.z);
        Ok(x)
    }
}

/// One start's result: its evidence, the feasible motion found (if any), the solves run, and
/// whether it is a minimum-z solve that converged to a point our check calls feasible (a local
/// minimum of z, not a capped, stopped or kept iterate).
type StartRun = (StartEvidence, Option<Prediction>, usize, bool);

/// The initial point of one certification start.
enum StartPoint {
    /// A minimum-z start (spline variables and z).
    MinZ(Vec<f64>),
    /// An effort solve at z_lo (spline variables).
    Effort(Vec<f64>),
    /// The other parameterisation's minimum-z motion at z ≤ z_lo (from its generic start),
    /// mapped into this one ([`crate::lifting::crossover`]) as a minimum-z start.
    OtherFormulation,
    /// Could not be built.
    Unavailable(String),
}

/// The arms-at-the-edge start: the shoulder and the elbow held at their strength surfaces'
/// flexion edge ([`arm_edges`]) over the whole lift, the other joints as the `free` start's
/// ([`tucked_start`]), solved as every minimum-z start is (z ≤ z_lo, capped and watched).
/// Some lowest-z motions hold the arms there: Ipopt's on random-028 (shoulder flexion 143.2°,
/// elbow −2.5 rad the whole lift, z = −1.7367), which no other SQP start reached. Measured
/// 2026-12-16 (BENCHMARKS.md, "Arms at the range edge"): at the certification's z_lo it ends
/// at z = −1.7368 on random-028 (26 iterations; certified before −1.7062) and −1.0815 on
/// random-008 (before −0.9264); over the 200 random tasks and the study it was the only start
/// to find the lowest z on random-008, random-028, random-176 and s18.
pub const TUCKED_START: &str = "tucked";

use crate::lifting::predict::tucked_from_postures;
pub use crate::lifting::predict::{arm_edges, tucked_start, TUCKED_JOINTS};

/// The predicted postures the posture starts are built from (`squat`, `stoop`, `mixed`,
/// `free`, and `tucked` from `free`'s), each predicted once per search: the same as
/// [`named_start`] and [`tucked_start`] predict, which do not depend on z, so every round and
/// every start that shares one reuses it. The upright end posture is the same for every
/// start. Measured 2026-12-16 (BENCHMARKS.md, "Per certification start: where the time goes,
/// eleventh session"): building the starts of a round predicted eight postures (four starts,
/// each its start and the upright end posture; `tucked` again `free`'s), 13 % of the
/// certification starts' own solve time on the study; with the cache a search predicts four
/// (one-core CPU of `percentile --no-per-joint` on the study: median 0.94×).
#[derive(Default)]
struct StartPostures {
    /// The upright end posture, or why it failed.
    end: std::cell::OnceCell<Posture>,
    /// Each strategy's start posture by start name, or why it failed.
    starts: std::cell::RefCell<Vec<(&'static str, Posture)>>,
}

/// A predicted posture (the six posture joints' angles, rad), or why the predictor failed.
type Posture = std::result::Result<[f64; 6], String>;

/// A posture start's predicted start and end postures (rad), or why the predictor failed.
type StartAndEnd = std::result::Result<([f64; 6], [f64; 6]), String>;

impl StartPostures {
    /// Every posture the starts `names` take (`tucked` takes `free`'s), predicted now for
    /// `problem` (the task's minimum-z problem); a failed prediction is kept as its reason.
    fn predicted(problem: &crate::lifting::LiftProblem, names: &[&str]) -> StartPostures {
        let postures = StartPostures::default();
        for &name in names {
            let _ = postures.of(problem, if name == TUCKED_START { "free" } else { name });
        }
        postures
    }

    /// The predicted start and end postures of posture start `name` (`squat`, `stoop`,
    /// `mixed` or `free`) for `problem` (the task's minimum-z problem, the same each call), as
    /// [`crate::lifting::predict::named_start`] predicts them; `None` for another name.
    fn of(&self, problem: &crate::lifting::LiftProblem, name: &str) -> Option<StartAndEnd> {
        use crate::lifting::predict::{predicted_end_posture, predicted_start_posture};
        let key = match name {
            "squat" => "squat",
            "stoop" => "stoop",
            "mixed" => "mixed",
            "free" => "free",
            _ => return None,
        };
        let end = self
            .end
            .get_or_init(|| predicted_end_posture(problem).map_err(|e| e.to_string()));
        let end = match end {
            Ok(e) => *e,
            Err(why) => return Some(Err(why.clone())),
        };
        let known = self
            .starts
            .borrow()
            .iter()
            .find(|(k, _)| *k == key)
            .map(|(_, s)| s.clone());
        let start = known.unwrap_or_else(|| {
            let s = predicted_start_posture(problem, key).map_err(|e| e.to_string());
            self.starts.borrow_mut().push((key, s.clone()));
            s
        });
        Some(start.map(|s| (s, end)))
    }
}

/// Build the named start at bound `z_lo`; `neighbour_x` is the best motion's spline variables;
/// the posture starts' predicted postures come from (and go into) `postures`.
fn build_start(
    problems: &TaskProblems,
    postures: &StartPostures,
    name: &str,
    z_lo: f64,
    neighbour_x: &[f64],
) -> Result<StartPoint> {
    let problem = problems.problem(Goal::MinZ)?;
    Ok(match name {
        "neighbour" | "ipopt-neighbour" => {
            StartPoint::MinZ(neighbour_x.iter().copied().chain([z_lo]).collect())
        }
        "ipopt-generic" => StartPoint::MinZ(problem.initial_guess(z_lo)),
        "effort" => StartPoint::Effort(neighbour_x.to_vec()),
        OTHER_FORMULATION_START => StartPoint::OtherFormulation,
        // As [`tucked_start`], from the shared `free` postures.
        TUCKED_START => {
            let built = postures
                .of(&problem, "free")
                .expect("`free` is a posture start")
                .and_then(|(s, e)| {
                    tucked_from_postures(&problem, s, e, z_lo).map_err(|e| e.to_string())
                });
            match built {
                Ok(x) => StartPoint::MinZ(x),
                Err(why) => StartPoint::Unavailable(why),
            }
        }
        n => match postures.of(&problem, n) {
            Some(Ok((s, e))) => StartPoint::MinZ(problem.initial_guess_from(s, e, z_lo)),
            Some(Err(why)) => StartPoint::Unavailable(why),
            None => match named_start(&problem, n, z_lo) {
                Ok(x) => StartPoint::MinZ(x),
                Err(e) => StartPoint::Unavailable(e.to_string()),
            },
        },
    })
}

/// The task in the other formulation, where `names` holds [`OTHER_FORMULATION_START`] (made
/// once per search; its problems are built over the task's own model and strength database,
/// [`TaskProblems::problem_with`]).
fn other_task(task: &Task, names: &[&str]) -> Option<Task> {
    if !names.contains(&OTHER_FORMULATION_START) {
        return None;
    }
    let mut other = task.clone();
    let own = other.optimisation.formulation;
    other.optimisation.formulation = crate::lifting::crossover::other(own);
    Some(other)
}

/// Solve one built start, stopping it where it reaches `join` (an SQP start only); the
/// evidence, the feasible motion found (if any) and the solves run, and the start's end point
/// when it stalled there (a point a later start may join). `other` holds the other
/// formulation's task for [`OTHER_FORMULATION_START`] ([`other_task`]).
fn run_built(
    problems: &TaskProblems,
    other: Option<&Task>,
    settings: &SearchSettings,
    name: &str,
    z_lo: f64,
    built: StartPoint,
    join: Option<super::stall::JoinTarget>,
) -> Result<(StartRun, Option<Vec<f64>>)> {
    let began = Instant::now();
    let mut options = settings.predict.clone();
    let ipopt = IPOPT_STARTS.contains(&name);
    if ipopt {
        options.solver.backend = Backend::Ipopt;
        options.solver.max_iterations = options
            .solver
            .max_iterations
            .min(IPOPT_CERTIFY_MAX_ITERATIONS);
    } else {
        options.solver.max_iterations = options
            .solver
            .max_iterations
            .min(settings.certify_max_iterations.max(1));
    }
    // Iterations and the status of the other formulation's solve (that start only).
    let mut before: Option<(usize, String)> = None;
    let (mut problem, x0) = match built {
        StartPoint::OtherFormulation => {
            let made;
            let other = match other {
                Some(o) => o,
                None => {
                    made = other_task(problems.task(), &[OTHER_FORMULATION_START])
                        .expect("asked for the other formulation");
                    &made
                }
            };
            let mut op = problems.problem_with(other, Goal::MinZ)?;
            op.z_bounds = (settings.z_low, z_lo);
            let x_other = op.initial_guess(z_lo);
            let log = super::stall::WatchLog::default();
            let watch = super::stall::watched_joining(op.z_index(), None, &log);
            let solve = super::cancel::cancellable(&settings.cancel, &watch);
            let q = solve_problem_with(&mut op, &x_other, &options, &solve);
            settings.cancel.check()?;
            let mut problem = problems.problem(Goal::MinZ)?;
            problem.z_bounds = (settings.z_low, z_lo);
            let x = crate::lifting::crossover::map_motion(
                &op,
                &q.x,
                &problem,
                q.z.clamp(settings.z_low, z_lo),
            )?;
            before = Some((
                q.iterations,
                format!(
                    "from the {} formulation's minimum-z motion ({}, z = {:.4}, {} iterations)",
                    crate::lifting::crossover::name(other.optimisation.formulation),
                    q.solver_status,
                    q.z,
                    q.iterations
                ),
            ));
            (problem, x)
        }
        StartPoint::Unavailable(reason) => {
            let ev = StartEvidence {
                start: name.into(),
                z_bound: z_lo,
                outcome: StartOutcome::NotBuilt { reason },
                solver_status: String::new(),
                iterations: 0,
                time_s: began.elapsed().as_secs_f64(),
            };
            return Ok(((ev, None, 0, false), None));
        }
        StartPoint::MinZ(x) => {
            let mut problem = problems.problem(Goal::MinZ)?;
            problem.z_bounds = (settings.z_low, z_lo);
            let x = match coarse_travel(problems, settings, &options, z_lo, &x)? {
                Some((moved, iterations, points)) => {
                    let of = problems.task().optimisation.grid_points;
                    before = Some((
                        iterations,
                        format!(
                            "from its initial motion moved by {iterations} iterations on a coarser grid ({points} of the {of} grid points)"
                        ),
                    ));
                    moved
                }
                None => x,
            };
            (problem, x)
        }
        // The other method's way: the effort-optimal problem at z_lo, as bisection solves it.
        StartPoint::Effort(x) => (problems.problem(Goal::Effort { z: z_lo })?, x),
    };
    settings.cancel.check()?;
    let log = super::stall::WatchLog::default();
    let join_name = join.as_ref().map(|j| j.start.clone());
    let watch = super::stall::watched_joining(problem.z_index(), join, &log);
    let plain = crate::solver::solve;
    let inner: &crate::lifting::predict::SolveFn<'_> = if ipopt { &plain } else { &watch };
    let solve = super::cancel::cancellable(&settings.cancel, inner);
    let mut p = solve_problem_with(&mut problem, &x0, &options, &solve);
    settings.cancel.check()?;
    // A start at the cap that the stall watch did not stop is still making progress (its
    // violation or z still falling): it is continued from its end point, up to the task's own
    // iteration cap in all (see [`CERTIFY_MAX_ITERATIONS`]), unless that end point already
    // passes our check.
    let mut continued: Option<(usize, String)> = None;
    if !ipopt
        && p.status == PredictionStatus::Capped
        && log.stalled.get().is_none()
        && settings.predict.solver.max_iterations > options.solver.max_iterations
        && !checked_point(&problem, p.x.clone(), &options).is_feasible()
    {
        let mut more = options.clone();
        more.solver.max_iterations =
            settings.predict.solver.max_iterations - options.solver.max_iterations;
        let x1 = p.x.clone();
        continued = Some((p.iterations, p.solver_status.clone()));
        p = solve_problem_with(&mut problem, &x1, &more, &solve);
        settings.cancel.check()?;
    }
    let minimum = problem.z_index().is_some() && p.status == PredictionStatus::Feasible;
    if p.status == PredictionStatus::Capped {
        // A capped solve may still have reached a point our check calls feasible (the
        // minimum-z solve finds feasibility first, then lowers z).
        let (solver_status, iterations) = (p.solver_status.clone(), p.iterations);
        p = checked_point(&problem, p.x, &options);
        p.solver_status = solver_status;
        p.iterations = iterations;
    }
    if !p.is_feasible() {
        // The solve may have passed a feasible point and left it (a minimum-z solve lowering z
        // past the feasible set, a start stopped or capped after it): judged by our check, the
        // lowest-z such iterate is this start's motion.
        if let Some((_, x)) = log.feasible_iterate.take() {
            let q = checked_point(&problem, x, &options);
            if q.is_feasible() {
                let (solver_status, iterations) = (p.solver_status.clone(), p.iterations);
                p = q;
                p.solver_status = format!(
                    "{solver_status}; its lowest-z feasible iterate (dynlift's check) kept"
                );
                p.iterations = iterations;
            }
        }
    }
    let mut stall_point = None;
    let outcome = if p.is_feasible() {
        StartOutcome::FeasibleBelow { z: p.z }
    } else {
        let (family, violation) = p.worst_violation();
        match (log.stalled.get(), log.joined.get(), join_name) {
            (Some(iterate), Some(_), Some(start)) => {
                p.solver_status = super::stall::joined_status(&start, &p.solver_status);
                StartOutcome::Joined {
                    start,
                    family,
                    violation,
                    iterate,
                }
            }
            (Some(iterate), _, _) => {
                stall_point = Some(p.x.clone());
                p.solver_status = super::stall::stopped_status(&p.solver_status);
                StartOutcome::Stalled {
                    family,
                    violation,
                    iterate,
                }
            }
            _ => StartOutcome::Infeasible { family, violation },
        }
    };
    let mut solves = 1;
    let (mut solver_status, mut iterations) = (p.solver_status.clone(), p.iterations);
    if let Some((n, status)) = continued {
        let cap = options.solver.max_iterations;
        solves += 1;
        iterations += n;
        solver_status = format!(
            "{solver_status} (continued from its end point at the {cap}-iteration cap, {status}, where it was still progressing)"
        );
    }
    if let Some((n, status)) = before {
        solves += 1;
        iterations += n;
        solver_status = format!("{solver_status} ({status})");
    }
    let ev = StartEvidence {
        start: name.into(),
        z_bound: z_lo,
        outcome,
        solver_status,
        iterations,
        time_s: began.elapsed().as_secs_f64(),
    };
    Ok((
        (ev, p.is_feasible().then_some(p), solves, minimum),
        stall_point,
    ))
}

/// Points of the coarse grid a certification start first travels on ([`COARSE_ITERATIONS`])
/// for a task of `grid_points` (odd) points: every third point where that keeps the first, the
/// middle and the last (the posture rows' points), else every other one; at least 5, or `None`
/// (no coarse travel).
pub fn coarse_grid_points(grid_points: usize) -> Option<usize> {
    let intervals = grid_points.checked_sub(1)?;
    [3, 2]
        .into_iter()
        .find(|&d| intervals % (2 * d) == 0 && intervals / d + 1 >= 5)
        .map(|d| intervals / d + 1)
}

/// [`COARSE_ITERATIONS`] of our SQP on the minimum-z problem over the coarse grid at bound
/// `z_lo`, from `x0`: the moved motion (z last), the iterations taken and the coarse grid's
/// points. `None` where there is no coarse grid, the start's backend (`options.solver.backend`)
/// is another than our SQP (the Ipopt starts, a task solved by sqp-craft or Ipopt) or the
/// travel took no iteration or ended undefined: the start is then solved from `x0` itself.
fn coarse_travel(
    problems: &TaskProblems,
    settings: &SearchSettings,
    options: &crate::lifting::predict::PredictOptions,
    z_lo: f64,
    x0: &[f64],
) -> Result<Option<(Vec<f64>, usize, usize)>> {
    let task = problems.task();
    let points = coarse_grid_points(task.optimisation.grid_points);
    let Some(points) = points.filter(|_| options.solver.backend == Backend::Sqp) else {
        return Ok(None);
    };
    let mut coarse = task.clone();
    coarse.optimisation.grid_points = points;
    let mut problem = problems.problem_with(&coarse, Goal::MinZ)?;
    problem.z_bounds = (settings.z_low, z_lo);
    let mut solver = options.solver.clone();
    solver.max_iterations = COARSE_ITERATIONS;
    let solve = super::cancel::cancellable(&settings.cancel, &crate::solver::solve);
    let sol = solve(&mut problem, x0, &solver);
    settings.cancel.check()?;
    let moved =
        sol.iterations > 0 && sol.x.len() == x0.len() && sol.x.iter().all(|v| v.is_finite());
    Ok(moved.then_some((sol.x, sol.iterations, points)))
}

/// A named start's effort solve at z* (step 3 of the module doc): the z and initial motion it
/// was solved from, its cap, and its result.
pub(super) struct NamedEffort {
    /// The z the effort problem was solved at (the chosen motion's).
    z: f64,
    /// The start's initial motion (spline variables).
    x0: Vec<f64>,
    /// Its iteration cap.
    cap: usize,
    /// The solve's result.
    prediction: Prediction,
}

/// The initial motions of [`NAMED_EFFORT_STARTS`] for the effort problem at `z`, each once,
/// with their iteration cap ([`EFFORT_AT_Z_STAR_ITERATIONS`] at most).
fn named_effort_starts(
    problems: &TaskProblems,
    settings: &SearchSettings,
    z: f64,
) -> Result<Vec<NamedUnsolved>> {
    let problem = problems.problem(Goal::Effort { z })?;
    let cap = settings
        .predict
        .solver
        .max_iterations
        .min(EFFORT_AT_Z_STAR_ITERATIONS);
    let mut out: Vec<NamedUnsolved> = Vec::new();
    for &name in NAMED_EFFORT_STARTS {
        let Ok(x0) = named_start(&problem, name, z) else {
            continue;
        };
        if !out.iter().any(|s| s.x0 == x0) {
            out.push(NamedUnsolved { x0, cap });
        }
    }
    Ok(out)
}

/// A named start's initial motion (spline variables) and iteration cap, before its solve.
struct NamedUnsolved {
    x0: Vec<f64>,
    cap: usize,
}

/// The named starts' effort solves at `z`, one after another on this thread (run beside the
/// first certification round, after its step-3 solve; see [`Search::best_effort_at`]).
fn named_effort_solves(
    problems: &TaskProblems,
    settings: &SearchSettings,
    z: f64,
) -> Result<Vec<NamedEffort>> {
    named_effort_starts(problems, settings, z)?
        .into_iter()
        .map(|s| {
            let prediction = effort_solve(problems, settings, z, &s.x0, s.cap)?;
            Ok(NamedEffort {
                z,
                x0: s.x0,
                cap: s.cap,
                prediction,
            })
        })
        .collect()
}

/// One effort solve at `z` from `x0`, capped at `cap` iterations, cancellable.
fn effort_solve(
    problems: &TaskProblems,
    settings: &SearchSettings,
    z: f64,
    x0: &[f64],
    cap: usize,
) -> Result<Prediction> {
    let mut problem = problems.problem(Goal::Effort { z })?;
    let mut options = settings.predict.clone();
    options.solver.max_iterations = cap;
    settings.cancel.check()?;
    let solve = super::cancel::cancellable(&settings.cancel, &crate::solver::solve);
    Ok(solve_problem_with(&mut problem, x0, &options, &solve))
}

/// One round: every start in `names` at bound `z_lo`, solved in parallel. Named starts whose
/// initial motion equals an earlier one's (tracked postures override the predicted ones) are
/// not solved again: they share its outcome, and their status says so.
fn run_round(
    problems: &TaskProblems,
    postures: &StartPostures,
    other: Option<&Task>,
    settings: &SearchSettings,
    names: &[&str],
    z_lo: f64,
    neighbour_x: &[f64],
) -> Result<Vec<StartRun>> {
    use rayon::prelude::*;
    let built: Vec<StartPoint> = names
        .iter()
        .map(|n| build_start(problems, postures, n, z_lo, neighbour_x))
        .collect::<Result<_>>()?;
    // Which earlier start each one duplicates (minimum-z starts of the same backend only).
    let same_as: Vec<Option<usize>> = (0..built.len())
        .map(|i| match &built[i] {
            StartPoint::MinZ(x) if !IPOPT_STARTS.contains(&names[i]) => (0..i).find(|&k| {
                !IPOPT_STARTS.contains(&names[k])
                    && matches!(&built[k], StartPoint::MinZ(y) if y == x)
            }),
            _ => None,
        })
        .collect();
    let mut jobs: Vec<(usize, StartPoint)> = built
        .into_iter()
        .enumerate()
        .filter(|(i, _)| same_as[*i].is_none())
        .collect();
    // The longest starts first, so that on two threads the short ones fill the other thread
    // instead of the longest one starting last (the outcome does not depend on the order).
    jobs.sort_by_key(|(i, _)| start_weight_rank(names[*i]));
    // The `effort` start first (the cheapest: it starts at the best motion, z fixed): where it
    // stalls infeasible, the other SQP starts of the round stop when they reach its stall
    // point (measured on the study: most starts settle on the same point). The point is known
    // before they begin, so the outcome does not depend on the threads.
    let mut solved: Vec<(usize, StartRun)> = Vec::new();
    let mut join = None;
    if let Some(pos) = jobs.iter().position(|(i, _)| names[*i] == "effort") {
        let (i, b) = jobs.remove(pos);
        let (run, stall_point) = run_built(problems, other, settings, names[i], z_lo, b, None)?;
        join = stall_point.map(|x| super::stall::JoinTarget {
            start: names[i].to_string(),
            x: x.into_iter().chain([z_lo]).collect(),
        });
        solved.push((i, run));
    }
    let rest: Vec<(usize, StartRun)> = jobs
        .into_par_iter()
        .map(|(i, b)| {
            let j = (matches!(b, StartPoint::MinZ(_)) && !IPOPT_STARTS.contains(&names[i]))
                .then(|| join.clone())
                .flatten();
            run_built(problems, other, settings, names[i], z_lo, b, j).map(|(r, _)| (i, r))
        })
        .collect::<Result<_>>()?;
    solved.extend(rest);
    let mut out = Vec::with_capacity(names.len());
    for (i, name) in names.iter().enumerate() {
        let k = same_as[i].unwrap_or(i);
        let (ev, found, solves, minimum) = &solved
            .iter()
            .find(|(j, _)| *j == k)
            .expect("every original start was solved")
            .1;
        if k == i {
            out.push((ev.clone(), found.clone(), *solves, *minimum));
        } else {
            let mut copy = ev.clone();
            copy.start = name.to_string();
            copy.solver_status = format!(
                "not solved again: the same initial motion as `{}` (tracked postures fix it)",
                names[k]
            );
            copy.iterations = 0;
            copy.time_s = 0.0;
            out.push((copy, None, 0, false));
        }
    }
    Ok(out)
}

/// Re-run one certification start at bound `z_lo` from the best motion `neighbour_x` (spline
/// variables; [`super::PercentileResult::neighbour_x`]), as the certified search runs it: for
/// tests and for a user who wants to see a start's outcome again.
pub fn rerun_start(
    task: &Task,
    settings: &SearchSettings,
    name: &str,
    z_lo: f64,
    neighbour_x: &[f64],
) -> Result<(StartEvidence, Option<Prediction>)> {
    let problems = TaskProblems::new(task)?;
    let built = build_start(
        &problems,
        &StartPostures::default(),
        name,
        z_lo,
        neighbour_x,
    )?;
    let other = other_task(task, &[name]);
    let ((ev, p, _, _), _) =
        run_built(&problems, other.as_ref(), settings, name, z_lo, built, None)?;
    Ok((ev, p))
}

/// Whether `method` attaches a certificate.
pub fn is_certified(method: Method) -> bool {
    method == Method::Certified
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_round_hands_out_its_longest_starts_first_and_the_rest_in_the_list_order() {
        let mut names = CERTIFICATION_STARTS.to_vec();
        names.push(OTHER_FORMULATION_START);
        let mut sorted = names.clone();
        sorted.sort_by_key(|n| start_weight_rank(n));
        assert_eq!(sorted[0], OTHER_FORMULATION_START);
        assert_eq!(sorted[1], "tucked");
        let rest: Vec<_> = names
            .iter()
            .filter(|n| **n != OTHER_FORMULATION_START && **n != "tucked")
            .collect();
        assert_eq!(sorted[2..].iter().collect::<Vec<_>>(), rest);
    }

    /// The x of a minimum-z start, or why it was not built.
    fn point(p: StartPoint) -> std::result::Result<Vec<f64>, String> {
        match p {
            StartPoint::MinZ(x) => Ok(x),
            StartPoint::Unavailable(why) => Err(why),
            _ => panic!("not a minimum-z start"),
        }
    }

    #[test]
    fn posture_starts_from_the_shared_postures_are_the_named_starts_bit_for_bit() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/studies/xiang2019");
        for file in ["s05.toml", "s12.toml", "s18.toml"] {
            let task = Task::from_file(&dir.join(file)).unwrap();
            let problems = TaskProblems::new(&task).unwrap();
            let problem = problems.problem(Goal::MinZ).unwrap();
            let postures = StartPostures::default();
            // Two rounds at different bounds: the second reuses the first's postures.
            for z_lo in [0.3, -0.45] {
                for name in ["squat", "stoop", "mixed", "free", TUCKED_START] {
                    let built = point(build_start(&problems, &postures, name, z_lo, &[]).unwrap());
                    let direct = if name == TUCKED_START {
                        tucked_start(&problem, z_lo)
                    } else {
                        named_start(&problem, name, z_lo)
                    }
                    .map_err(|e| e.to_string());
                    let bits = |r: &std::result::Result<Vec<f64>, String>| {
                        r.as_ref()
                            .map(|x| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>())
                            .map_err(|e| e.clone())
                    };
                    assert_eq!(bits(&built), bits(&direct), "{file}: {name} at {z_lo}");
                }
            }
            // Five postures predicted in all: the upright end and the four strategies' starts.
            assert!(postures.end.get().is_some());
            assert_eq!(postures.starts.borrow().len(), 4, "{file}");
        }
    }

    #[test]
    fn postures_predicted_ahead_on_another_thread_are_those_a_round_would_predict() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/studies/xiang2019");
        let names = [
            "neighbour",
            "squat",
            "stoop",
            "free",
            "effort",
            TUCKED_START,
        ];
        for file in ["s05.toml", "s18.toml"] {
            let task = Task::from_file(&dir.join(file)).unwrap();
            let problems = TaskProblems::new(&task).unwrap();
            let problem = problems.problem(Goal::MinZ).unwrap();
            // As the search does: predicted on another thread, beside the direct search.
            let ahead = std::thread::scope(|s| {
                s.spawn(move || StartPostures::predicted(&problem, &names))
                    .join()
                    .unwrap()
            });
            // The upright end and the three strategies' starts (`tucked` takes `free`'s).
            assert!(ahead.end.get().is_some(), "{file}");
            assert_eq!(ahead.starts.borrow().len(), 3, "{file}");
            let lazy = StartPostures::default();
            for name in names
                .into_iter()
                .filter(|n| !["neighbour", "effort"].contains(n))
            {
                let bits = |p: &StartPostures| {
                    point(build_start(&problems, p, name, 0.3, &[]).unwrap())
                        .map(|x| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>())
                };
                assert_eq!(bits(&ahead), bits(&lazy), "{file}: {name}");
            }
            // Building the round's starts predicted nothing more.
            assert_eq!(ahead.starts.borrow().len(), 3, "{file}");
        }
    }
}
