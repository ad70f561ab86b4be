//! The `dynlift serve` page in real headless Chromium (Debian's `chromium`), driven through
//! the DevTools protocol (tests/common/browser.rs, [`Cdp`]) with real input: two values typed,
//! then two quick mouse drags of the boxes on the figure. The test checks, while the answers
//! come in, that any answer shown is for the inputs on screen; then that every output is for
//! the final inputs, that the answer moved to what `dynlift percentile TASK.toml --json`
//! gives for the same task, that the animation plays, that no console error was logged, and
//! that a screenshot is not blank. A second test uploads a motion-capture trial with its
//! force-plate file through the page's file inputs and checks that every repetition is
//! listed with its plates' comparison, as `dynlift analyze --plates` gives it, and that a
//! constant plate force's undefined correlations and lag are said so, not "NaN" or "+– s". A third holds
//! a box mid-drag: the page shows the direct search's answer, marked provisional (the
//! CLI's `--method direct` z), and letting go certifies it (the CLI's default z). A fourth lets
//! go while the held box's direct search is still in flight (its answer held back in the
//! page): the page waits for it instead of aborting it, then asks the certified search. A
//! fifth types a value: the page shows the direct search's answer at once, marked
//! provisional, and asks the certified search after its pause once the direct one answered;
//! a sixth does the same for a quick drag let go within the pause.
//!
//! Ignored by default (needs Chromium), as tests/html_browser.rs:
//! `cargo test --release --test serve_browser -- --ignored`. The screenshots are written to
//! target/serve_browser/ (not in git).

mod capture_support;
mod common;
use common::browser::{assert_no_console_errors, assert_screenshot_drawn, Cdp};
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

/// A fresh server and the page open on it in Chromium (1400 × 1200), once its first certified
/// answer (for the default inputs) is shown. The runtime must be kept alive while the page is used.
fn page_with_its_first_answer() -> (tokio::runtime::Runtime, Cdp) {
    let (runtime, addr) = start_server();
    let profile = std::env::temp_dir().join(format!("dynlift-serve-cdp-{}", addr.port()));
    let mut page = Cdp::launch(&profile, 600);
    page.open(&format!("http://{addr}/"), 1400, 1200);
    page.wait_for(
        "(() => { const a = document.getElementById('answer'); \
         return !!a && !!a.dataset.for && a.dataset.provisional === '0'; })()",
        240.0,
        "the first certified answer",
    );
    (runtime, page)
}

/// `dynlift percentile` on `task` written as a task file: its `--json` answer.
fn cli_percentile(task: &Task, dir: &Path) -> serde_json::Value {
    cli_json(task, dir, &["percentile"])
}

/// `dynlift ARGS TASK --json` on `task` written as a task file.
fn cli_json(task: &Task, dir: &Path, args: &[&str]) -> serde_json::Value {
    std::fs::create_dir_all(dir).unwrap();
    let file = dir.join("page.toml");
    std::fs::write(&file, toml::to_string(task).unwrap()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_dynlift"))
        .args(&args[..1])
        .arg(&file)
        .args(&args[1..])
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

/// The page's state as the test sees it: the inputs on screen and what each output is tagged
/// with (JSON text).
const PAGE_STATE: &str = r#"JSON.stringify((() => {
  const v = (id) => Number(document.getElementById(id).value);
  const tag = (id) => document.getElementById(id).dataset.for || null;
  return {
    inputs: { sz: v("sz"), sy: v("sy"), ez: v("ez"), ey: v("ey"), stature: v("stature"),
              weight: v("weight") },
    answer: tag("answer"),
    shown: ["answer", "bracket", "limiting", "capable", "joints", "niosh", "max-weight",
            "torque-plots", "anim"].map(tag),
    status: document.getElementById("status").className,
  };
})())"#;

/// The centre of the grip dot of the box `id` and the figure's CSS pixels per metre.
fn box_dot(page: &mut Cdp, id: &str) -> (f64, f64, f64) {
    let v = page.eval(&format!(
        "(() => {{ const d = document.querySelector('#{id} circle').getBoundingClientRect(); \
         const m = document.getElementById('figure').getScreenCTM(); \
         return [d.left + d.width / 2, d.top + d.height / 2, m.a * 200]; }})()"
    ));
    let n = |i: usize| v[i].as_f64().expect("a number");
    (n(0), n(1), n(2))
}

/// Press the end box with the mouse and move it 0.1 m down in six steps, holding it there (no
/// release); the screen point to let go at.
fn hold_end_box_lowered(page: &mut Cdp) -> (f64, f64) {
    let (x, y, per_m) = box_dot(page, "box-end");
    page.mouse("mouseMoved", x, y, false);
    page.mouse("mousePressed", x, y, true);
    for k in 1..=6 {
        page.mouse("mouseMoved", x, y + 0.1 * per_m * k as f64 / 6.0, true);
    }
    (x, y + 0.1 * per_m)
}

/// Wait for the page's trial analysis (`what`, for the messages) to show its plates' result:
/// the result, or the page's status once it no longer says "analysing" (an early return or an
/// error), which then fails the test with what the page said; a timeout means the request
/// itself never returned.
fn wait_for_trial_result(page: &mut Cdp, what: &str) {
    let ended = page.wait_for(
        "(() => { const p = document.getElementById('trial-result').dataset.plates; \
         const s = document.getElementById('trial-status').textContent; \
         return p || (s && !s.startsWith('analysing') ? 'status: ' + s : ''); })()",
        300.0,
        &format!("{what} (the page still says \"analysing\": /api/analyze did not answer)"),
    );
    assert!(
        !ended.as_str().is_some_and(|s| s.starts_with("status: ")),
        "{what} ended without a result: {ended}"
    );
}

/// Fail unless a shown answer is for the inputs on screen: the hands and the typed values of
/// the task it is tagged with are those in the inputs.
fn assert_answer_is_for_the_inputs(state: &serde_json::Value) {
    let Some(tag) = state["answer"].as_str() else {
        return;
    };
    let task: Task = serde_json::from_str(tag).expect("the tag is a task");
    let i = &state["inputs"];
    let on_screen = [
        (task.lift.hand_start.z_m, "sz"),
        (task.lift.hand_start.y_m, "sy"),
        (task.lift.hand_end.z_m, "ez"),
        (task.lift.hand_end.y_m, "ey"),
        (task.subject.stature_m, "stature"),
        (task.box_.weight_n, "weight"),
    ];
    for (shown, id) in on_screen {
        assert_eq!(
            Some(shown),
            i[id].as_f64(),
            "the page shows an answer for {id} = {shown}, the input says {}",
            i[id]
        );
    }
}

#[test]
#[ignore = "needs Chromium (/usr/bin/chromium); run with --ignored"]
fn a_real_mouse_drag_moves_the_answer_to_the_clis_answer_for_the_inputs_on_screen() {
    let (_runtime, mut page) = page_with_its_first_answer();
    let before: f64 = page
        .eval("Number(document.getElementById('answer').dataset.z)")
        .as_f64()
        .unwrap();
    // Typed, as a user types: stature and box weight.
    page.type_into("stature", "1.75");
    page.type_into("weight", "150");
    // Two drags in quick succession with the mouse (real input events, hit-tested by the
    // browser): the end box 0.1 m forward and 0.2 m down, then the start box 0.05 m forward
    // and 0.1 m up. Only the final inputs may be answered.
    let (x, y, per_m) = box_dot(&mut page, "box-end");
    page.drag(x, y, 0.1 * per_m, 0.2 * per_m, 8);
    let (x, y, per_m) = box_dot(&mut page, "box-start");
    page.drag(x, y, 0.05 * per_m, -0.1 * per_m, 8);
    // Until every answer is in: whenever an answer is shown, it is for the inputs on screen.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(400);
    let state = loop {
        let state: serde_json::Value =
            serde_json::from_str(page.eval(PAGE_STATE).as_str().unwrap()).unwrap();
        assert_answer_is_for_the_inputs(&state);
        let all_in = state["shown"]
            .as_array()
            .unwrap()
            .iter()
            .all(|t| t.as_str().is_some());
        if all_in && state["status"].as_str().unwrap().contains("done") {
            break state;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "the answers did not all come in: {state}"
        );
        std::thread::sleep(std::time::Duration::from_millis(100));
    };
    let task_json = state["answer"].as_str().unwrap().to_string();
    for t in state["shown"].as_array().unwrap() {
        assert_eq!(
            t.as_str(),
            Some(task_json.as_str()),
            "an output is for other inputs"
        );
    }
    let mut task: Task = serde_json::from_str(&task_json).unwrap();
    // The drags moved the hands (the page rounds to 5 mm), and nothing else moved.
    assert_eq!(task.subject.stature_m, 1.75);
    assert_eq!(task.box_.weight_n, 150.0);
    let (s, e) = (&task.lift.hand_start, &task.lift.hand_end);
    assert!(
        (e.z_m - 0.517).abs() < 0.008 && (e.y_m - 0.888).abs() < 0.008,
        "the end box is at {e:?}"
    );
    assert!(
        (s.z_m - 0.468).abs() < 0.008 && (s.y_m - 0.170).abs() < 0.008,
        "the start box is at {s:?}"
    );
    // The answer moved, to what the CLI gives for the same task (the server's 5 s solve cap
    // written into the file).
    task.optimisation.max_time_s = task.optimisation.max_time_s.min(5.0);
    let shots = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/serve_browser");
    let cli = cli_percentile(&task, &shots);
    let z = cli["z"].as_f64().expect("the dragged lift has a z*");
    let page_z = page
        .eval("Number(document.getElementById('answer').dataset.z)")
        .as_f64()
        .unwrap();
    assert!((page_z - z).abs() < 1e-9, "page z {page_z}, CLI z {z}");
    // The capable shares (each population's search shared with /api/percentile through the
    // server's cache) are those `dynlift capable --no-per-joint` gives for the same task.
    let cli = cli_json(&task, &shots, &["capable", "--no-per-joint"]);
    let want: Vec<(Option<f64>, Option<f64>)> = cli["populations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["capable_percent"].as_f64(), p["z"].as_f64()))
        .collect();
    let shown = page
        .eval("document.getElementById('capable').dataset.shares")
        .as_str()
        .map(str::to_string)
        .expect("the capable shares are shown");
    let shown: Vec<(Option<f64>, Option<f64>)> = serde_json::from_str(&shown).unwrap();
    assert_eq!(shown.len(), 2, "{shown:?}");
    assert_eq!(shown, want, "page's capable shares against the CLI's");
    assert!(
        (page_z - before).abs() > 1e-6,
        "the answer did not move ({before} before the drags)"
    );
    let answer = page
        .eval("document.getElementById('answer').textContent")
        .as_str()
        .unwrap()
        .to_string();
    assert!(answer.contains(&format!("z = {z:.3}")), "{answer}");
    // The animation plays, and the figure has its stick, GRF and foot support.
    page.wait_for(
        "Number(document.getElementById('anim').dataset.framesAdvanced) >= 10",
        60.0,
        "the animation to advance 10 frames",
    );
    let anim = page.eval(
        "(() => { const a = document.getElementById('anim'); return [a.dataset.playing, \
         Number(a.dataset.frameCount), \
         document.getElementById('stick-leg').getAttribute('points').split(' ').length, \
         document.getElementById('grf-arrow').getAttribute('y2') !== null, \
         document.getElementById('fsr').getAttribute('x1') !== null]; })()",
    );
    assert_eq!(anim[0], "1", "the animation is not playing");
    assert!(anim[1].as_f64().unwrap() > 10.0, "{anim}");
    assert_eq!(anim[2], 4, "{anim}");
    assert_eq!(anim[3], true, "no GRF arrow");
    assert_eq!(anim[4], true, "no foot support");
    assert_eq!(
        page.eval("document.querySelectorAll('[data-joint]').length"),
        6,
        "six torque plots"
    );
    // No console error, and the page is drawn.
    let errors = page.console_errors();
    assert!(errors.is_empty(), "console errors: {errors:#?}");
    std::fs::create_dir_all(&shots).unwrap();
    let png = shots.join("dragged.png");
    std::fs::write(&png, page.screenshot()).unwrap();
    assert_screenshot_drawn(&png, &page.log(), (1400, 1200), 0.001);
}

#[test]
#[ignore = "needs Chromium (/usr/bin/chromium); run with --ignored"]
fn a_box_held_mid_drag_shows_the_direct_searchs_answer_marked_provisional_and_letting_go_certifies_it(
) {
    let (_runtime, mut page) = page_with_its_first_answer();
    // Press the end box, move it 0.1 m down, and hold it there (no release).
    let (x1, y1) = hold_end_box_lowered(&mut page);
    page.wait_for(
        "document.getElementById('answer').dataset.provisional === '1'",
        240.0,
        "the provisional answer while the box is held",
    );
    let state: serde_json::Value =
        serde_json::from_str(page.eval(PAGE_STATE).as_str().unwrap()).unwrap();
    assert_answer_is_for_the_inputs(&state);
    assert!(
        state["status"].as_str().unwrap().contains("provisional"),
        "{state}"
    );
    let mut task: Task = serde_json::from_str(state["answer"].as_str().unwrap()).unwrap();
    assert!(
        (task.lift.hand_end.y_m - 0.988).abs() < 0.008,
        "the end box is at {:?}",
        task.lift.hand_end
    );
    task.optimisation.max_time_s = task.optimisation.max_time_s.min(5.0);
    let shots = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/serve_browser_held");
    let direct = cli_json(
        &task,
        &shots,
        &["percentile", "--method", "direct", "--no-per-joint"],
    );
    let shown_z = |page: &mut Cdp| {
        page.eval("Number(document.getElementById('answer').dataset.z)")
            .as_f64()
            .unwrap()
    };
    let z = direct["z"].as_f64().expect("the held lift has a direct z");
    assert!(
        (shown_z(&mut page) - z).abs() < 1e-9,
        "page {}, CLI direct {z}",
        shown_z(&mut page)
    );
    let text = |page: &mut Cdp, id: &str| {
        page.eval(&format!("document.getElementById('{id}').textContent"))
            .as_str()
            .unwrap()
            .to_string()
    };
    assert!(
        text(&mut page, "answer").starts_with("Provisional"),
        "{}",
        text(&mut page, "answer")
    );
    assert!(
        text(&mut page, "bracket").starts_with("Not certified"),
        "{}",
        text(&mut page, "bracket")
    );
    // The certified-only outputs wait for the release.
    assert_eq!(
        page.eval("document.getElementById('joints').dataset.for || null"),
        serde_json::Value::Null
    );
    // Letting go certifies the same inputs: the CLI's certified answer, no longer marked.
    page.mouse("mouseReleased", x1, y1, true);
    page.wait_for(
        "document.getElementById('answer').dataset.provisional === '0' && \
         document.getElementById('status').className.includes('done')",
        400.0,
        "the certified answer after letting go",
    );
    let after: serde_json::Value =
        serde_json::from_str(page.eval(PAGE_STATE).as_str().unwrap()).unwrap();
    assert_eq!(
        after["answer"], state["answer"],
        "letting go changed the inputs"
    );
    for t in after["shown"].as_array().unwrap() {
        assert_eq!(
            t, &after["answer"],
            "an output is for other inputs: {after}"
        );
    }
    let certified = cli_percentile(&task, &shots);
    let z = certified["z"].as_f64().expect("a certified z*");
    assert!(
        (shown_z(&mut page) - z).abs() < 1e-9,
        "page {}, CLI {z}",
        shown_z(&mut page)
    );
    assert!(!text(&mut page, "answer").starts_with("Provisional"));
    let errors = page.console_errors();
    assert!(errors.is_empty(), "console errors: {errors:#?}");
}

/// A `fetch` wrapper for the page that logs each `/api/percentile` request (its method, when
/// it was answered, whether it was aborted) and holds every direct search's answer back until
/// `window.__open()`: the test can then let go of the box while that request is surely still
/// in flight.
const GATED_FETCH: &str = r#"(() => {
  const real = window.fetch.bind(window);
  let open;
  window.__gate = new Promise((r) => { open = r; });
  window.__open = () => open();
  window.__log = [];
  window.fetch = async (path, init) => {
    if (path !== "/api/percentile") return real(path, init);
    const body = JSON.parse(init.body);
    const e = { method: body.method || "certified", perJoint: body.per_joint, started: performance.now(),
                answered: false, ended: null, aborted: false };
    window.__log.push(e);
    const signal = init.signal;
    try {
      const r = await real(path, init);
      e.answered = true;
      if (e.method === "direct") {
        await Promise.race([window.__gate, new Promise((_, reject) => {
          const no = () => reject(new DOMException("aborted", "AbortError"));
          if (signal.aborted) no(); else signal.addEventListener("abort", no);
        })]);
      }
      e.ended = performance.now();
      return r;
    } catch (err) {
      e.aborted = err.name === "AbortError";
      e.ended = performance.now();
      throw err;
    }
  };
  return true;
})()"#;

/// The page's last direct `/api/percentile` request and the first certified headline asked
/// after it, as logged by [`GATED_FETCH`] (JSON text).
const LOGGED: &str = r#"JSON.stringify((() => {
  const log = window.__log;
  const i = log.map((e) => e.method).lastIndexOf("direct");
  return { direct: i < 0 ? null : log[i],
           certified: log.slice(i + 1).find((e) => e.method === "certified" && e.perJoint === false) || null };
})())"#;

#[test]
#[ignore = "needs Chromium (/usr/bin/chromium); run with --ignored"]
fn letting_go_while_the_direct_search_runs_waits_for_it_and_then_certifies() {
    assert_direct_then_certified(
        |page| {
            // Press the end box, move it 0.1 m down and hold it until its direct search has
            // answered on the server (the answer is held back in the page); then let go while
            // the page still waits for it.
            let (x1, y1) = hold_end_box_lowered(page);
            page.wait_for(
                "window.__log.some((e) => e.method === 'direct' && e.answered && e.ended === null)",
                240.0,
                "the held box's direct search answered on the server, held back in the page",
            );
            page.mouse("mouseReleased", x1, y1, true);
        },
        |task| {
            let e = &task.lift.hand_end;
            assert!((e.y_m - 0.988).abs() < 0.008, "the end box is at {e:?}");
        },
        "released",
    );
}

/// After `change` (made on the page with its first answer), the page shows the direct search's
/// answer first, marked provisional (the CLI's `--method direct` z), asks the certified search
/// only once that direct search has answered (its answer is held back by [`GATED_FETCH`] for
/// well past the 50 ms pause), and ends at the CLI's certified z for the inputs on screen,
/// which `check` is given. `name` names the screenshots directory.
fn assert_direct_then_certified(
    change: impl FnOnce(&mut Cdp),
    check: impl FnOnce(&Task),
    name: &str,
) {
    let (_runtime, mut page) = page_with_its_first_answer();
    assert_eq!(page.eval(GATED_FETCH), serde_json::Value::Bool(true));
    // Every answer the page shows, in order: whether provisional, and its z.
    page.eval(
        "window.__shown = []; new MutationObserver(() => { \
         const a = document.getElementById('answer'); \
         if (a.dataset.for) window.__shown.push([a.dataset.provisional, Number(a.dataset.z)]); \
         }).observe(document.getElementById('answer'), { attributes: true }); true",
    );
    change(&mut page);
    page.wait_for(
        "window.__log.some((e) => e.method === 'direct' && e.answered && e.ended === null)",
        120.0,
        "the change's direct search answered on the server, held back in the page",
    );
    // Well past the page's 50 ms pause: the certified search still waits for the direct one.
    std::thread::sleep(std::time::Duration::from_millis(300));
    let waiting: serde_json::Value =
        serde_json::from_str(page.eval(LOGGED).as_str().unwrap()).unwrap();
    assert_eq!(waiting["direct"]["aborted"], false, "{waiting}");
    assert_eq!(waiting["certified"], serde_json::Value::Null, "{waiting}");
    page.eval("window.__open()");
    page.wait_for(
        "document.getElementById('answer').dataset.provisional === '0' && \
         document.getElementById('status').className.includes('done')",
        400.0,
        "the certified answer after the change",
    );
    let logged: serde_json::Value =
        serde_json::from_str(page.eval(LOGGED).as_str().unwrap()).unwrap();
    assert!(
        logged["certified"]["started"].as_f64().unwrap()
            >= logged["direct"]["ended"].as_f64().unwrap(),
        "{logged}"
    );
    let state: serde_json::Value =
        serde_json::from_str(page.eval(PAGE_STATE).as_str().unwrap()).unwrap();
    assert_answer_is_for_the_inputs(&state);
    for t in state["shown"].as_array().unwrap() {
        assert_eq!(
            t, &state["answer"],
            "an output is for other inputs: {state}"
        );
    }
    let mut task: Task = serde_json::from_str(state["answer"].as_str().unwrap()).unwrap();
    check(&task);
    task.optimisation.max_time_s = task.optimisation.max_time_s.min(5.0);
    let shots = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("target/serve_browser_{name}"));
    let direct = cli_json(
        &task,
        &shots,
        &["percentile", "--method", "direct", "--no-per-joint"],
    );
    let certified = cli_percentile(&task, &shots);
    let (zd, zc) = (
        direct["z"].as_f64().unwrap(),
        certified["z"].as_f64().unwrap(),
    );
    // First the direct search's answer, marked provisional; last the certified one.
    let shown: Vec<(String, f64)> = serde_json::from_value(page.eval("window.__shown")).unwrap();
    let first = shown.first().expect("an answer was shown");
    assert_eq!(first.0, "1", "{shown:?}");
    assert!((first.1 - zd).abs() < 1e-9, "{shown:?}, CLI direct {zd}");
    let last = shown.last().unwrap();
    assert_eq!(last.0, "0", "{shown:?}");
    assert!((last.1 - zc).abs() < 1e-9, "{shown:?}, CLI certified {zc}");
    let errors = page.console_errors();
    assert!(errors.is_empty(), "console errors: {errors:#?}");
}

#[test]
#[ignore = "needs Chromium (/usr/bin/chromium); run with --ignored"]
fn a_typed_change_is_answered_by_the_direct_search_at_once_then_certified() {
    assert_direct_then_certified(
        |page| page.type_into("weight", "150"),
        |task| assert_eq!(task.box_.weight_n, 150.0),
        "typed",
    );
}

/// A quick drag, let go within the page's pause after its last move, is answered as a typed
/// change.
#[test]
#[ignore = "needs Chromium (/usr/bin/chromium); run with --ignored"]
fn a_quick_drag_let_go_within_the_pause_is_answered_as_a_typed_change() {
    assert_direct_then_certified(
        |page| {
            let (x, y, per_m) = box_dot(page, "box-end");
            page.drag(x, y, 0.0, 0.1 * per_m, 4);
        },
        |task| {
            let e = &task.lift.hand_end;
            assert!((e.y_m - 0.988).abs() < 0.008, "the end box is at {e:?}");
        },
        "quick",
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
            "--window-size=1400,1450",
            "--hide-scrollbars",
        ],
        "shot",
        addr.port(),
    );
    assert_no_console_errors(&log);
    // The boxes, the GRF arrow, the foot support and the plots are coloured (most of the page
    // is text: about 0.25 % of the pixels are coloured when it is drawn, 0 when it is not).
    assert_screenshot_drawn(&png, &log, (1400, 1450), 0.001);
    // The README's screenshot: DYNLIFT_SERVE_SCREENSHOT=docs/serve.png (relative to the crate).
    if let Some(to) = std::env::var_os("DYNLIFT_SERVE_SCREENSHOT") {
        std::fs::copy(&png, Path::new(env!("CARGO_MANIFEST_DIR")).join(to)).unwrap();
    }
}

#[test]
#[ignore = "needs Chromium (/usr/bin/chromium); run with --ignored"]
fn an_uploaded_trial_with_its_force_plates_is_analysed_as_the_cli_analyses_it() {
    use capture_support::*;
    use dynlift::model::{Model, SubjectSpec};
    // A two-lift Motive take and its Motive plate CSV (tests/capture_support), as files.
    let model = Model::new(&SubjectSpec::male(1.80, 80.0)).unwrap();
    let g = generate(&model, 100.0, 2, 15.0, 21);
    let lab = Lab::y_up(20.0);
    // Gaps within the page's (and the CLI's) default longest gap filled, 0.1 s.
    let noise = Noise {
        max_gap_s: 0.08,
        ..LAB_NOISE
    };
    let trial = markers(&model, &g, &lab, noise, true, 21);
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/serve_browser/trial");
    std::fs::create_dir_all(&dir).unwrap();
    let (take, plate) = (dir.join("take.csv"), dir.join("take_plate.csv"));
    std::fs::write(&take, write_motive(&trial, MotiveLayout::V1_22)).unwrap();
    std::fs::write(
        &plate,
        write_motive_plate_csv(&plate_samples(&model, &g, &lab, 10), 10, &lab),
    )
    .unwrap();
    let w = 15.0 * 9.81;
    let out = Command::new(env!("CARGO_BIN_EXE_dynlift"))
        .arg("analyze")
        .arg(&take)
        .args(["--mass", "80", "--stature", "1.8", "--max-gap", "0.1"])
        .arg("--box-weight")
        .arg(w.to_string())
        .arg("--plates")
        .arg(&plate)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let cli: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let reps = cli["repetitions"].as_array().unwrap();
    assert_eq!(reps.len(), 2, "{cli}");

    let (_runtime, addr) = start_server();
    let profile = std::env::temp_dir().join(format!("dynlift-serve-cdp-trial-{}", addr.port()));
    let mut page = Cdp::launch(&profile, 600);
    page.open(&format!("http://{addr}/"), 1400, 1200);
    // The page's script has run (its handlers are attached): the button exists as soon as
    // the HTML is parsed, before the deferred script runs, and a click then did nothing.
    page.wait_for(
        "(document.documentElement || { dataset: {} }).dataset.ready === '1'",
        120.0,
        "the page's script",
    );
    // The files chosen as a user chooses them (the file inputs' own files).
    for (id, files) in [("trial-file", vec![&take]), ("trial-plates", vec![&plate])] {
        let input = page.call(
            "Runtime.evaluate",
            serde_json::json!({ "expression": format!("document.getElementById('{id}')") }),
        );
        let files: Vec<String> = files.iter().map(|p| p.display().to_string()).collect();
        page.call(
            "DOM.setFileInputFiles",
            serde_json::json!({ "files": files, "objectId": input["result"]["objectId"] }),
        );
    }
    page.eval(&format!(
        "(() => {{ const set = (id, v) => {{ document.getElementById(id).value = v; }}; \
         set('trial-mass', '80'); set('trial-stature', '1.8'); set('trial-box', '{w}'); \
         document.getElementById('trial-go').click(); return 1; }})()"
    ));
    // The click started the analysis: the page says so at once (or says why it did not).
    let started = page.eval("document.getElementById('trial-status').textContent");
    assert!(
        started.as_str().is_some_and(|s| !s.is_empty()),
        "the click on Analyse started nothing: the status is {started}"
    );
    wait_for_trial_result(&mut page, "the trial's analysis");
    let shown = page.eval(
        "(() => { const r = document.getElementById('trial-result'); \
         const rows = (id) => Array.from(document.querySelectorAll(`#${id} tbody tr`)) \
           .map((tr) => Array.from(tr.children).map((td) => td.textContent)); \
         return { reps: Number(r.dataset.reps), plates: Number(r.dataset.plates), \
           z: rows('trial-result table:first-of-type').map((c) => c[3]), \
           plateRows: rows('trial-plates-table'), \
           plots: document.querySelectorAll('#trial-plate-plots svg').length, \
           status: document.getElementById('trial-status').textContent }; })()",
    );
    assert_eq!(shown["reps"], 2, "{shown}");
    assert_eq!(
        shown["plates"], 2,
        "every repetition has its plates: {shown}"
    );
    assert_eq!(shown["plots"], 2, "{shown}");
    for (k, r) in reps.iter().enumerate() {
        let a = &r["analysis"];
        let p = &a["plates"];
        assert_eq!(
            shown["z"][k].as_str(),
            Some(format!("{:.3}", a["z"].as_f64().unwrap()).as_str()),
            "rep {}: {shown}",
            k + 1
        );
        let row = &shown["plateRows"][k];
        assert_eq!(
            row[1].as_str(),
            Some(p["frames"].to_string().as_str()),
            "{row}"
        );
        let rms = format!("{:.1} N", p["rms_vertical_n"].as_f64().unwrap());
        assert!(
            row[2].as_str().unwrap().starts_with(&rms),
            "{row} vs the CLI's {rms}"
        );
    }
    assert!(
        shown["status"]
            .as_str()
            .unwrap()
            .contains("2 lift(s) found"),
        "{shown}"
    );
    // The same take against a plate whose force never changes: the correlations and the lag
    // are undefined (null in the JSON, as `analyze` says in words), and the table says so
    // instead of "+– s" or "NaN".
    let constant = dir.join("constant_plate.csv");
    let mut text = String::from("time,fx,fy,fz,cop_x,cop_y,cop_z\n");
    for i in 0..6000 {
        // The lab is y-up: fy is the vertical force.
        text.push_str(&format!("{},0,1000,0,0.1,0,0.1\n", i as f64 / 100.0));
    }
    std::fs::write(&constant, text).unwrap();
    let input = page.call(
        "Runtime.evaluate",
        serde_json::json!({ "expression": "document.getElementById('trial-plates')" }),
    );
    page.call(
        "DOM.setFileInputFiles",
        serde_json::json!({ "files": [constant.display().to_string()],
            "objectId": input["result"]["objectId"] }),
    );
    page.eval(
        "(() => { document.getElementById('trial-result').dataset.plates = ''; \
         document.getElementById('trial-go').click(); return 1; })()",
    );
    wait_for_trial_result(&mut page, "the trial's analysis against a constant plate");
    let rows = page.eval(
        "Array.from(document.querySelectorAll('#trial-plates-table tbody tr')) \
           .map((tr) => Array.from(tr.children).map((td) => td.textContent))",
    );
    let rows = rows.as_array().expect("the plates table's rows");
    assert!(!rows.is_empty(), "no plate rows against the constant plate");
    for row in rows {
        let cells: Vec<&str> = row
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_str().unwrap())
            .collect();
        assert_ne!(cells[1], "0", "the constant plate is loaded: {cells:?}");
        assert_eq!(cells[3], "–", "r of a constant force: {cells:?}");
        assert_eq!(
            cells[7], "undefined",
            "the lag of a constant plate: {cells:?}"
        );
        assert!(
            cells
                .iter()
                .all(|c| !c.contains("NaN") && !c.contains("+–")),
            "{cells:?}"
        );
    }
    let errors = page.console_errors();
    assert!(errors.is_empty(), "console errors: {errors:#?}");
}
