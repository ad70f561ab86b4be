//! `dynlift percentile`, `dynlift max-weight`, `dynlift capable`.

use super::common::{describe_prediction, load_task, JsonAndOverrides};
use super::output::NoFeasibleAnswer;
use dynlift::api;
use dynlift::lifting::task::{check_z, z_of_percentile};
use dynlift::percentile::{Method, PercentileResult, SearchStatus};
use dynlift::strength::Population;
use dynlift::GRAVITY_M_S2;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Search method.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default)]
pub enum MethodArg {
    /// The direct search, then the bracket [z* − 0.01, z*] certified from named starts (squat,
    /// stoop, free and generic postures, the arms tucked at their strength ranges' edge, the
    /// neighbouring motion, an effort solve);
    /// z* moves down when a start finds a lower feasible motion.
    #[default]
    Certified,
    /// z as a design variable: minimise z, then the effort-optimal motion at z*.
    Direct,
    /// Bisection on feasibility.
    Bisect,
    /// The paper's rule: raise z by --step until a solve is feasible.
    Enumerate,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Method {
        match m {
            MethodArg::Certified => Method::Certified,
            MethodArg::Direct => Method::Direct,
            MethodArg::Bisect => Method::Bisect,
            MethodArg::Enumerate => Method::Enumerate,
        }
    }
}

/// Arguments of `dynlift percentile`.
#[derive(clap::Args, Debug)]
pub struct PercentileArgs {
    /// Task file.
    task: PathBuf,
    /// Search method.
    #[arg(long, value_enum, default_value_t = MethodArg::Certified)]
    method: MethodArg,
    /// Step of the enumeration.
    #[arg(long, default_value_t = 0.01)]
    step: f64,
    /// Lowest z searched.
    #[arg(long, allow_negative_numbers = true, default_value_t = -3.0)]
    z_low: f64,
    /// Highest z searched.
    #[arg(long, allow_negative_numbers = true, default_value_t = 5.0)]
    z_high: f64,
    /// Skip each joint's own required z (six extra solves).
    #[arg(long)]
    no_per_joint: bool,
    /// Certified search: also start from the other formulation and, in a build with Ipopt,
    /// from Ipopt (several times slower; the evidence names each start).
    #[arg(long)]
    thorough: bool,
    /// Write the motion at z* (CSV, summary.json, figures) here.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    common: JsonAndOverrides,
}

/// The exit status of a finished search: no percentile that makes the lift possible is exit
/// code 3, a search that failed is an error (exit code 1).
pub fn verdict(r: &PercentileResult) -> anyhow::Result<()> {
    verdict_of(&r.task, &r.status)
}

fn verdict_of(task: &str, status: &SearchStatus) -> anyhow::Result<()> {
    match status {
        SearchStatus::InfeasibleAtUpperBound { .. } => Err(NoFeasibleAnswer(format!(
            "{task}: no strength percentile up to the search bound makes this lift possible (exit code 3)"
        ))
        .into()),
        SearchStatus::Failed { reason } => {
            anyhow::bail!("{task}: the percentile search failed: {reason}")
        }
        SearchStatus::Found | SearchStatus::FeasibleAtLowerBound => Ok(()),
    }
}

/// Human summary of a percentile result.
pub fn describe(r: &PercentileResult) -> String {
    let mut s = String::new();
    match (&r.status, r.z) {
        (SearchStatus::Found, Some(z)) => writeln!(
            s,
            "this lift needs the {:.1}th strength percentile (z = {z:.3}); {:.1} % of the population can do it",
            r.percentile.unwrap_or(f64::NAN),
            r.capable_percent.unwrap_or(f64::NAN)
        )
        .unwrap(),
        // z* is at or below the bound, which need not be the model's −3 (`--z-low`): say
        // what is known, "at least", rather than "practically everyone" of a bound at z = 5.
        (SearchStatus::FeasibleAtLowerBound, Some(z)) => writeln!(
            s,
            "feasible already at the search's lower bound z = {z:.2} ({:.2}th percentile): at least {:.1} % of the population can do it",
            r.percentile.unwrap_or(f64::NAN),
            100.0 - r.percentile.unwrap_or(f64::NAN)
        )
        .unwrap(),
        (SearchStatus::InfeasibleAtUpperBound { blocking, violation }, _) => writeln!(
            s,
            "no strength percentile up to the search bound makes this lift possible: {} is violated by {violation:.3e} even then",
            blocking.name()
        )
        .unwrap(),
        (SearchStatus::Failed { reason }, _) => writeln!(s, "the search failed: {reason}").unwrap(),
        _ => writeln!(s, "no result").unwrap(),
    }
    writeln!(s, "{}", r.certainty).unwrap();
    for a in &r.limiting {
        writeln!(
            s,
            "limiting: {} from {:.2} s to {:.2} s",
            a.direction, a.start_s, a.end_s
        )
        .unwrap();
    }
    if !r.per_joint.is_empty() {
        let parts: Vec<String> = r
            .per_joint
            .iter()
            .map(|j| match j.z {
                Some(z) if j.at_lower_bound => format!("{} ≤ {z:.3} (not limiting)", j.joint),
                Some(z) => format!("{} {z:.3}", j.joint),
                None => format!("{} —", j.joint),
            })
            .collect();
        writeln!(
            s,
            "each joint's own required z (the others unlimited): {}",
            parts.join(", ")
        )
        .unwrap();
    }
    writeln!(
        s,
        "method {}, {} solves, {:.0} ms",
        r.method.name(),
        r.solves,
        r.time_s * 1e3
    )
    .unwrap();
    s
}

pub fn run(args: PercentileArgs) -> anyhow::Result<()> {
    let task = load_task(&args.task, &args.common.overrides)?;
    let r = api::percentile(&api::PercentileRequest {
        method: args.method.into(),
        step: args.step,
        z_low: args.z_low,
        z_high: args.z_high,
        per_joint: !args.no_per_joint,
        thorough: args.thorough,
        ..api::PercentileRequest::new(task.clone())
    })?;
    // The result with the population it is against (JSON and the result directory).
    let v = api::WithPopulation::new(&r, &task);
    if let (Some(dir), Some(p)) = (&args.out, &r.prediction) {
        dynlift::api::write_prediction_dir(dir, &task, p, Some(&v))?;
    }
    if args.common.json {
        outln!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        outln!("strength against: {}", task.population_used().label);
        out!("{}", describe(&r));
        if let Some(p) = &r.prediction {
            if r.z.is_some_and(|z| (p.z - z).abs() > 5e-4) {
                outln!(
                    "the motion shown was computed at z = {:.3}, just above z* (at z* itself the feasible set is a point)",
                    p.z
                );
            }
            for line in p.explanations() {
                outln!("{line}");
            }
            out!("motion at z*: {}", describe_prediction(p));
        }
    }
    verdict(&r)
}

/// Search of `dynlift max-weight`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default)]
pub enum MaxWeightMethodArg {
    /// Regula falsi (Illinois) on the required z as a function of the box weight, with
    /// minimum-z solves; then the effort-optimal motion at the heaviest feasible weight.
    #[default]
    Secant,
    /// Bisection on the box weight, an effort solve at the worker's z for each weight.
    Bisect,
}

impl From<MaxWeightMethodArg> for dynlift::percentile::MaxWeightMethod {
    fn from(m: MaxWeightMethodArg) -> Self {
        match m {
            MaxWeightMethodArg::Secant => Self::Secant,
            MaxWeightMethodArg::Bisect => Self::Bisect,
        }
    }
}

/// Arguments of `dynlift max-weight`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("level").required(true).args(["z", "percentile", "capable"])))]
pub struct MaxWeightArgs {
    /// Task file (its box weight is replaced by the search).
    task: PathBuf,
    /// Strength z-score of the worker (−3 to 5).
    #[arg(long, allow_negative_numbers = true)]
    z: Option<f64>,
    /// Strength percentile of the worker (0–100, exclusive).
    #[arg(long)]
    percentile: Option<f64>,
    /// The share of the population that must be able to lift the box, % ("75": 75 % of the
    /// population, i.e. the 25th-percentile worker).
    #[arg(long)]
    capable: Option<f64>,
    /// Population the z, percentile or share is of: female, male (the subject's age group) or
    /// e.g. female-55-65; replaces the task's database.
    #[arg(long, conflicts_with = "db")]
    population: Option<String>,
    /// Upper end of the search, N.
    #[arg(long, default_value_t = 1000.0)]
    max_n: f64,
    /// Search tolerance: the width of the final bracket [feasible, infeasible], N.
    #[arg(long, default_value_t = 0.5)]
    tolerance_n: f64,
    /// Search method.
    #[arg(long, value_enum, default_value_t)]
    method: MaxWeightMethodArg,
    /// Write the motion at the heaviest weight here.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    common: JsonAndOverrides,
}

pub fn run_max_weight(args: MaxWeightArgs) -> anyhow::Result<()> {
    let mut task = load_task(&args.task, &args.common.overrides)?;
    if let Some(p) = &args.population {
        let own = task.subject_population(&args.task.display().to_string())?;
        task.strength.database = Population::parse(p, own.age, "--population")?.database_name();
    }
    let z = match (args.z, args.percentile, args.capable) {
        (Some(z), _, _) => check_z("--z", "z", z)?,
        (_, Some(p), _) => z_of_percentile("--percentile", "percentile", p)?,
        (_, _, Some(c)) => z_of_capable(c)?,
        _ => anyhow::bail!("give a strength level: --z, --percentile or --capable"),
    };
    let r = api::max_weight(&api::MaxWeightRequest {
        task: task.clone(),
        z,
        max_n: args.max_n,
        tolerance_n: args.tolerance_n,
        method: args.method.into(),
    })?;
    let v = api::WithPopulation::new(&r, &task);
    let used = &v.population;
    if let (Some(dir), Some(p), Some(w)) = (&args.out, &r.prediction, r.max_weight_n) {
        let mut t = task.clone();
        t.box_.weight_n = w;
        dynlift::api::write_prediction_dir(dir, &t, p, Some(&v))?;
    }
    if args.common.json {
        outln!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        describe_max_weight(&r, z, &used.label)?;
    }
    if r.max_weight_n.is_none() {
        return Err(NoFeasibleAnswer(format!(
            "{}: no box weight can be lifted at z = {z:.2}, not even none (exit code 3)",
            task.name
        ))
        .into());
    }
    Ok(())
}

/// The worker's z of `--capable C`: the (100 − C)th-percentile worker. The error names the
/// share the user gave and its own allowed range (0.00003–99.865 %, the percentiles'
/// 0.135–99.99997 % read from the other end), not the percentile it was turned into.
fn z_of_capable(c: f64) -> dynlift::Result<f64> {
    let (lo, hi) = dynlift::lifting::task::Z_RANGE;
    let (c_lo, c_hi) = (
        100.0 - dynlift::strength::percentile_from_z(hi),
        100.0 - dynlift::strength::percentile_from_z(lo),
    );
    let allowed = format!("allowed {c_lo:.5}–{c_hi:.3} % (the worker's z {hi} to {lo})");
    let shown = dynlift::error::number(c);
    if !c.is_finite() || c <= 0.0 || c >= 100.0 {
        return Err(dynlift::Error::input(
            "--capable",
            "capable",
            format!("{shown} % is not strictly between 0 and 100 %; {allowed}"),
        ));
    }
    z_of_percentile("--capable", "capable", 100.0 - c).map_err(|_| {
        dynlift::Error::input(
            "--capable",
            "capable",
            format!("{shown} % is outside the strength model's range; {allowed}"),
        )
    })
}

fn describe_max_weight(
    r: &dynlift::percentile::MaxWeightResult,
    z: f64,
    population: &str,
) -> anyhow::Result<()> {
    let pct = dynlift::strength::percentile_from_z(z);
    match r.max_weight_n {
        Some(w) => {
            outln!(
                "the heaviest box for a {pct:.1}th-percentile worker (z = {z:.2}; {:.1} % of {population} are at least as strong) is {w:.1} N ({:.1} kg); {} search, {} solves, {:.0} ms",
                100.0 - pct,
                w / GRAVITY_M_S2,
                r.method.name(),
                r.solves,
                r.time_s * 1e3
            );
            outln!("{}", r.certainty);
        }
        None => {
            let (f, v) = r
                .blocking_without_box
                .expect("set when no weight is feasible");
            outln!(
                "not even the lift without a box is feasible at z = {z:.2} ({population}): {} is violated by {v:.3e}",
                f.name()
            )
        }
    }
    Ok(())
}

/// Arguments of `dynlift capable`.
#[derive(clap::Args, Debug)]
pub struct CapableArgs {
    /// Task file.
    task: PathBuf,
    /// Every population (women and men of every age group), not only the subject's age group.
    #[arg(long)]
    all: bool,
    /// A workforce mix whose combined share is given, e.g. female=0.4,male=0.6 (populations as
    /// for --population; fractions sum to 1).
    #[arg(long)]
    workforce: Option<String>,
    /// Skip each joint's own share (six extra solves per population).
    #[arg(long)]
    no_per_joint: bool,
    #[command(flatten)]
    common: JsonAndOverrides,
}

pub fn run_capable(args: CapableArgs) -> anyhow::Result<()> {
    let task = load_task(&args.task, &args.common.overrides)?;
    let r = api::capable(&api::CapableRequest {
        task,
        all: args.all,
        workforce: args.workforce,
        per_joint: !args.no_per_joint,
    })?;
    if args.common.json {
        outln!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        out!("{}", r.to_table());
    }
    // Exit code 3 when no population has anyone strong enough (every search ended infeasible
    // at the upper bound); a failed search is an error.
    if let Some(failed) = r
        .populations
        .iter()
        .find(|p| matches!(p.status, SearchStatus::Failed { .. }))
    {
        return verdict_of(&r.task, &failed.status);
    }
    match r.populations.first() {
        Some(first)
            if r.populations
                .iter()
                .all(|p| matches!(p.status, SearchStatus::InfeasibleAtUpperBound { .. })) =>
        {
            verdict_of(&r.task, &first.status)
        }
        _ => Ok(()),
    }
}
