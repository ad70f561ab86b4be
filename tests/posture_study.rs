//! The bundled study (data/studies/xiang2019): the checked-in task files are exactly what
//! `examples/build_study.rs` builds now (the example's own code, included here), each loads as a
//! task, and its inputs are those of SPEC §7.

#[path = "../examples/build_study.rs"]
#[allow(dead_code)]
mod build_study;

use build_study::{build_all, differing_files, study_dir, MIXED_SUBJECTS, STUDY};
use dynlift::lifting::Task;

#[test]
fn checked_in_study_files_are_up_to_date() {
    let built = build_all().unwrap();
    assert_eq!(built.len(), 19);
    let differs = differing_files(&study_dir(), &built);
    assert!(
        differs.is_empty(),
        "regenerate with `cargo run --release --example build_study`: {differs:?}"
    );
}

#[test]
fn study_files_load_and_carry_the_table() {
    for r in STUDY {
        let path = study_dir().join(format!("s{:02}.toml", r.subject));
        let t = Task::from_file(&path).unwrap();
        assert_eq!(t.name, format!("s{:02}", r.subject));
        assert_eq!((t.subject.stature_m, t.subject.mass_kg), (1.808, 82.17));
        assert_eq!(t.box_.weight_n, r.weight_n);
        assert_eq!(t.box_.depth_m, 0.30);
        assert_eq!(t.lift.duration_s, r.duration_s);
        assert_eq!((t.lift.hand_start.z_m, t.lift.hand_start.y_m), (r.z0, r.y0));
        assert_eq!((t.lift.hand_end.z_m, t.lift.hand_end.y_m), (r.z_t, r.y_t));
        assert_eq!(t.strength.database, "default-male");
        assert!(t.postures.mid.is_empty(), "no mid posture was measured");
        assert!(t.postures.start.angles_rad().iter().all(Option::is_some));
        assert!(t.postures.end.angles_rad().iter().all(Option::is_some));
        assert!(t.postures.source.contains("not published"));
        let knee_deg = t.postures.start.knee_deg.unwrap();
        if MIXED_SUBJECTS.contains(&r.subject) {
            assert!(t.postures.source.contains("strategy mixed"));
            assert!(knee_deg < 90.0, "mixed start knee {knee_deg}°");
        } else {
            assert!(t.postures.source.contains("strategy squat"));
            assert!(knee_deg > 90.0, "squat start knee {knee_deg}°");
        }
        assert!(t.postures.end.knee_deg.unwrap().abs() < 15.0);
    }
}
