//! Which marker in the file stands for which landmark of the model.
//!
//! Defaults (right side; the left side swaps the leading R for L): shoulder RSHO | RACR,
//! elbow RELB | RLEL, wrist RWRI | RWRA | RWRB | RWR, hip RGTR | RHIP | RTRO, knee RKNE | RKNEE,
//! ankle RANK | RLMAL, heel RHEE | RHEEL, toe RTOE | RMT2, back C7 | CV7 (optional, no side),
//! pelvis RASI | RASIS and RPSI | RPSIS (optional; together they give the pelvis rotation β).
//! The first candidate present in the file wins. Names match case-insensitively and ignore a
//! "Subject:" prefix (Vicon, Motive); a marker of exactly the candidate's name is taken before
//! those, and two markers that match a candidate only so (`BODY1:RKNE` and `BODY2:RKNE`, two
//! subjects of one take; `RKNE` and `rkne`) are an error naming both. A TOML map file overrides the candidates per landmark:
//!
//! ```toml
//! side = "left"            # optional, default from the caller
//! [markers]
//! shoulder = "L.Shoulder"
//! wrist = ["LWRA", "LWRB"] # candidates in order
//! ```

use super::MarkerTrial;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Body side whose markers are used.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// Right-side markers (R…).
    #[default]
    Right,
    /// Left-side markers (L…).
    Left,
}

/// A landmark of the sagittal model that a marker stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Landmark {
    /// Shoulder (acromion), end of the model's spine link.
    Shoulder,
    /// Elbow (lateral epicondyle).
    Elbow,
    /// Wrist (styloid processes); the model's grip lies beyond it.
    Wrist,
    /// Hip (greater trochanter), where spine, pelvis and thigh meet in the model.
    Hip,
    /// Knee (lateral femoral epicondyle).
    Knee,
    /// Ankle (lateral malleolus).
    Ankle,
    /// Heel (calcaneus).
    Heel,
    /// Toe (second metatarsal head).
    Toe,
    /// Seventh cervical vertebra (optional).
    C7,
    /// Anterior superior iliac spine (optional; with the PSIS it gives the pelvis rotation β).
    Asis,
    /// Posterior superior iliac spine (optional; see `Asis`).
    Psis,
}

impl Landmark {
    /// All landmarks, required ones first.
    pub const ALL: [Landmark; 11] = [
        Landmark::Shoulder,
        Landmark::Elbow,
        Landmark::Wrist,
        Landmark::Hip,
        Landmark::Knee,
        Landmark::Ankle,
        Landmark::Heel,
        Landmark::Toe,
        Landmark::C7,
        Landmark::Asis,
        Landmark::Psis,
    ];

    /// True for landmarks the import cannot do without.
    pub fn required(self) -> bool {
        !matches!(self, Landmark::C7 | Landmark::Asis | Landmark::Psis)
    }

    /// Lower-case name used in map files and messages.
    pub fn key(self) -> &'static str {
        match self {
            Landmark::Shoulder => "shoulder",
            Landmark::Elbow => "elbow",
            Landmark::Wrist => "wrist",
            Landmark::Hip => "hip",
            Landmark::Knee => "knee",
            Landmark::Ankle => "ankle",
            Landmark::Heel => "heel",
            Landmark::Toe => "toe",
            Landmark::C7 => "c7",
            Landmark::Asis => "asis",
            Landmark::Psis => "psis",
        }
    }
}

/// Largest marker-map TOML file read (`analyze --markers`), bytes: a map is a few lines per
/// landmark, so 4 MB only refuses what is not one (e.g. a device read without end).
pub const MAX_MARKER_MAP_BYTES: u64 = 4_000_000;

/// Candidate marker names per landmark.
#[derive(Clone, Debug, PartialEq)]
pub struct MarkerMap {
    /// Side the map is for.
    pub side: Side,
    /// Candidates per landmark, tried in order.
    pub candidates: BTreeMap<Landmark, Vec<String>>,
}

impl MarkerMap {
    /// The default names for one side.
    pub fn defaults(side: Side) -> Self {
        let s = match side {
            Side::Right => "R",
            Side::Left => "L",
        };
        let sided = |names: &[&str]| names.iter().map(|n| format!("{s}{n}")).collect::<Vec<_>>();
        let mut candidates = BTreeMap::new();
        candidates.insert(Landmark::Shoulder, sided(&["SHO", "ACR"]));
        candidates.insert(Landmark::Elbow, sided(&["ELB", "LEL"]));
        candidates.insert(Landmark::Wrist, sided(&["WRI", "WRA", "WRB", "WR"]));
        candidates.insert(Landmark::Hip, sided(&["GTR", "HIP", "TRO"]));
        candidates.insert(Landmark::Knee, sided(&["KNE", "KNEE"]));
        candidates.insert(Landmark::Ankle, sided(&["ANK", "LMAL"]));
        candidates.insert(Landmark::Heel, sided(&["HEE", "HEEL"]));
        candidates.insert(Landmark::Toe, sided(&["TOE", "MT2"]));
        candidates.insert(Landmark::C7, vec!["C7".into(), "CV7".into()]);
        candidates.insert(Landmark::Asis, sided(&["ASI", "ASIS"]));
        candidates.insert(Landmark::Psis, sided(&["PSI", "PSIS"]));
        Self { side, candidates }
    }

    /// Parse a TOML map file's text over the defaults of `side` (the file's own `side`, if
    /// given, wins). `source` names the file in errors.
    pub fn from_toml(text: &str, source: &str, side: Side) -> Result<Self> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct File {
            side: Option<Side>,
            #[serde(default)]
            markers: BTreeMap<String, OneOrMany>,
        }
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum OneOrMany {
            One(String),
            Many(Vec<String>),
        }
        let file: File =
            toml::from_str(text).map_err(|e| Error::input(source, "marker map", e.to_string()))?;
        let mut map = Self::defaults(file.side.unwrap_or(side));
        for (key, names) in file.markers {
            let landmark = Landmark::ALL
                .into_iter()
                .find(|l| l.key() == key.to_ascii_lowercase())
                .ok_or_else(|| {
                    Error::input(
                        source,
                        format!("markers.{key}"),
                        format!(
                            "unknown landmark; allowed: {}",
                            Landmark::ALL.map(Landmark::key).join(", ")
                        ),
                    )
                })?;
            let names = match names {
                OneOrMany::One(n) => vec![n],
                OneOrMany::Many(v) => v,
            };
            if names.is_empty() {
                return Err(Error::input(
                    source,
                    format!("markers.{key}"),
                    "empty list of names",
                ));
            }
            map.candidates.insert(landmark, names);
        }
        Ok(map)
    }

    /// Find each landmark's marker in the trial: landmark → the trial's marker name. A required
    /// landmark without a marker is an error that lists the names tried and the markers found.
    pub fn resolve(&self, trial: &MarkerTrial) -> Result<BTreeMap<Landmark, String>> {
        let normal = |n: &str| {
            n.rsplit(':')
                .next()
                .unwrap_or(n)
                .trim()
                .to_ascii_uppercase()
        };
        let mut out = BTreeMap::new();
        for (&landmark, names) in &self.candidates {
            // The first candidate with a marker: the one of exactly its name, else the only one
            // of its name without case and prefix. Two of those (`BODY1:RKNE` and
            // `BODY2:RKNE`, two subjects of one take; `RKNE` and `rkne`) are ambiguous: which
            // is the subject's is not for dynlift to guess.
            let mut found = None;
            for want in names {
                if trial.markers.contains_key(want) {
                    found = Some(want.clone());
                    break;
                }
                let matches: Vec<&String> = trial
                    .markers
                    .keys()
                    .filter(|have| normal(have) == normal(want))
                    .collect();
                match matches.as_slice() {
                    [] => continue,
                    [one] => found = Some((*one).clone()),
                    several => {
                        return Err(Error::input(
                            &trial.source,
                            format!("marker for the {}", landmark.key()),
                            format!(
                                "{} markers match {want} (names are compared without case and \
                                 without a \"Subject:\" prefix): {}; give a marker map naming the \
                                 one to use (e.g. {} = \"{}\")",
                                several.len(),
                                several
                                    .iter()
                                    .map(|n| n.as_str())
                                    .collect::<Vec<_>>()
                                    .join(", "),
                                landmark.key(),
                                several[0]
                            ),
                        ));
                    }
                }
                break;
            }
            match found {
                Some(name) => {
                    out.insert(landmark, name);
                }
                None if landmark.required() => {
                    return Err(Error::input(
                        &trial.source,
                        format!("marker for the {}", landmark.key()),
                        format!(
                            "none of {} is in the file; the file has: {} (give a marker map to \
                             name them)",
                            names.join(", "),
                            trial.marker_names().join(", ")
                        ),
                    ));
                }
                None => {}
            }
        }
        Ok(out)
    }
}
