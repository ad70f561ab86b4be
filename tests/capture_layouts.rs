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

fn c3d_fixture(name: &str) -> (Vec<u8>, String) {
    (
        std::fs::read(fixture(&format!("acap/{name}"))).unwrap(),
        name.to_string(),
    )
}

/// A Kistler plate as Vicon exports it (FORCE_PLATFORM type 3: eight channels, the sensor
/// offsets a, b, az0 in ORIGIN) reads with Kistler's own force and CoP formulas. It was skipped
/// ("only types 2 and 4 are read") and `analyze --plates` refused the file.
#[test]
fn kistler_type_3_plates_read_with_kistlers_formulas() {
    let path = fixture("acap/kistler_type3.c3d");
    let (plates, warnings) = read_plates(&path).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(plates.len(), 1);
    let p = &plates[0];
    assert_eq!(p.rate_hz, 1000.0);
    assert_eq!(p.force_n.len(), 500);
    let (a, b, az0) = (0.210, 0.160, -0.045);
    for j in [0usize, 77, 499] {
        let jf = j as f64;
        let fz = [200.0 + jf / 10.0, 150.0, 180.0, 170.0 + jf / 20.0];
        let f = [6.0 + 4.0, -12.0 - 8.0, fz.iter().sum::<f64>()];
        for k in 0..3 {
            assert!(
                (p.force_n[j][k] - f[k]).abs() < 1e-3,
                "{:?} vs {f:?}",
                p.force_n[j]
            );
        }
        let mx = b * (fz[0] + fz[1] - fz[2] - fz[3]);
        let my = a * (-fz[0] + fz[1] + fz[2] - fz[3]);
        let ax = (f[0] * az0 - my) / f[2];
        let ay = (f[1] * az0 + mx) / f[2];
        // The plate: 600 × 400 mm centred at (0.3, 0.2, 0), axes along the lab's.
        let want = [0.3 + ax, 0.2 + ay, 0.0];
        for k in 0..3 {
            assert!(
                (p.cop_m[j][k] - want[k]).abs() < 1e-6,
                "sample {j}: {:?} vs {want:?}",
                p.cop_m[j]
            );
        }
    }
}

/// ANALOG:RATE that is no whole multiple of POINT:RATE (1010 Hz on 100 Hz frames, 10 samples
/// laid out per frame): the samples are timed as laid out (1000 Hz), with a warning naming both
/// rates. The declared rate timed them, drifting the plates 1 % against the markers.
#[test]
fn analog_rate_that_is_not_a_multiple_of_the_frame_rate_is_said_and_timed_as_laid_out() {
    let (plates, warnings) = read_plates(&fixture("acap/analog_rate_not_multiple.c3d")).unwrap();
    assert_eq!(plates[0].rate_hz, 1000.0);
    assert_eq!(plates[0].force_n.len(), 500);
    assert!((plates[0].times_s[499] - 0.499).abs() < 1e-9);
    assert!(
        (plates[0].force_n[499][2] - (700.0 + 49.9)).abs() < 1e-3,
        "{:?}",
        plates[0].force_n[499]
    );
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("ANALOG:RATE 1010 Hz") && w.contains("1000 Hz")),
        "{warnings:?}"
    );
}

/// A C3D with no points and no channels that claims 2^31 − 1 frames is an input error naming
/// the fields; it made the reader allocate 50 GB for the frame times and abort.
#[test]
fn a_c3d_without_data_claiming_billions_of_frames_is_an_error_not_an_abort() {
    let (bytes, name) = c3d_fixture("no_data_huge_frames.c3d");
    let e = dynlift::capture::c3d::read_c3d_contents(&bytes, &name)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no_data_huge_frames.c3d")
            && e.contains("POINT:USED / ANALOG:USED")
            && e.contains("2147483647 frames"),
        "{e}"
    );
}

/// Labels in Windows-1252 bytes (Vicon on a European Windows) read as the names the lab typed,
/// so a marker map can name them; they read as "Sujet\u{fffd}:M1".
#[test]
fn latin1_c3d_labels_read_as_typed() {
    let (bytes, name) = c3d_fixture("latin1_labels.c3d");
    let c = dynlift::capture::c3d::read_c3d_contents(&bytes, &name).unwrap();
    let names: Vec<&String> = c.trial.markers.keys().collect();
    assert_eq!(names, ["Sujeté:M1", "Sujeté:M2", "Sujeté:M3"]);
}

/// A corrupt parameter section is named without its raw bytes: the error once printed control
/// bytes of the parameter's "name" to the terminal.
#[test]
fn a_corrupt_c3d_parameter_is_named_in_printable_text() {
    let mut bytes = vec![0u8; 4096];
    bytes[0] = 2;
    bytes[1] = 0x50;
    // Parameter section: processor Intel, one parameter whose name holds control bytes and
    // whose data type is invalid.
    bytes[512..516].copy_from_slice(&[1, 0x50, 1, 84]);
    let name = [0x1bu8, b'[', b'2', b'J', 0x07, b'X'];
    bytes[516] = name.len() as u8;
    bytes[517] = 1;
    bytes[518..524].copy_from_slice(&name);
    bytes[524..526].copy_from_slice(&10u16.to_le_bytes());
    bytes[526] = 7; // data type 7: not one of -1, 1, 2, 4
    let e = dynlift::capture::c3d::read_c3d_contents(&bytes, "corrupt.c3d")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("corrupt.c3d") && e.contains("data type 7"),
        "{e}"
    );
    assert!(e.chars().all(|c| !c.is_control()), "{e:?}");
    assert!(e.contains("?[2J?X"), "{e}");
}

/// A Motive export naming two marker blocks alike (a relabelling slip) is an error naming the
/// marker and both columns, as TRC and C3D readers refuse a repeated name; it read the first
/// block silently (the second marker's data lost without a word). A rigid-body marker and a
/// marker of one name stay allowed (the marker wins, as documented).
#[test]
fn a_motive_name_repeated_under_one_type_is_an_error() {
    let text = std::fs::read_to_string(fixture("lift_motive.csv")).unwrap();
    let dup = text.replace("Skeleton:RWRI", "Skeleton:RKNE");
    let e = read_trial_bytes(dup.as_bytes(), "dup.csv", MarkerFormat::MotiveCsv, None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("dup.csv")
            && e.contains("marker Skeleton:RKNE")
            && e.contains("two Marker position blocks"),
        "{e}"
    );
    // The same name as a rigid-body marker and as a marker reads (the marker's columns).
    let (plain, ..) = read_trial(&fixture("lift_motive.csv"), None, None).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let row = |lines: &[String], label: &str| lines.iter().position(|l| l.starts_with(label));
    for (label, extra) in [
        (
            ",Type,",
            ",Rigid Body Marker,Rigid Body Marker,Rigid Body Marker",
        ),
        (",Name,", ",Skeleton:RKNE,Skeleton:RKNE,Skeleton:RKNE"),
        (",ID,", ",1:1,1:1,1:1"),
        (",,Rotation", ",Position,Position,Position"),
        ("Frame,", ",X,Y,Z"),
    ] {
        let i = row(&lines, label).unwrap();
        lines[i] += extra;
    }
    let data_start = row(&lines, "Frame,").unwrap() + 1;
    for l in &mut lines[data_start..] {
        if !l.is_empty() {
            *l += ",9,9,9";
        }
    }
    let both = lines.join("\n");
    let (t, ..) =
        read_trial_bytes(both.as_bytes(), "both.csv", MarkerFormat::MotiveCsv, None).unwrap();
    same_trial(&plain, &t, "a rigid-body marker named as a marker");
}

/// Two Motive exports a lab makes by mistake are named by their cause: the header switched off
/// (the first line is data) and a semicolon-separated re-save. Both said only "the first line
/// does not start with \"Format Version\"".
#[test]
fn motive_exports_without_header_or_with_semicolons_name_the_cause() {
    let text = std::fs::read_to_string(fixture("lift_motive.csv")).unwrap();
    let data_start = text.find("\n0,").unwrap() + 1;
    let headerless = &text[data_start..];
    let e = read_trial_bytes(
        headerless.as_bytes(),
        "noheader.csv",
        MarkerFormat::MotiveCsv,
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("noheader.csv") && e.contains("\"Header information\" option off"),
        "{e}"
    );
    let semi = text.replace(',', ";");
    let e = read_trial_bytes(semi.as_bytes(), "semi.csv", MarkerFormat::MotiveCsv, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("semi.csv") && e.contains("semicolons"), "{e}");
}

/// A C3D parameter whose dimensions multiply past the machine's integers (64 dimensions of 2:
/// 2^64 elements) is "runs past the file": the product wrapped to 0 and the parameter read as
/// one element of two bytes (an overflow panic with overflow checks on).
#[test]
fn c3d_parameter_dimensions_that_overflow_are_an_input_error() {
    let mut bytes = vec![0u8; 4096];
    bytes[0] = 2;
    bytes[1] = 0x50;
    bytes[512..516].copy_from_slice(&[1, 0x50, 1, 84]);
    let mut p = vec![5u8, 0xff];
    p.extend_from_slice(b"POINT");
    p.extend_from_slice(&3u16.to_le_bytes());
    p.push(0);
    p.extend_from_slice(&[4, 1]);
    p.extend_from_slice(b"USED");
    p.extend_from_slice(&0u16.to_le_bytes());
    p.extend_from_slice(&[2, 64]);
    p.extend_from_slice(&[2; 64]);
    p.extend_from_slice(&[1, 0]);
    bytes[516..516 + p.len()].copy_from_slice(&p);
    let e = dynlift::capture::c3d::read_c3d_contents(&bytes, "dims.c3d")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("dims.c3d") && e.contains("USED's data run past the file"),
        "{e}"
    );
}

fn temp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dynlift-layouts-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A plate file whose samples fall on no frame of the trial (another take's file, times on
/// another clock, or nothing but non-finite samples) is an input error naming the file and
/// both time spans, exit code 2. `analyze` printed "plates (0 frames): vertical GRF RMS error
/// NaN N …" and exited 0.
#[test]
fn a_plate_that_covers_no_frame_of_the_trial_is_an_error() {
    let late = temp(
        "late.csv",
        "time_s,fx_n,fy_n,fz_n\n100,0,0,800\n100.001,0,0,801\n100.002,0,0,802\n",
    );
    let nan = temp(
        "nan.csv",
        "time_s,fx_n,fy_n,fz_n\n0,0,0,NaN\n0.001,0,0,NaN\n0.002,0,0,NaN\n",
    );
    for (plate, want) in [
        (&late, "over 100.000–100.002 s"),
        (&nan, "0 finite samples"),
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_dynlift"))
            .args(["analyze"])
            .arg(fixture("lift.trc"))
            .args(["--mass", "80", "--stature", "1.8", "--box-weight", "0"])
            .args(["--window", "0.5..2.0", "--plates"])
            .arg(plate)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains(&*plate.display().to_string())
                && err.contains("no sample falls on a frame of the trial")
                && err.contains(want)
                && err.contains("the trial's frames span 0.000–2.600 s"),
            "{err}"
        );
    }
}

/// The mid event of a lift spanning an odd number of frame intervals lies halfway between two
/// frames; it goes to the earlier one whatever the clock's offset. The tie was decided by
/// round-off: a Motive export of the same take with its times 100 s later (a working range)
/// got the mid posture a frame later and z* −0.172 instead of −0.202.
#[test]
fn the_mid_frame_does_not_depend_on_the_clocks_offset() {
    use dynlift::capture::LiftEvents;
    for offset in [0.0, 100.0, 1234.567, 36_000.0] {
        let times: Vec<f64> = (0..600).map(|i| offset + i as f64 / 100.0).collect();
        let e = LiftEvents::from_frames(&times, 270, None, 401);
        assert_eq!(e.mid, 335, "times from {offset} s");
        let times: Vec<f64> = (0..600).map(|i| offset + i as f64 / 120.0).collect();
        assert_eq!(LiftEvents::from_frames(&times, 10, None, 20).mid, 15);
        assert_eq!(LiftEvents::from_frames(&times, 10, None, 21).mid, 15);
    }
}

/// `text` encoded as Windows-1252 (every character of it must have a Windows-1252 byte).
fn windows_1252(text: &str) -> Vec<u8> {
    text.chars()
        .map(|c| match c {
            '–' => 0x96,
            c if (c as u32) < 0x100 && !(0x80..0xA0).contains(&(c as u32)) => c as u8,
            c => panic!("{c:?} has no Windows-1252 byte here"),
        })
        .collect()
}

/// Motive and Cortex on a Western-European Windows write their text exports in Windows-1252
/// (Latin-1): a TRC and a Motive CSV with names such as "Sujeté:M1" were refused as "not text
/// (UTF-8)". They read as the names the lab typed, with a warning saying how they were read, and
/// as the same file in UTF-8 reads. Fixtures: latin1.trc (Latin-1), latin1_motive.csv
/// (Windows-1252: its take name holds "–", byte 0x96).
#[test]
fn latin1_and_windows_1252_text_exports_read_as_typed() {
    for (file, format, names) in [
        (
            "latin1.trc",
            MarkerFormat::Trc,
            ["Müller:µ3", "Sujeté:M1", "Sujeté:M2"],
        ),
        (
            "latin1_motive.csv",
            MarkerFormat::MotiveCsv,
            ["Sujeté:M1", "Sujeté:M2", "Sujeté:M3"],
        ),
    ] {
        let path = fixture(file);
        let bytes = std::fs::read(&path).unwrap();
        assert!(std::str::from_utf8(&bytes).is_err(), "{file} is not UTF-8");
        let (trial, got_format, _, warnings) =
            read_trial(&path, None, None).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(got_format, format);
        assert_eq!(trial.markers.keys().collect::<Vec<_>>(), names, "{file}");
        assert_eq!(trial.times_s.len(), 3, "{file}");
        assert!(
            warnings
                .iter()
                .any(|w| w.contains(file) && w.contains("read as Windows-1252/Latin-1")),
            "{file}: {warnings:?}"
        );
        // The same text in UTF-8 reads the same, without the warning.
        let text: String = bytes
            .iter()
            .map(|&b| if b == 0x96 { '–' } else { char::from(b) })
            .collect();
        assert_eq!(windows_1252(&text), bytes, "{file}: the test's decoding");
        let (utf8, _, _, utf8_warnings) =
            read_trial_bytes(text.as_bytes(), file, format, None).unwrap();
        same_trial(&trial, &utf8, file);
        assert!(
            !utf8_warnings.iter().any(|w| w.contains("Windows-1252")),
            "{utf8_warnings:?}"
        );
    }
}

/// A binary file given as a text format is still refused as not text (the Windows-1252 fallback
/// reads only bytes that are text), and so is a plate file.
#[test]
fn a_binary_file_given_as_text_is_still_refused() {
    let c3d = std::fs::read(fixture("lift.c3d")).unwrap();
    for format in [MarkerFormat::Trc, MarkerFormat::MotiveCsv] {
        let e = read_trial_bytes(&c3d, "lift.bin", format, None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("lift.bin: format: not a") && e.contains("it is not text"),
            "{e}"
        );
    }
    let e = read_plates_bytes(&c3d, "plate.csv")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("plate.csv: format: a plate file must be C3D or CSV text"),
        "{e}"
    );
}

/// A plain plate CSV in Windows-1252 (a header with "µ" or "–") is read, with the warning.
#[test]
fn a_windows_1252_plate_csv_is_read() {
    let mut text = String::from("time,fx,fy,fz,cop_x,cop_y,cop_z\r\n");
    for i in 0..20 {
        text.push_str(&format!("{},0,0,800,0.1,0.2,0\r\n", i as f64 / 100.0));
    }
    let utf8 = read_plates_bytes(text.as_bytes(), "plate.csv").unwrap();
    let latin = format!("# Kraftmessplatte µ – Müller\r\n{text}");
    let (plates, warnings) =
        read_plates_bytes(&windows_1252(&latin), "plate.csv").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(plates.len(), 1);
    assert_eq!(plates[0].force_n, utf8.0[0].force_n);
    assert!(
        warnings.iter().any(|w| w.contains("Windows-1252")),
        "{warnings:?}"
    );
}

/// `text` with the frame rate of its header (TRC `DataRate`/`CameraRate`, Motive's frame
/// rates) replaced by `rate`, the times left as they are.
fn with_header_rate(text: &str, format: MarkerFormat, rate: &str) -> String {
    match format {
        MarkerFormat::Trc => {
            let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
            let f: Vec<&str> = lines[2].split('\t').collect();
            let mut f: Vec<String> = f.iter().map(|s| s.to_string()).collect();
            f[0] = rate.to_string();
            f[1] = rate.to_string();
            lines[2] = f.join("\t");
            lines.join("\n") + "\n"
        }
        _ => text
            .replace(
                "Capture Frame Rate,50.000000",
                &format!("Capture Frame Rate,{rate}"),
            )
            .replace(
                "Export Frame Rate,50.000000",
                &format!("Export Frame Rate,{rate}"),
            ),
    }
}

/// The header's frame rate is checked against the file's own Time column: a TRC whose DataRate
/// says 1e9 Hz (or 100 Hz) over times 0.02 s apart, a Motive export whose frame rates say
/// 1e12 Hz, are refused naming the file, the header field and both rates (they were read at
/// the header's rate: "131 frames at 1000000000 Hz", another stature, another z, and a 0.16 s
/// gap filled under --max-gap 0.1 as if it were 0.08 s). A header within 1 % of the times is
/// read (0.5 % off: a rate rounded in the header).
#[test]
fn a_header_rate_that_contradicts_the_time_column_is_refused() {
    for (file, format, field) in [
        ("lift.trc", MarkerFormat::Trc, "header DataRate"),
        (
            "lift_motive.csv",
            MarkerFormat::MotiveCsv,
            "Export Frame Rate",
        ),
    ] {
        let text = std::fs::read_to_string(fixture(file)).unwrap();
        for rate in ["1e9", "1e12", "100", "25", "49"] {
            let bad = with_header_rate(&text, format, rate);
            assert_ne!(bad, text, "{file}: the rate was not replaced");
            let e = read_trial_bytes(bad.as_bytes(), file, format, None).unwrap_err();
            let msg = e.to_string();
            assert!(e.is_input(), "{file} {rate}: {msg}");
            assert!(
                msg.starts_with(&format!("{file}: {field}: ")) && msg.contains("0.02 s"),
                "{file} {rate}: {msg}"
            );
            assert!(msg.contains("50.000 Hz"), "{file} {rate}: {msg}");
        }
        let near = with_header_rate(&text, format, "50.25");
        let (t, ..) = read_trial_bytes(near.as_bytes(), file, format, None).unwrap();
        assert_eq!(t.rate_hz, 50.25, "{file}");
    }
}

/// Real exports round their times: a 240 Hz TRC with the 5 decimals Cortex writes (steps of
/// 0.00416 and 0.00417 s) reads at its header's rate; so does one whose times start late.
#[test]
fn rounded_times_of_a_fast_trial_agree_with_its_header_rate() {
    let text = std::fs::read_to_string(fixture("lift.trc")).unwrap();
    let fast: String = with_header_rate(&text, MarkerFormat::Trc, "240.00")
        .lines()
        .map(|l| {
            let mut f: Vec<String> = l.split('\t').map(str::to_string).collect();
            if let Ok(frame) = f[0].parse::<u32>() {
                f[1] = format!("{:.5}", 12.3 + (frame - 1) as f64 / 240.0);
            }
            f.join("\t") + "\n"
        })
        .collect();
    let (t, ..) = read_trial_bytes(fast.as_bytes(), "fast.trc", MarkerFormat::Trc, None).unwrap();
    assert_eq!(t.rate_hz, 240.0);
    assert_eq!(t.times_s[0], 12.3);
}

/// Plate forces and CoPs are range-checked on import as marker positions are: one Fz of
/// 1e300 N (or "inf") in a plain or Motive plate CSV is an input error naming the file, the
/// column, the line and the allowed range. (It was read, and `analyze --plates` printed "RMS
/// error inf N (inf % BW, NaN % of measured), r = 0.000" with exit 0.)
#[test]
fn absurd_plate_values_are_refused_naming_file_column_and_line() {
    let plain = "time_s,fx_n,fy_n,fz_n,cop_x,cop_y,cop_z\n\
        0,0,0,800,0.3,0.1,0\n0.001,0,0,801,0.3,0.1,0\n0.002,0,0,802,0.3,0.1,0\n";
    read_plates_bytes(plain.as_bytes(), "plate.csv").unwrap();
    for (from, to, field, shown) in [
        ("0,0,801,", "0,0,1e300,", "line 3, fz", "1e300 N"),
        ("0,0,801,", "0,0,inf,", "line 3, fz", "inf N"),
        ("0,0,801,", "-2e5,0,801,", "line 3, fx", "-200000 N"),
        ("801,0.3,", "801,5e6,", "line 3, cop_x", "5000000 m"),
    ] {
        let bad = plain.replacen(from, to, 1);
        assert_ne!(bad, plain);
        let e = read_plates_bytes(bad.as_bytes(), "plate.csv").unwrap_err();
        let msg = e.to_string();
        assert!(e.is_input(), "{msg}");
        assert!(
            msg.starts_with(&format!(
                "plate.csv: {field}: {shown} is outside the allowed range ±"
            )),
            "{msg}"
        );
    }
    let motive = "Device Name,AMTI 1\n\n\
        MocapFrame,MocapTime,DeviceFrame,Fx,Fy,Fz,Mx,My,Mz,Cx,Cy,Cz\n\
        0,0.000000,0,0,800,0,0,0,0,0.01,0,0.02\n0,0.000000,1,0,801,0,0,0,0,0.01,0,0.02\n\
        1,0.010000,2,0,802,0,0,0,0,0.01,0,0.02\n1,0.010000,3,0,803,0,0,0,0,0.01,0,0.02\n";
    read_plates_bytes(motive.as_bytes(), "take_plate.csv").unwrap();
    let bad = motive.replacen("0,802,", "0,1e300,", 1);
    let e = read_plates_bytes(bad.as_bytes(), "take_plate.csv").unwrap_err();
    assert!(
        e.to_string().starts_with(
            "take_plate.csv: line 6, Fy: 1e300 N is outside the allowed range ±100000 N"
        ),
        "{e}"
    );
}

/// A TRC coordinate "inf" is refused naming the line and marker; it was read as a missing
/// sample, which only an empty field or NaN is.
#[test]
fn an_infinite_trc_coordinate_is_an_error_not_a_missing_sample() {
    let text = std::fs::read_to_string(fixture("lift.trc")).unwrap();
    let with = |value: &str| -> String {
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        let k = lines
            .iter()
            .position(|l| l.starts_with("3\t"))
            .expect("frame 3");
        let mut f: Vec<&str> = lines[k].split('\t').collect();
        f[3] = value; // RANK's Y
        lines[k] = f.join("\t");
        lines.join("\n") + "\n"
    };
    for bad in ["inf", "-inf", "Infinity"] {
        let e = read_trial_bytes(with(bad).as_bytes(), "lift.trc", MarkerFormat::Trc, None)
            .err()
            .unwrap_or_else(|| panic!("{bad} was read"))
            .to_string();
        assert!(
            e.contains("lift.trc") && e.contains("RANK") && e.contains("not a finite"),
            "{bad}: {e}"
        );
    }
    let (trial, ..) =
        read_trial_bytes(with("NaN").as_bytes(), "lift.trc", MarkerFormat::Trc, None).unwrap();
    assert!(trial.markers["RANK"][2][1].is_nan());
}

/// The same for a Motive CSV: "inf" in a position cell was read as a missing sample (audit of
/// session 19); NaN and an empty cell still are one.
#[test]
fn an_infinite_motive_coordinate_is_an_error_not_a_missing_sample() {
    let text = std::fs::read_to_string(fixture("lift_motive.csv")).unwrap();
    let with = |value: &str| -> String {
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        let k = lines
            .iter()
            .position(|l| l.starts_with("3,"))
            .expect("frame 3");
        let mut f: Vec<&str> = lines[k].split(',').collect();
        f[10] = value; // Skeleton:RANK's Y (after frame, time and the Box rigid body's 7)
        lines[k] = f.join(",");
        lines.join("\n") + "\n"
    };
    for bad in ["inf", "-inf", "Infinity"] {
        let e = read_trial_bytes(
            with(bad).as_bytes(),
            "lift_motive.csv",
            MarkerFormat::MotiveCsv,
            None,
        )
        .err()
        .unwrap_or_else(|| panic!("{bad} was read"))
        .to_string();
        assert!(
            e.contains("lift_motive.csv") && e.contains("RANK Y") && e.contains("not a finite"),
            "{bad}: {e}"
        );
    }
    for missing in ["NaN", ""] {
        let (trial, ..) = read_trial_bytes(
            with(missing).as_bytes(),
            "lift_motive.csv",
            MarkerFormat::MotiveCsv,
            None,
        )
        .unwrap();
        let rank = trial.markers.keys().find(|k| k.ends_with("RANK")).unwrap();
        assert!(
            trial.markers[rank][3].iter().all(|c| c.is_nan()),
            "{missing:?}"
        );
    }
}

/// A plain plate CSV column the reader does not read is an error naming it: `cop_x_mm` (or
/// moments) was passed over, and the analysis ran without the centre of pressure. A frame
/// column and a spreadsheet's trailing comma are still read as before.
#[test]
fn a_plain_plate_column_that_is_not_read_is_an_error_naming_it() {
    for (header, column) in [
        (
            "time_s,fx_n,fy_n,fz_n,cop_x_mm,cop_y_mm,cop_z_mm",
            "cop_x_mm",
        ),
        ("time_s,fx_n,fy_n,fz_n,mx,my,mz", "mx"),
    ] {
        let text = format!("{header}\n0,0,0,800,1,2,3\n0.001,0,0,801,1,2,3\n");
        let e = read_plates_bytes(text.as_bytes(), "plain.csv")
            .err()
            .unwrap_or_else(|| panic!("{header} was read"))
            .to_string();
        assert!(
            e.contains("plain.csv") && e.contains(column) && e.contains("cop_x"),
            "{header}: {e}"
        );
    }
    let plain = "time_s,fx_n,fy_n,fz_n\n0,0,0,800\n0.001,0,0,801\n";
    let (a, _) = read_plates_bytes(plain.as_bytes(), "plain.csv").unwrap();
    let framed = "frame,time_s,fx_n,fy_n,fz_n,\n1,0,0,0,800,\n2,0.001,0,0,801,\n";
    let (b, _) = read_plates_bytes(framed.as_bytes(), "plain.csv").unwrap();
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
}
