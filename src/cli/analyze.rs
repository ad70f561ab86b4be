//! `dynlift analyze TRIAL …`: the measured lift's own answer, one result per repetition; and
//! the trial options shared with `dynlift posture from-markers`.

use dynlift::api::capture::AnalyzedRepetition;
use dynlift::capture::plates::read_plates;
use dynlift::capture::{
    import_trial, EventRequest, ImportOptions, ImportedTrial, LengthUnit, MarkerFormat, MarkerMap,
    MarkerModelConstants, RepetitionSettings, Side, SignedAxis,
};
use dynlift::error::check_range;
use dynlift::model::{Model, SubjectSpec};
use dynlift::report::figures::capture::write_lift_figures;
use dynlift::strength::StrengthDb;
use dynlift::Error;
use std::fmt::Write as _;
use std::path::PathBuf;

/// How to read a trial: file, format, names, axes, gaps, filter, events.
#[derive(clap::Args, Debug)]
pub struct TrialArgs {
    /// Marker file (C3D, OpenSim TRC or OptiTrack Motive CSV).
    pub file: PathBuf,
    /// File format (default: from the extension).
    #[arg(long, value_parser = ["c3d", "trc", "motive-csv"])]
    pub format: Option<String>,
    /// Marker map (TOML: landmark = marker name(s)) over the default names.
    #[arg(long)]
    pub markers: Option<PathBuf>,
    /// Body side whose markers are used.
    #[arg(long, value_parser = ["right", "left"], default_value = "right")]
    pub side: String,
    /// Length unit of the file, overriding its header (m, cm, mm).
    #[arg(long)]
    pub units: Option<String>,
    /// Lab axis pointing up, e.g. +Y or +Z (default: detected from the body).
    #[arg(long, allow_hyphen_values = true)]
    pub up: Option<String>,
    /// Lab axis pointing forward, e.g. -X (default: detected from heel → toe).
    #[arg(long, allow_hyphen_values = true)]
    pub forward: Option<String>,
    /// Longest marker gap filled by interpolation, s (0–2).
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
    pub max_gap: f64,
    /// Low-pass cutoff of markers and plates, Hz (zero-lag Butterworth; 0 = no filter).
    #[arg(long, default_value_t = 6.0, allow_negative_numbers = true)]
    pub cutoff: f64,
    /// Box marker names, comma-separated (default: markers whose name starts with "box", e.g.
    /// BOX:FARDL or a rigid body "Box").
    #[arg(long, value_delimiter = ',')]
    pub box_markers: Option<Vec<String>>,
    /// Event frames as the file numbers them: `start=N,end=M[,mid=K]` (mid strictly between,
    /// within 2 % of the duration or one frame of halfway; default halfway).
    #[arg(long, conflicts_with_all = ["events", "window"])]
    pub frames: Option<String>,
    /// Find every lift (`auto`): from the box markers, else from the hands.
    #[arg(long, value_parser = ["auto"])]
    pub events: Option<String>,
    /// A lift window by hand, s: `START..END`.
    #[arg(long, conflicts_with = "events")]
    pub window: Option<String>,
    /// The repetition to use (1-based; see the list of lifts found).
    #[arg(long, conflicts_with = "all_reps")]
    pub rep: Option<usize>,
    /// Use every repetition found.
    #[arg(long)]
    pub all_reps: bool,
    /// A static (standing) calibration trial of the same subject and marker set: standing
    /// still, upright, legs straight, arms hanging straight, feet flat. Its segment lengths
    /// build the model (instead of the stature-based ones) and its standing offsets are
    /// subtracted from the measured angles (docs/MOTION_CAPTURE.md §7).
    #[arg(long = "static", value_name = "FILE")]
    pub static_trial: Option<PathBuf>,
}

fn parse_window(text: &str) -> dynlift::Result<EventRequest> {
    let bad = || {
        Error::input(
            "command line",
            "--window",
            format!("{text:?} is not START..END in seconds, e.g. 2.5..4.1"),
        )
    };
    let (a, b) = text.split_once("..").ok_or_else(bad)?;
    let start_s: f64 = a.trim().parse().map_err(|_| bad())?;
    let end_s: f64 = b.trim().parse().map_err(|_| bad())?;
    Ok(EventRequest::Window { start_s, end_s })
}

fn parse_axis(flag: &str, text: &Option<String>) -> dynlift::Result<Option<SignedAxis>> {
    text.as_deref()
        .map(|t| {
            SignedAxis::parse(t).ok_or_else(|| {
                Error::input(
                    "command line",
                    flag,
                    format!("{t:?} is not an axis; allowed: +X, -X, +Y, -Y, +Z, -Z"),
                )
            })
        })
        .transpose()
}

/// Import options from the trial arguments; `events` is the request the caller settled on.
pub fn import_options(
    a: &TrialArgs,
    model: &Model,
    events: EventRequest,
) -> anyhow::Result<ImportOptions> {
    let side = if a.side == "left" {
        Side::Left
    } else {
        Side::Right
    };
    let mut options = ImportOptions::new(MarkerModelConstants::from_model(model));
    options.side = side;
    options.format = a.format.as_deref().and_then(MarkerFormat::parse);
    if let Some(u) = &a.units {
        options.units = Some(LengthUnit::parse(u).ok_or_else(|| {
            Error::input(
                "command line",
                "--units",
                format!("unknown unit {u:?}; allowed: m, cm, mm"),
            )
        })?);
    }
    if let Some(path) = &a.markers {
        let text = dynlift::error::read_text_limited(
            path,
            dynlift::capture::names::MAX_MARKER_MAP_BYTES,
            "marker map",
        )?;
        options.marker_map = Some(MarkerMap::from_toml(
            &text,
            &path.display().to_string(),
            side,
        )?);
    }
    options.up = parse_axis("--up", &a.up)?;
    options.forward = parse_axis("--forward", &a.forward)?;
    check_range("command line", "--max-gap", a.max_gap, 0.0, 2.0, "s")?;
    options.max_gap_s = a.max_gap;
    check_range("command line", "--cutoff", a.cutoff, 0.0, 1000.0, "Hz")?;
    options.filter_cutoff_hz = (a.cutoff > 0.0).then_some(a.cutoff);
    options.box_markers = a.box_markers.clone();
    options.events = events;
    options.rep = a.rep.unwrap_or(1);
    Ok(options)
}

/// The event request of the trial arguments (`default_auto`: find lifts when none is asked).
pub fn event_request(
    a: &TrialArgs,
    default_auto: bool,
    parse_frames: impl Fn(&str) -> dynlift::Result<EventRequest>,
) -> dynlift::Result<EventRequest> {
    Ok(match (&a.frames, &a.window, &a.events) {
        (Some(f), _, _) => parse_frames(f)?,
        (None, Some(w), _) => parse_window(w)?,
        (None, None, Some(_)) => EventRequest::Auto(RepetitionSettings::default()),
        (None, None, None) if default_auto || a.rep.is_some() || a.all_reps => {
            EventRequest::Auto(RepetitionSettings::default())
        }
        (None, None, None) => EventRequest::None,
    })
}

/// A male model of the given stature and mass, validated.
pub fn subject_model(stature: f64, mass: f64) -> anyhow::Result<Model> {
    let spec = SubjectSpec::male(stature, mass);
    spec.validate("command line (--stature, --mass)")?;
    Ok(Model::new(&spec)?)
}

/// Import the trial with the model of the given stature, or (without one) with the stature
/// whose hip height matches the markers' leg length (two passes). With a static trial
/// (`--static`), the model's segment lengths and the stature (when not given) come from it,
/// and its standing offsets are subtracted from the trial's angles. Returns the trial, the
/// model and where the stature came from.
pub fn import_with_model(
    a: &TrialArgs,
    stature: Option<f64>,
    mass: f64,
    events: EventRequest,
) -> anyhow::Result<(ImportedTrial, Model, &'static str)> {
    if let Some(path) = &a.static_trial {
        return import_with_standing(a, path, stature, mass, events);
    }
    Ok(match stature {
        Some(s) => {
            let model = subject_model(s, mass)?;
            let opts = import_options(a, &model, events)?;
            (import_trial(&a.file, &opts)?, model, "given")
        }
        None => {
            let provisional = subject_model(1.75, mass)?;
            let first = import_trial(&a.file, &import_options(a, &provisional, events)?)?;
            let est = stature_from_hip_height(&first, &provisional);
            let model = subject_model(est, mass)?;
            let opts = import_options(a, &model, events)?;
            (
                import_trial(&a.file, &opts)?,
                model,
                "estimated from the markers",
            )
        }
    })
}

/// The stature whose model hip height matches the trial's (thigh + shank + ankle height), m,
/// within 1.2–2.3; 1.75 when a length is missing.
fn stature_from_hip_height(trial: &ImportedTrial, provisional: &Model) -> f64 {
    trial
        .segment_lengths
        .hip_height_m()
        .map(|h| h * provisional.subject.stature_m / provisional.hip_height_m)
        .unwrap_or(1.75)
        .clamp(1.2, 2.3)
}

/// [`import_with_model`] with a static trial.
fn import_with_standing(
    a: &TrialArgs,
    path: &std::path::Path,
    stature: Option<f64>,
    mass: f64,
    events: EventRequest,
) -> anyhow::Result<(ImportedTrial, Model, &'static str)> {
    use dynlift::capture::standing::{apply_standing, calibrate_standing, subject_with_lengths};
    let static_options = |model: &Model| -> anyhow::Result<ImportOptions> {
        let mut o = import_options(a, model, EventRequest::None)?;
        // The box is not part of a standing trial.
        o.box_markers = Some(Vec::new());
        Ok(o)
    };
    let provisional = subject_model(stature.unwrap_or(1.75), mass)?;
    let first = import_trial(path, &static_options(&provisional)?)?;
    let (stature, note) = match stature {
        Some(s) => (s, "given"),
        None => (
            stature_from_hip_height(&first, &provisional),
            "estimated from the static trial",
        ),
    };
    let base = subject_model(stature, mass)?.subject;
    let (spec, left_out) = subject_with_lengths(&first.segment_lengths, &base);
    let model = Model::new(&spec)?;
    let standing = import_trial(path, &static_options(&model)?)?;
    let pelvis = standing
        .markers_used
        .keys()
        .any(|l| *l == dynlift::capture::Landmark::Asis)
        && standing
            .markers_used
            .keys()
            .any(|l| *l == dynlift::capture::Landmark::Psis);
    let calibration = calibrate_standing(&standing, &model, pelvis)?;
    let mut trial = import_trial(&a.file, &import_options(a, &model, events)?)?;
    apply_standing(&mut trial, &calibration);
    trial.warnings.extend(standing.warnings.iter().cloned());
    for l in left_out {
        trial.warnings.push(format!(
            "{}: segment length left out of the model (stature-based instead): {l}",
            path.display()
        ));
    }
    Ok((trial, model, note))
}

/// Arguments of `dynlift analyze`.
#[derive(clap::Args, Debug)]
pub struct AnalyzeArgs {
    #[command(flatten)]
    trial: TrialArgs,
    /// Body mass, kg (30–250).
    #[arg(long, allow_negative_numbers = true)]
    mass: f64,
    /// Stature, m (default: estimated from the markers' leg length).
    #[arg(long, allow_negative_numbers = true)]
    stature: Option<f64>,
    /// Box weight, N (0–1000); on the hands between lift-off and placement.
    #[arg(long, allow_negative_numbers = true)]
    box_weight: f64,
    /// Force-plate file(s): Motive force-plate CSV, C3D with FORCE_PLATFORM, or plain CSV
    /// (time, fx, fy, fz, cop_x, cop_y, cop_z); give several for several plates.
    #[arg(long)]
    plates: Vec<PathBuf>,
    /// Strength database: a built-in name or a file.
    #[arg(long, default_value = "default-male")]
    strength: String,
    /// Write figures (SVG) and analysis.json into this directory.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the result as JSON.
    #[arg(long)]
    json: bool,
}

fn no_frames(_: &str) -> dynlift::Result<EventRequest> {
    Err(Error::input(
        "command line",
        "--frames",
        "use --window START..END (s) with analyze",
    ))
}

pub fn run(a: AnalyzeArgs) -> anyhow::Result<()> {
    check_range(
        "command line",
        "--box-weight",
        a.box_weight,
        0.0,
        dynlift::lifting::task::MAX_BOX_WEIGHT_N,
        "N",
    )?;
    let events = event_request(&a.trial, true, no_frames)?;
    let (trial, model, stature_note) = import_with_model(&a.trial, a.stature, a.mass, events)?;
    let db = {
        let p = std::path::Path::new(&a.strength);
        if p.exists() {
            StrengthDb::from_file(p)?
        } else {
            StrengthDb::builtin(&a.strength)?
        }
    };
    let cutoff = (a.trial.cutoff > 0.0).then_some(a.trial.cutoff);
    let plates = a
        .plates
        .iter()
        .map(|p| read_plates(p))
        .collect::<dynlift::Result<Vec<_>>>()?;
    if let Some(r) = a.trial.rep {
        if r == 0 || r > trial.lifts.len() {
            return Err(Error::input(
                "command line",
                "--rep",
                format!(
                    "repetition {r} does not exist: {} lift(s) found",
                    trial.lifts.len()
                ),
            )
            .into());
        }
    }
    let reps = a.trial.rep.map(|r| vec![r]);
    let mut json = dynlift::api::capture::analyze_trial(
        &trial,
        &model,
        stature_note,
        &db,
        plates,
        cutoff,
        a.box_weight,
        reps.as_deref(),
    )?;
    let warnings = json.warnings.clone();
    let mut written = Vec::new();
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        for r in &json.repetitions {
            written.extend(write_lift_figures(
                dir,
                &format!("rep{}", r.rep),
                &r.analysis,
            )?);
        }
    }
    json.figures = written.iter().map(|p| p.display().to_string()).collect();
    if let Some(dir) = &a.out {
        dynlift::files::atomic::write_json(&dir.join("analysis.json"), &json)?;
    }
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&json)?);
        return Ok(());
    }
    let mut o = String::new();
    writeln!(
        o,
        "{}: {} frames at {} Hz; stature {:.3} m ({stature_note}), mass {:.1} kg, box {:.1} N",
        trial.source,
        trial.times_s.len(),
        trial.rate_hz,
        model.subject.stature_m,
        model.subject.mass_kg,
        a.box_weight
    )?;
    if let Some(st) = &trial.standing {
        writeln!(
            o,
            "segment lengths from the static trial {st} (spine {:.3}, upper arm {:.3}, forearm \
             {:.3}, thigh {:.3}, shank {:.3} m)",
            model.segment(dynlift::model::SegmentId::Spine).length_m,
            model.segment(dynlift::model::SegmentId::UpperArm).length_m,
            model.segment(dynlift::model::SegmentId::Forearm).length_m,
            model.segment(dynlift::model::SegmentId::Thigh).length_m,
            model.segment(dynlift::model::SegmentId::Shank).length_m,
        )?;
    }
    writeln!(
        o,
        "{} lift(s) found from the {}",
        trial.lifts.len(),
        match trial.lift_signal {
            Some(dynlift::capture::LiftSignal::Box) => "box markers",
            Some(dynlift::capture::LiftSignal::Hands) => "hands",
            None => "window given",
        }
    )?;
    for AnalyzedRepetition {
        rep: r,
        analysis: an,
    } in &json.repetitions
    {
        writeln!(
            o,
            "\nrep {r}: {:.3}–{:.3} s: required z = {:.3} ({:.1}th percentile), limited by the {} \
             ({:.3}–{:.3} s)",
            an.start_s,
            an.end_s,
            an.z,
            an.percentile,
            an.limiting_joint,
            an.limiting_interval_s[0],
            an.limiting_interval_s[1]
        )?;
        writeln!(
            o,
            "  {:<9} {:>8} {:>8} {:>11}  direction",
            "joint", "max z", "at s", "torque N·m"
        )?;
        for j in &an.joints {
            writeln!(
                o,
                "  {:<9} {:>8.3} {:>8.3} {:>11.1}  {}",
                j.joint, j.max_z, j.at_s, j.torque_n_m, j.direction
            )?;
        }
        if let Some(p) = &an.plates {
            writeln!(o, "  {}", plate_line(p))?;
        }
        if an.frames_out_of_strength_range > 0 {
            writeln!(
                o,
                "  note: {} frames lay outside a strength surface's valid range (clamped)",
                an.frames_out_of_strength_range
            )?;
        }
    }
    for w in &warnings {
        writeln!(o, "warning: {w}")?;
    }
    for p in &written {
        writeln!(o, "wrote {}", p.display())?;
    }
    out!("{o}");
    Ok(())
}

/// The plates' line of the text output: what each number is, or why there is none (a
/// correlation of a constant force, no loaded frame), never "NaN".
fn plate_line(p: &dynlift::capture::analysis::PlateComparison) -> String {
    let lift_frames = p.measured_grf_n.len();
    if p.frames == 0 && p.frames_without_sample == lift_frames {
        return format!(
            "plates (0 frames): the plate files have no sample in the lift's {lift_frames} \
             frames: nothing to compare"
        );
    }
    if p.frames == 0 {
        return format!(
            "plates ({} frames): no frame of the lift has a loaded plate (vertical force > 0): \
             nothing to compare",
            p.frames
        );
    }
    // An RMS the library could not compute (not finite) is said, not printed as "inf".
    let newtons = |x: Option<f64>| {
        x.map_or_else(
            || "undefined (not finite)".to_string(),
            |x| format!("{x:.1} N"),
        )
    };
    let (rms_v, rms_h) = (newtons(p.rms_vertical_n), newtons(p.rms_horizontal_n));
    let pct = |x: Option<f64>| x.map_or_else(|| "–".to_string(), |x| format!("{x:.1}"));
    let cop = p.rms_cop_zmp_m.map_or_else(
        || "CoP−ZMP: no CoP at the loaded frames".to_string(),
        |c| format!("CoP−ZMP RMS {c:.3} m"),
    );
    let lag = p.lag_s.map_or_else(
        || "lag undefined (no shift has a correlation)".to_string(),
        |l| format!("lag {l:+.3} s"),
    );
    let frames = match p.frames_without_sample {
        0 => format!("{} frames", p.frames),
        k => format!(
            "{} frames; {k} of the lift's {lift_frames} have no plate sample",
            p.frames
        ),
    };
    format!(
        "plates ({frames}): vertical GRF RMS error {rms_v} ({} % BW, {} % of measured), {}; \
         horizontal {rms_h} ({} % BW), {}; {cop}; {lag}",
        pct(p.rms_vertical_pct_bw),
        pct(p.rms_vertical_pct_of_measured),
        p.correlation_vertical,
        pct(p.rms_horizontal_pct_bw),
        p.correlation_horizontal,
    )
}
