//! Trial files as real tools write them beyond the layouts the generator covers (tests/capture.rs):
//! byte-order marks and Windows line endings, duplicated Motive names, Kistler (type 3) plates,
//! analog rates that are not a multiple of the point rate, and hostile C3D files that once
//! aborted the process. Fixtures in tests/fixtures/markers/acap/ (made by its make.py).

use dynlift::capture::import::{read_trial, read_trial_bytes, MarkerFormat};
use dynlift::capture::plates::{read_plates, read_plates_bytes};
use dynlift::capture::MarkerTrial;
use std::path::PathBuf;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/markers")
        .join(name)
}

fn same_trial(a: &MarkerTrial, b: &MarkerTrial, what: &str) {
    assert_eq!(a.times_s, b.times_s, "{what}: times");
    assert_eq!(a.rate_hz, b.rate_hz, "{what}: rate");
    assert_eq!(a.first_frame, b.first_frame, "{what}: first frame");
    assert_eq!(
        a.markers.keys().collect::<Vec<_>>(),
        b.markers.keys().collect::<Vec<_>>(),
        "{what}: marker names"
    );
    for (name, track) in &a.markers {
        for (i, (p, q)) in track.iter().zip(&b.markers[name]).enumerate() {
            for k in 0..3 {
                assert!(
                    p[k] == q[k] || p[k].is_nan() && q[k].is_nan(),
                    "{what}: {name} frame {i}: {p:?} vs {q:?}"
                );
            }
        }
    }
}

/// Excel, Notepad and other Windows tools save CSV and TRC text with a UTF-8 byte-order mark and
/// CRLF line endings, and spreadsheets re-saving a CSV add a trailing comma to every line: each
/// reads as the file written without them. (A mark made a valid Motive export "not a Motive CSV
/// export: the first line does not start with \"Format Version\"", a TRC "not an OpenSim TRC
/// file", and a Motive plate CSV lost its device name.)
#[test]
fn byte_order_marks_crlf_and_trailing_commas_read_as_plain_text() {
    for (file, format) in [
        ("lift_motive.csv", MarkerFormat::MotiveCsv),
        ("lift.trc", MarkerFormat::Trc),
    ] {
        let text = std::fs::read_to_string(fixture(file)).unwrap();
        let (plain, ..) = read_trial_bytes(text.as_bytes(), file, format, None).unwrap();
        let crlf = text.replace('\n', "\r\n");
        let mut variants = vec![
            ("BOM", format!("\u{feff}{text}")),
            ("BOM + CRLF", format!("\u{feff}{crlf}")),
        ];
        if format == MarkerFormat::MotiveCsv {
            let trailing: String = text
                .lines()
                .map(|l| {
                    if l.is_empty() {
                        "\r\n".to_string()
                    } else {
                        format!("{l},\r\n")
                    }
                })
                .collect();
            variants.push((
                "BOM + CRLF + trailing commas",
                format!("\u{feff}{trailing}"),
            ));
        }
        for (what, v) in variants {
            let (t, ..) = read_trial_bytes(v.as_bytes(), file, format, None)
                .unwrap_or_else(|e| panic!("{file} with {what}: {e}"));
            same_trial(&plain, &t, &format!("{file} with {what}"));
        }
    }

    let plate = "Device Name,AMTI 1\nPlateLength,23.62\nPlateWidth,15.75\n\
        PosX_PosY_X,0.3\nPosX_PosY_Y,0\nPosX_PosY_Z,0.2\n\
        NegX_PosY_X,-0.3\nNegX_PosY_Y,0\nNegX_PosY_Z,0.2\n\
        NegX_NegY_X,-0.3\nNegX_NegY_Y,0\nNegX_NegY_Z,-0.2\n\
        PosX_NegY_X,0.3\nPosX_NegY_Y,0\nPosX_NegY_Z,-0.2\n\
        Offset_X,0\nOffset_Y,0\nOffset_Z,0\n\n\
        MocapFrame,MocapTime,DeviceFrame,Fx,Fy,Fz,Mx,My,Mz,Cx,Cy,Cz\n\
        0,0.000000,0,0,800,0,0,0,0,0.01,0,0.02\n0,0.000000,1,0,801,0,0,0,0,0.01,0,0.02\n\
        1,0.010000,2,0,802,0,0,0,0,0.01,0,0.02\n1,0.010000,3,0,803,0,0,0,0,0.01,0,0.02\n";
    let (plain, _) = read_plates_bytes(plate.as_bytes(), "plate.csv").unwrap();
    let marked = format!("\u{feff}{}", plate.replace('\n', "\r\n"));
    let (bom, _) = read_plates_bytes(marked.as_bytes(), "plate.csv").unwrap();
    assert_eq!(bom[0].name, "AMTI 1");
    assert_eq!(format!("{bom:?}"), format!("{plain:?}"));
    let plain_csv = "time_s,fx_n,fy_n,fz_n\n0,0,0,800\n0.001,0,0,801\n0.002,0,0,802\n";
    let (a, _) = read_plates_bytes(plain_csv.as_bytes(), "plain.csv").unwrap();
    let marked = format!("\u{feff}{plain_csv}");
    let (b, _) = read_plates_bytes(marked.as_bytes(), "plain.csv").unwrap();
    // (NaN CoPs: compare the printed values.)
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
}
