//! Revised NIOSH lifting equation: every multiplier at and around its bounds, the FM and CM
//! tables, a hand-computed worked example, origin/destination, and input validation.

use dynlift::niosh::*;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn base() -> NioshInput {
    NioshInput {
        load_kg: 15.0,
        horizontal_cm: 40.0,
        vertical_cm: 30.0,
        vertical_travel_cm: 70.0,
        asymmetry_deg: 30.0,
        frequency_lifts_per_min: 1.0,
        work_duration: WorkDuration::Moderate,
        coupling: Coupling::Fair,
    }
}

#[test]
fn worked_example_by_hand() {
    // Load 15 kg, H = 40 cm, V = 30 cm, D = 70 cm, A = 30°, F = 1/min, ≤ 2 h, fair coupling.
    //   HM = 25/40                 = 0.625
    //   VM = 1 − 0.003·|30 − 75|   = 1 − 0.135 = 0.865
    //   DM = 0.82 + 4.5/70         = 0.82 + 0.0642857 = 0.8842857
    //   AM = 1 − 0.0032·30         = 0.904
    //   FM (1/min, ≤ 2 h)          = 0.88
    //   CM (fair, V < 75)          = 0.95
    //   RWL = 23 · 0.625 · 0.865 · 0.8842857 · 0.904 · 0.88 · 0.95
    //       = 14.375 · 0.865 = 12.434375; · 0.8842857 = 10.995540; · 0.904 = 9.939968;
    //         · 0.88 = 8.747172; · 0.95 = 8.309814 kg
    //   LI = 15 / 8.309814 = 1.80509
    let r = niosh(&base()).unwrap();
    assert_eq!(r.lc_kg, 23.0);
    assert!(close(r.hm, 0.625, 1e-12));
    assert!(close(r.vm, 0.865, 1e-12));
    assert!(close(r.dm, 0.884_285_7, 1e-7));
    assert!(close(r.am, 0.904, 1e-12));
    assert!(close(r.fm, 0.88, 1e-12));
    assert!(close(r.cm, 0.95, 1e-12));
    assert!(close(r.rwl_kg, 8.309_814, 1e-5), "{}", r.rwl_kg);
    assert!(
        close(r.lifting_index, 1.805_09, 1e-5),
        "{}",
        r.lifting_index
    );
}

#[test]
fn origin_and_destination_governing_is_lower_rwl() {
    // Same lift; destination H = 50 cm, V = 100 cm, A = 0.
    //   HM = 0.5, VM = 1 − 0.003·25 = 0.925, DM = 0.8842857 (D = 70), AM = 1,
    //   FM = 0.88, CM (fair, V ≥ 75) = 1.00
    //   RWL = 23 · 0.5 · 0.925 · 0.8842857 · 0.88 = 10.6375 · 0.8842857 · 0.88 = 8.277799 kg
    // The origin gives 8.309814 kg (above), so the destination governs.
    let task = NioshTask {
        load_kg: 15.0,
        origin: HandLocation {
            horizontal_cm: 40.0,
            vertical_cm: 30.0,
            asymmetry_deg: 30.0,
        },
        destination: HandLocation {
            horizontal_cm: 50.0,
            vertical_cm: 100.0,
            asymmetry_deg: 0.0,
        },
        frequency_lifts_per_min: 1.0,
        work_duration: WorkDuration::Moderate,
        coupling: Coupling::Fair,
    };
    let od = niosh_origin_destination(&task).unwrap();
    assert!(close(od.origin.rwl_kg, 8.309_814, 1e-5));
    assert!(
        close(od.destination.rwl_kg, 8.277_799, 1e-5),
        "{}",
        od.destination.rwl_kg
    );
    assert_eq!(od.destination.cm, 1.0);
    assert!(close(od.destination.dm, od.origin.dm, 0.0));
    assert_eq!(od.governing, LiftEnd::Destination);
    assert_eq!(od.governing_result().rwl_kg, od.destination.rwl_kg);
    // Swap ends: the lower RWL is now at the origin.
    let swapped = NioshTask {
        origin: task.destination,
        destination: task.origin,
        ..task
    };
    assert_eq!(
        niosh_origin_destination(&swapped).unwrap().governing,
        LiftEnd::Origin
    );
}

#[test]
fn horizontal_multiplier_bounds() {
    assert_eq!(horizontal_multiplier(0.0), 1.0);
    assert_eq!(horizontal_multiplier(10.0), 1.0);
    assert_eq!(horizontal_multiplier(24.9), 1.0);
    assert!(close(horizontal_multiplier(25.0), 1.0, 1e-15));
    assert!(close(horizontal_multiplier(50.0), 0.5, 1e-15));
    assert!(close(horizontal_multiplier(63.0), 25.0 / 63.0, 1e-15));
    assert_eq!(horizontal_multiplier(63.01), 0.0);
    assert_eq!(horizontal_multiplier(100.0), 0.0);
}

#[test]
fn vertical_multiplier_bounds() {
    assert!(close(vertical_multiplier(0.0), 0.775, 1e-12));
    assert_eq!(vertical_multiplier(75.0), 1.0);
    assert!(close(vertical_multiplier(175.0), 0.7, 1e-12));
    assert_eq!(vertical_multiplier(175.1), 0.0);
    // symmetric about 75 cm
    assert!(close(
        vertical_multiplier(50.0),
        vertical_multiplier(100.0),
        1e-15
    ));
}

#[test]
fn distance_multiplier_bounds() {
    assert_eq!(distance_multiplier(0.0), 1.0);
    assert_eq!(distance_multiplier(10.0), 1.0);
    assert!(close(distance_multiplier(25.0), 1.0, 1e-12));
    assert!(close(distance_multiplier(45.0), 0.92, 1e-12));
    assert!(close(distance_multiplier(175.0), 0.82 + 4.5 / 175.0, 1e-12));
    assert_eq!(distance_multiplier(175.5), 0.0);
}

#[test]
fn asymmetric_multiplier_bounds() {
    assert_eq!(asymmetric_multiplier(0.0), 1.0);
    assert!(close(asymmetric_multiplier(90.0), 0.712, 1e-12));
    assert!(close(asymmetric_multiplier(135.0), 0.568, 1e-12));
    assert_eq!(asymmetric_multiplier(135.5), 0.0);
}

#[test]
fn frequency_multiplier_table_corners_and_interpolation() {
    use WorkDuration::*;
    // Top-left / top-right corners (≤ 0.2/min), including frequencies below 0.2.
    assert_eq!(frequency_multiplier(0.0, Short, 30.0), 1.0);
    assert_eq!(frequency_multiplier(0.1, Short, 30.0), 1.0);
    assert_eq!(frequency_multiplier(0.2, Long, 30.0), 0.85);
    assert_eq!(frequency_multiplier(0.2, Moderate, 100.0), 0.95);
    // Tabulated rows.
    assert!(close(frequency_multiplier(5.0, Long, 30.0), 0.35, 1e-15));
    assert!(close(frequency_multiplier(12.0, Short, 30.0), 0.37, 1e-15));
    // "0/x" entries: V < 75 → 0, V ≥ 75 → x.
    assert_eq!(frequency_multiplier(9.0, Long, 74.9), 0.0);
    assert!(close(frequency_multiplier(9.0, Long, 75.0), 0.15, 1e-15));
    assert!(close(frequency_multiplier(10.0, Long, 80.0), 0.13, 1e-15));
    assert_eq!(frequency_multiplier(11.0, Moderate, 30.0), 0.0);
    assert!(close(
        frequency_multiplier(11.0, Moderate, 80.0),
        0.23,
        1e-15
    ));
    assert_eq!(frequency_multiplier(13.0, Short, 30.0), 0.0);
    assert!(close(frequency_multiplier(15.0, Short, 100.0), 0.28, 1e-15));
    // Bottom corners: above 15/min everything is 0.
    assert_eq!(frequency_multiplier(15.01, Short, 100.0), 0.0);
    assert_eq!(frequency_multiplier(20.0, Long, 30.0), 0.0);
    // Linear interpolation between rows.
    assert!(close(frequency_multiplier(2.5, Long, 30.0), 0.60, 1e-12));
    assert!(close(frequency_multiplier(0.35, Short, 30.0), 0.985, 1e-12));
    assert!(close(frequency_multiplier(8.5, Long, 30.0), 0.09, 1e-12));
    assert!(close(frequency_multiplier(8.5, Long, 100.0), 0.165, 1e-12));
    // Monotone non-increasing in frequency for every column.
    for d in [Short, Moderate, Long] {
        for v in [30.0, 100.0] {
            let mut last = 1.0;
            for i in 0..=170 {
                let fm = frequency_multiplier(i as f64 * 0.1, d, v);
                assert!(fm <= last + 1e-15, "{d:?} V={v} F={}", i as f64 * 0.1);
                last = fm;
            }
        }
    }
}

#[test]
fn coupling_multiplier_table() {
    assert_eq!(coupling_multiplier(Coupling::Good, 30.0), 1.0);
    assert_eq!(coupling_multiplier(Coupling::Good, 100.0), 1.0);
    assert_eq!(coupling_multiplier(Coupling::Fair, 74.9), 0.95);
    assert_eq!(coupling_multiplier(Coupling::Fair, 75.0), 1.0);
    assert_eq!(coupling_multiplier(Coupling::Poor, 30.0), 0.90);
    assert_eq!(coupling_multiplier(Coupling::Poor, 100.0), 0.90);
}

#[test]
fn ideal_lift_gives_load_constant_and_zero_multiplier_gives_infinite_li() {
    let ideal = NioshInput {
        horizontal_cm: 25.0,
        vertical_cm: 75.0,
        vertical_travel_cm: 25.0,
        asymmetry_deg: 0.0,
        frequency_lifts_per_min: 0.2,
        work_duration: WorkDuration::Short,
        coupling: Coupling::Good,
        ..base()
    };
    let r = niosh(&ideal).unwrap();
    assert!(close(r.rwl_kg, 23.0, 1e-12));
    assert!(close(r.lifting_index, 15.0 / 23.0, 1e-12));
    let far = NioshInput {
        horizontal_cm: 70.0,
        ..base()
    };
    let r = niosh(&far).unwrap();
    assert_eq!(r.rwl_kg, 0.0);
    assert!(r.lifting_index.is_infinite());
    let none = NioshInput {
        load_kg: 0.0,
        ..far
    };
    assert_eq!(niosh(&none).unwrap().lifting_index, 0.0);
}

#[test]
fn bad_input_is_an_input_error_naming_the_field() {
    let cases: [(NioshInput, &str); 7] = [
        (
            NioshInput {
                load_kg: -1.0,
                ..base()
            },
            "load_kg",
        ),
        (
            NioshInput {
                horizontal_cm: -0.1,
                ..base()
            },
            "horizontal_cm",
        ),
        (
            NioshInput {
                vertical_cm: -5.0,
                ..base()
            },
            "vertical_cm",
        ),
        (
            NioshInput {
                vertical_travel_cm: f64::NAN,
                ..base()
            },
            "vertical_travel_cm",
        ),
        (
            NioshInput {
                asymmetry_deg: -10.0,
                ..base()
            },
            "asymmetry_deg",
        ),
        (
            NioshInput {
                asymmetry_deg: 200.0,
                ..base()
            },
            "asymmetry_deg",
        ),
        (
            NioshInput {
                frequency_lifts_per_min: -1.0,
                ..base()
            },
            "frequency_lifts_per_min",
        ),
    ];
    for (input, field) in cases {
        let err = niosh(&input).unwrap_err();
        assert!(err.is_input(), "{err}");
        assert!(err.to_string().contains(field), "{err} should name {field}");
    }
    let task = NioshTask {
        load_kg: 10.0,
        origin: HandLocation {
            horizontal_cm: 30.0,
            vertical_cm: 20.0,
            asymmetry_deg: 0.0,
        },
        destination: HandLocation {
            horizontal_cm: -3.0,
            vertical_cm: 90.0,
            asymmetry_deg: 0.0,
        },
        frequency_lifts_per_min: 1.0,
        work_duration: WorkDuration::Short,
        coupling: Coupling::Good,
    };
    let err = niosh_origin_destination(&task).unwrap_err();
    assert!(
        err.to_string().contains("destination.horizontal_cm"),
        "{err}"
    );
}
