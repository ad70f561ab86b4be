//! Figures of a measured lift's analysis (plain SVG line charts, drawn from what the analysis
//! computed): required z of each joint over time with the whole-body z*, the model's GRF
//! against the plates', and the CoP against the ZMP. Non-finite samples break the lines.

use crate::capture::analysis::{LiftAnalysis, LIMITED_JOINTS};
use crate::files::write_atomic;
use crate::report::html::escape;
use crate::Result;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const COLOURS: [&str; 8] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#17becf", "#7f7f7f",
];

struct Series<'a> {
    label: String,
    values: &'a [f64],
    dashed: bool,
}

impl<'a> Series<'a> {
    /// A solid line.
    fn solid(label: impl Into<String>, values: &'a [f64]) -> Self {
        Series {
            label: label.into(),
            values,
            dashed: false,
        }
    }

    /// A dashed line.
    fn dashed(label: impl Into<String>, values: &'a [f64]) -> Self {
        Series {
            label: label.into(),
            values,
            dashed: true,
        }
    }
}

fn chart(title: &str, y_label: &str, t: &[f64], series: &[Series]) -> String {
    let (w, h, l, r, top, bottom) = (760.0, 420.0, 70.0, 170.0, 40.0, 50.0);
    let finite = |v: &&f64| v.is_finite();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for v in s.values.iter().filter(finite) {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        hi = lo + 1.0;
    }
    let pad = 0.05 * (hi - lo);
    let (lo, hi) = (lo - pad, hi + pad);
    let (t0, t1) = (
        t.first().copied().unwrap_or(0.0),
        t.last().copied().unwrap_or(1.0),
    );
    let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
    let x = |tv: f64| l + (tv - t0) / (t1 - t0) * (w - l - r);
    let y = |v: f64| top + (hi - v) / (hi - lo) * (h - top - bottom);
    let mut s = String::new();
    let _ = write!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\
         <text x=\"{l}\" y=\"24\" font-size=\"15\">{}</text>",
        escape(title)
    );
    let _ = write!(
        s,
        "<rect x=\"{l}\" y=\"{top}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#444\"/>",
        w - l - r,
        h - top - bottom
    );
    for k in 0..=4 {
        let v = lo + (hi - lo) * k as f64 / 4.0;
        let tv = t0 + (t1 - t0) * k as f64 / 4.0;
        let _ = write!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{v:.2}</text>\
             <text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{tv:.2}</text>",
            l - 6.0,
            y(v) + 4.0,
            x(tv),
            h - bottom + 16.0
        );
    }
    let _ = write!(
        s,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">time (s)</text>\
         <text x=\"16\" y=\"{}\" transform=\"rotate(-90 16 {})\" text-anchor=\"middle\">{}</text>",
        (l + w - r) / 2.0,
        h - 12.0,
        h / 2.0,
        h / 2.0,
        escape(y_label)
    );
    for (k, se) in series.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        let dash = if se.dashed {
            " stroke-dasharray=\"6 4\""
        } else {
            ""
        };
        let mut d = String::new();
        let mut pen = false;
        for (tv, v) in t.iter().zip(se.values) {
            if v.is_finite() {
                let _ = write!(
                    d,
                    "{}{:.1},{:.1} ",
                    if pen { "L" } else { "M" },
                    x(*tv),
                    y(*v)
                );
                pen = true;
            } else {
                pen = false;
            }
        }
        let _ = write!(
            s,
            "<path d=\"{d}\" fill=\"none\" stroke=\"{c}\" stroke-width=\"1.6\"{dash}/>\
             <line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{c}\" stroke-width=\"2\"{dash}/>\
             <text x=\"{}\" y=\"{}\">{}</text>",
            w - r + 10.0,
            top + 10.0 + 18.0 * k as f64,
            w - r + 34.0,
            top + 10.0 + 18.0 * k as f64,
            w - r + 40.0,
            top + 14.0 + 18.0 * k as f64,
            escape(&se.label)
        );
    }
    s.push_str("</svg>\n");
    s
}

/// Write `{stem}_required_z.svg`, `{stem}_grf.svg` and, with plates, `{stem}_cop_zmp.svg`
/// into `dir`; returns the files written.
pub fn write_lift_figures(dir: &Path, stem: &str, a: &LiftAnalysis) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let t = &a.times_s;
    let joints: Vec<Vec<f64>> = (0..6)
        .map(|k| {
            a.required_z
                .iter()
                .map(|z| z[k].clamp(-10.0, 10.0))
                .collect()
        })
        .collect();
    let zline = vec![a.z; t.len()];
    let mut series: Vec<Series> = LIMITED_JOINTS
        .iter()
        .zip(&joints)
        .map(|((_, j), v)| Series::solid(j.name(), v))
        .collect();
    series.push(Series::dashed(format!("z* = {:.3}", a.z), &zline));
    let title = format!(
        "Required z per joint ({} limits, z* = {:.3}, {:.1}th percentile)",
        a.limiting_joint, a.z, a.percentile
    );
    let mut write_chart = |name: &str, title: &str, y_label: &str, s: &[Series]| -> Result<()> {
        let p = dir.join(format!("{stem}_{name}.svg"));
        write_atomic(&p, chart(title, y_label, t, s).as_bytes())?;
        out.push(p);
        Ok(())
    };
    write_chart("required_z", &title, "required z", &series)?;

    let mv: Vec<f64> = a.grf_n.iter().map(|g| g[1]).collect();
    let mh: Vec<f64> = a.grf_n.iter().map(|g| g[0]).collect();
    let mut s = vec![
        Series::solid("model vertical", &mv),
        Series::solid("model horizontal", &mh),
    ];
    let (pv, ph): (Vec<f64>, Vec<f64>) = match &a.plates {
        Some(p) => (
            p.measured_grf_n.iter().map(|g| g[1]).collect(),
            p.measured_grf_n.iter().map(|g| g[0]).collect(),
        ),
        None => (Vec::new(), Vec::new()),
    };
    if a.plates.is_some() {
        s.push(Series::dashed("plate vertical", &pv));
        s.push(Series::dashed("plate horizontal", &ph));
    }
    write_chart("grf", "Ground reaction force", "GRF (N)", &s)?;
    if let Some(pl) = &a.plates {
        let s = [
            Series::solid("model ZMP", &a.zmp_z_m),
            Series::dashed("plate CoP", &pl.measured_cop_z_m),
        ];
        write_chart(
            "cop_zmp",
            "CoP vs ZMP (forward)",
            "forward position (m)",
            &s,
        )?;
    }
    Ok(out)
}
