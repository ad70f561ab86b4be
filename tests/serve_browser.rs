//! The `dynlift serve` page in real headless Chromium (Debian's `chromium`). The page is
//! loaded with a fragment that types values into two inputs and then drags the end box with
//! pointer events on the figure (the page's own drag handlers; headless Chromium's
//! `--dump-dom` has no input driver, so the page dispatches the events itself). The test
//! waits for the answer to follow, checks it is tagged with the inputs on screen and equals
//! what `dynlift percentile TASK.toml --json` gives for the same task, that the capable shares
//! and the plots are for the same inputs, that the animation plays, that no console error
//! was logged, and that a screenshot is not blank.
//!
//! Ignored by default (needs Chromium), as tests/html_browser.rs:
//! `cargo test --release --test serve_browser -- --ignored`. The screenshot is written to
//! target/serve_browser/page.png (not in git).

mod common;
use common::browser::{assert_no_console_errors, assert_screenshot_drawn, attr, unescape};
use dynlift::lifting::Task;
use dynlift::serve::{serve, ServeConfig};
use std::net::SocketAddr;
use std::path::Path;
use std::process::Command;

/// Headless Chromium on `url` with `extra` flags, in a profile of its own for this server.
fn run_chromium(url: &str, extra: &[&str], profile: &str, port: u16) -> (String, String) {
    let profile = std::env::temp_dir().join(format!("dynlift-serve-browser-{port}-{profile}"));
    common::browser::run_chromium(url, extra, &profile, 300)
}

/// The text of the `<p>` with `id`.
fn paragraph(dom: &str, id: &str) -> Option<String> {
    let start = dom.find(&format!("id=\"{id}\""))?;
    let open_end = start + dom[start..].find('>')?;
    let close = open_end + dom[open_end..].find("</p>")?;
    Some(unescape(&dom[open_end + 1..close]))
}

/// The server on a free loopback port, on its own runtime (kept alive by the caller).
fn start_server() -> (tokio::runtime::Runtime, SocketAddr) {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let listener = runtime
        .block_on(tokio::net::TcpListener::bind("127.0.0.1:0"))
        .unwrap();
    let addr = listener.local_addr().unwrap();
    runtime.spawn(serve(listener, ServeConfig::default()));
    (runtime, addr)
}

/// `dynlift percentile` on `task` written as a task file: its `--json` answer.
fn cli_percentile(task: &Task, dir: &Path) -> serde_json::Value {
    std::fs::create_dir_all(dir).unwrap();
    let file = dir.join("page.toml");
    std::fs::write(&file, toml::to_string(task).unwrap()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_dynlift"))
        .arg("percentile")
        .arg(&file)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
#[ignore = "needs Chromium (/usr/bin/chromium); run with --ignored"]
fn the_page_follows_typed_inputs_and_a_drag_to_the_clis_answer() {
    let (_runtime, addr) = start_server();
    // Typed: stature and box weight; dragged: the end box 0.1 m forward and 0.2 m down.
    let url = format!("http://{addr}/#set=stature:1.75,weight:150&drag=end,0.1,-0.2");
    let (dom, log) = run_chromium(
        &url,
        &["--virtual-time-budget=90000", "--dump-dom"],
        "drag",
        addr.port(),
    );
    assert_no_console_errors(&log);
    assert!(
        dom.contains("data-dragged=\"end\""),
        "the drag did not run:\n{dom}"
    );
    let task_json = attr(&dom, "answer", "data-for")
        .unwrap_or_else(|| panic!("the answer is not tagged with its inputs:\n{dom}"));
    let answer = paragraph(&dom, "answer").unwrap();
    let mut task: Task = serde_json::from_str(&task_json).expect("the tag is a task");
    // The inputs on screen: the typed values and the dragged end (the default 0.417, 1.088
    // moved by about 0.1, −0.2: the pointer's pixels and the page's 5 mm step round it).
    assert_eq!(task.subject.stature_m, 1.75);
    assert_eq!(task.box_.weight_n, 150.0);
    let end = &task.lift.hand_end;
    assert!(
        (end.z_m - 0.517).abs() < 0.008 && (end.y_m - 0.888).abs() < 0.008,
        "the end box is at {end:?}"
    );
    assert_eq!(
        task.lift.hand_start.z_m, 0.418,
        "the start box did not move"
    );
    // The same task through the CLI (the server's 5 s solve cap written into the file).
    task.optimisation.max_time_s = task.optimisation.max_time_s.min(5.0);
    let shots = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/serve_browser");
    let cli = cli_percentile(&task, &shots);
    let z = cli["z"].as_f64().expect("the dragged lift has a z*");
    let shown = format!("z = {z:.3}");
    assert!(
        answer.contains(&shown),
        "the page shows {answer:?}, the CLI {shown}"
    );
    let page_z: f64 = attr(&dom, "answer", "data-z").unwrap().parse().unwrap();
    assert!((page_z - z).abs() < 1e-9, "page z {page_z}, CLI z {z}");
    // Every output is for the same inputs.
    for id in [
        "bracket",
        "limiting",
        "capable",
        "joints",
        "niosh",
        "max-weight",
        "torque-plots",
        "anim",
    ] {
        assert_eq!(
            attr(&dom, id, "data-for").as_deref(),
            Some(task_json.as_str()),
            "#{id} is not for the inputs on screen"
        );
    }
    assert!(
        dom.contains("Capable: the share strong enough"),
        "no capable table"
    );
    assert!(paragraph(&dom, "max-weight")
        .unwrap()
        .starts_with("Heaviest box at percentile 50"));
    assert!(attr(&dom, "niosh-sentence", "data-rwl-kg").is_some());
    assert_eq!(dom.matches("data-joint=\"").count(), 6, "six torque plots");
    // The animation plays.
    let count: usize = attr(&dom, "anim", "data-frame-count")
        .unwrap()
        .parse()
        .unwrap();
    let advanced: usize = attr(&dom, "anim", "data-frames-advanced")
        .unwrap()
        .parse()
        .unwrap();
    assert!(count > 10, "{count} frames");
    assert!(advanced >= 10, "the animation advanced {advanced} frames");
    assert_eq!(attr(&dom, "anim", "data-playing").as_deref(), Some("1"));
    assert!(attr(&dom, "stick-leg", "points").is_some_and(|p| p.split(' ').count() == 4));
    assert!(
        attr(&dom, "status", "class").is_some_and(|c| c.contains("done")),
        "the page still says it is computing"
    );
}

#[test]
#[ignore = "needs Chromium (/usr/bin/chromium); run with --ignored"]
fn a_screenshot_of_the_page_is_not_blank() {
    let (_runtime, addr) = start_server();
    let shots = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/serve_browser");
    std::fs::create_dir_all(&shots).unwrap();
    let png = shots.join("page.png");
    let _ = std::fs::remove_file(&png);
    let (_, log) = run_chromium(
        &format!("http://{addr}/"),
        &[
            "--virtual-time-budget=60000",
            &format!("--screenshot={}", png.display()),
            "--window-size=1400,1200",
            "--hide-scrollbars",
        ],
        "shot",
        addr.port(),
    );
    assert_no_console_errors(&log);
    // The boxes, the GRF arrow, the foot support and the plots are coloured (most of the page
    // is text: about 0.25 % of the pixels are coloured when it is drawn, 0 when it is not).
    assert_screenshot_drawn(&png, &log, (1400, 1200), 0.001);
}
