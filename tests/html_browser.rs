//! The HTML report in real headless Chromium (Debian's `chromium`): no console errors, the
//! animation advances when played (and stays put when not), the key numbers are in the DOM
//! after the page's scripts ran, and a screenshot is not blank. Ignored by default (needs
//! Chromium); .ci/run installs it and runs `cargo test --release --test html_browser --
//! --ignored`. The screenshot is written to target/html_browser/report.png (not in git).

mod common;
use common::browser::{assert_no_console_errors, assert_screenshot_drawn, attr, run_chromium};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Headless Chromium on `url` with `extra` flags, in its own profile `profile`.
fn run(url: &str, extra: &[&str], profile: &str) -> (String, String) {
    run_chromium(url, extra, &tmp().join(profile), 120)
}

/// The page ran: no console error, and its script finished without recording an error.
fn assert_page_ran(dom: &str, log: &str) {
    assert_no_console_errors(log);
    let html_tag = &dom[dom.find("<html").expect("an <html> element")..];
    let html_tag = &html_tag[..html_tag.find('>').unwrap()];
    assert!(
        !html_tag.contains("data-js-error"),
        "the page recorded a script error: {html_tag}"
    );
    assert!(
        html_tag.contains("data-js-ready=\"1\""),
        "the page's script did not finish: {html_tag}"
    );
}

fn tmp() -> PathBuf {
    let d = std::env::temp_dir().join(format!("dynlift-html-browser-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn report(input: &Path, out: &Path) {
    let o = Command::new(env!("CARGO_BIN_EXE_dynlift"))
        .arg("report")
        .arg(input)
        .arg("--out")
        .arg(out)
        .output()
        .expect("run dynlift");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn url(p: &Path, hash: &str) -> String {
    format!("file://{}{hash}", p.display())
}

#[test]
#[ignore = "needs Chromium (/usr/bin/chromium); run by .ci/run with --ignored"]
fn report_renders_plays_and_is_not_blank() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let html = tmp().join("report.html");
    report(&root.join("examples/task.toml"), &html);
    let page = std::fs::read_to_string(&html).unwrap();
    let want = |id: &str, a: &str| attr(&page, id, a).unwrap_or_else(|| panic!("#{id} {a}"));

    // Played: the frame index advances under virtual time.
    let (dom, log) = run(
        &url(&html, "#autoplay"),
        &["--virtual-time-budget=3000", "--dump-dom"],
        "play",
    );
    assert_page_ran(&dom, &log);
    assert_eq!(attr(&dom, "anim", "data-playing").as_deref(), Some("1"));
    let advanced: usize = attr(&dom, "anim", "data-frames-advanced")
        .unwrap()
        .parse()
        .unwrap();
    let count: usize = attr(&dom, "anim", "data-frame-count")
        .unwrap()
        .parse()
        .unwrap();
    assert!(count > 10, "{count} frames");
    assert!(
        advanced >= 10,
        "the animation advanced only {advanced} frames in 3 s"
    );
    // The readout and scrubber follow the frame.
    let frame: usize = attr(&dom, "anim", "data-frame").unwrap().parse().unwrap();
    assert_eq!(attr(&dom, "scrub", "max"), Some((count - 1).to_string()));
    assert!(frame < count);
    assert!(dom.contains("t = ") && dom.contains(" s</span>"));
    // The stick figure was drawn (points set by the script).
    assert!(attr(&dom, "leg", "points").is_some_and(|p| p.split(' ').count() == 5));
    // The key numbers are in the DOM.
    for (id, a) in [
        ("answer", "data-z"),
        ("answer", "data-percentile"),
        ("answer", "data-capable"),
        ("niosh", "data-rwl-kg"),
        ("niosh", "data-li"),
    ] {
        assert_eq!(attr(&dom, id, a), Some(want(id, a)), "#{id} {a}");
    }
    assert!(dom.contains("strength percentile") && dom.contains("Recommended weight limit"));

    // Not played: it stays at the first frame.
    let (dom, log) = run(
        &url(&html, ""),
        &["--virtual-time-budget=2000", "--dump-dom"],
        "still",
    );
    assert_page_ran(&dom, &log);
    assert_eq!(attr(&dom, "anim", "data-frame").as_deref(), Some("0"));
    assert_eq!(
        attr(&dom, "anim", "data-frames-advanced").as_deref(),
        Some("0")
    );

    // Screenshot: decoded, neither blank nor a single colour.
    let shots = root.join("target/html_browser");
    std::fs::create_dir_all(&shots).unwrap();
    let png = shots.join("report.png");
    let _ = std::fs::remove_file(&png);
    let (_, log) = run(
        &url(&html, ""),
        &[
            &format!("--screenshot={}", png.display()),
            "--window-size=1200,3000",
            "--hide-scrollbars",
        ],
        "shot",
    );
    // Tall enough for the answer, the animation and the first figures (the report grew a
    // percent-capable table above the animation); the answer box, the box and the GRF arrow
    // are coloured.
    assert_screenshot_drawn(&png, &log, (1200, 3000), 0.005);
}

#[test]
#[ignore = "needs Chromium (/usr/bin/chromium); run by .ci/run with --ignored"]
fn study_report_renders_without_errors() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let src = root.join("data/studies/xiang2019");
    let dir = tmp().join("study-in");
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["s03.toml", "s04.toml"] {
        std::fs::copy(src.join(f), dir.join(f)).unwrap();
    }
    let out = tmp().join("study-out");
    let o = Command::new(env!("CARGO_BIN_EXE_dynlift"))
        .args([
            "study",
            dir.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let html = out.join("report.html");
    report(&out, &html);
    let (dom, log) = run(
        &url(&html, ""),
        &["--virtual-time-budget=1000", "--dump-dom"],
        "study",
    );
    assert_page_ran(&dom, &log);
    assert!(dom.contains("data-task=\"s03\"") && dom.contains("data-task=\"s04\""));
    assert!(dom.contains("id=\"subject-s04\""));
}
