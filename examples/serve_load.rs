//! A bounded load test of `dynlift serve` on loopback: starts the web app in-process on
//! 127.0.0.1 (any free port), runs CLIENTS threads × REQUESTS percentile requests each, and
//! prints p50/p99 latency of answered requests (cache misses and hits apart), 503 retries,
//! errors and peak memory. It stops by itself.
//!
//!     cargo run --release --example serve_load -- [CLIENTS=8] [REQUESTS=200] [DISTINCT=16]
//!     cargo run --release --example serve_load -- page [CHANGES=16, at most 40] [sequential]
//!     cargo run --release --example serve_load -- drag [POSITIONS=60] [DWELL_MS=1000] [ADDR|-] [STOP_EVERY=0]
//!
//! `drag` is what one user sees while dragging the box: one page moves the lift's end in
//! 5 mm steps (as the page rounds a drag), each position new (nothing from the cache). After
//! each move it waits the page's 50 ms pause, then asks what the page asked before the
//! fifteenth session (a typed change, or a quick drag let go within the pause; the page now
//! asks the direct search first, `DRAG_TYPED=1` below), so the headline is the certified
//! search alone, in the page's order:
//! NIOSH beside the percentile (`per_joint: false`, the headline), then the motion beside the
//! capable shares, then each joint's own z, then the heaviest box at the 50th percentile, each
//! request with the page's `x-dynlift-client` and `x-dynlift-seq`. DWELL_MS after a move the
//! box moves again: whatever is still being asked for the old position is aborted (its
//! connections closed, as the page's `AbortController` does). It prints p50/p99 of the time
//! from the first request of a position to the headline answer and to the full update (every
//! stage answered), over the positions that got that far, and how many were cut short. With
//! STOP_EVERY = n, every n-th position is a stop: the user holds the box there until the full
//! update has come (the times after a stop are printed apart: what a fast drag leaves
//! behind shows there). Beside the headline it prints the headline search's own `time_s` (from
//! the answer) and, per position, the headline's time less it: what the server and the
//! connection add to the search. With `DRAG_HELD=1` the box is held down through the drag, as
//! the page answers it then: each position asks only NIOSH and the headline with
//! `"method": "direct"` (the page's provisional answer); a stop is the box held there until
//! its provisional answer has come, then let go: the times after a stop count from letting go,
//! to the certified headline (which the server starts from that direct search's minimum) and
//! to the full update. With `DRAG_TYPED=1` each position is typed, as the page answers a typed
//! change: NIOSH and the direct search asked at once, the page's 50 ms pause, then, once the
//! direct search has answered, the certified headline (which the server starts from that
//! search's minimum) and the full update; the times from the change, the pause included, are
//! printed too. ADDR (`127.0.0.1:PORT`) measures a `dynlift serve` running elsewhere
//! (e.g. another build) instead of one started in-process (`-`).
//!
//! `page` replays what the page asks after each change of its inputs, one page, one change
//! after another (each a new end height, so nothing comes from the cache): the percentile
//! (`per_joint: false`, the answer sentence and its bracket), then the capable shares and the
//! percentile with each joint's own z at once (`sequential`: one after the other, as the page
//! asked before the fourth session); it prints p50/p99 of the time from the change
//! to the answer, to each joint's own z and to the capable shares (the page's 50 ms pause
//! after a change is not included).
//!
//! Each client cycles through DISTINCT tasks of its own (the lift's end height differs), so
//! CLIENTS × DISTINCT requests are computed and the rest come from the cache. A 503 (every
//! solve slot busy) is retried after 0.2 s, as the page does; the latency counts from the first
//! try. The client is a minimal HTTP/1.1 `Connection: close` client over `TcpStream`, enough
//! for this test.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

fn task_body(client: usize, k: usize) -> String {
    let end_y = 0.90 + 0.005 * (client * 16 + k) as f64;
    format!(
        r#"{{"task":{{"subject":{{"stature_m":1.808,"mass_kg":82.17,"sex":"male"}},"box":{{"weight_n":233.73}},"lift":{{"duration_s":1.44,"hand_start":{{"z_m":0.418,"y_m":0.07}},"hand_end":{{"z_m":0.417,"y_m":{end_y:.3}}}}}}},"per_joint":false}}"#
    )
}

/// One POST; returns the status code and the `x-dynlift-cache` header.
fn post(addr: SocketAddr, path: &str, body: &str) -> std::io::Result<(u16, String)> {
    post_with(addr, path, body, "")
}

/// One POST with `extra` header lines (each ending in CRLF).
fn post_with(
    addr: SocketAddr,
    path: &str,
    body: &str,
    extra: &str,
) -> std::io::Result<(u16, String)> {
    let mut s = TcpStream::connect(addr)?;
    s.set_read_timeout(Some(Duration::from_secs(300)))?;
    write!(
        s,
        "POST {path} HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\nContent-Length: {}\r\n{extra}Connection: close\r\n\r\n{body}",
        body.len()
    )?;
    let mut out = Vec::new();
    s.read_to_end(&mut out)?;
    let text = String::from_utf8_lossy(&out);
    let status = text
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    let cache = text
        .lines()
        .find_map(|l| l.strip_prefix("x-dynlift-cache: "))
        .unwrap_or("")
        .trim()
        .to_string();
    Ok((status, cache))
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() as f64 - 1.0) * q).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

/// One line of the drag's table: `name`, and the count, p50, p99 and maximum of the sorted
/// times `v` (ms).
fn print_row(name: &str, v: &[f64]) {
    println!(
        "{name:>22}: n = {:>3}, p50 {:>7.1} ms, p99 {:>7.1} ms, max {:>7.1} ms",
        v.len(),
        quantile(v, 0.5),
        quantile(v, 0.99),
        v.last().copied().unwrap_or(f64::NAN)
    );
}

fn peak_rss_mb() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// The page's questions after each of `changes` changes (see the module doc).
fn page(addr: SocketAddr, changes: usize, sequential: bool) {
    let mut rows = Vec::new(); // (answer, joints, capable) ms
    let mut errors = 0;
    for k in 0..changes {
        let task = task_body(0, k);
        let task = task.trim_end_matches(r#","per_joint":false}"#).to_string();
        let headers = format!(
            "x-dynlift-client: serve-load\r\nx-dynlift-seq: {}\r\n",
            k + 1
        );
        let ask = |path: &str, tail: &str| {
            let t0 = Instant::now();
            let r = post_with(addr, path, &format!("{task},{tail}}}"), &headers);
            (
                r.map(|r| r.0).unwrap_or(0),
                t0.elapsed().as_secs_f64() * 1e3,
            )
        };
        let t0 = Instant::now();
        let (s, answer) = ask("/api/percentile", r#""per_joint":false"#);
        let base = t0.elapsed().as_secs_f64() * 1e3;
        let ((sj, joints), (sc, capable)) = if sequential {
            let (sc, capable) = ask("/api/capable", r#""per_joint":false"#);
            let (sj, joints) = ask("/api/percentile", r#""per_joint":true"#);
            ((sj, capable + joints), (sc, capable))
        } else {
            std::thread::scope(|sc| {
                let j = sc.spawn(|| ask("/api/percentile", r#""per_joint":true"#));
                let c = sc.spawn(|| ask("/api/capable", r#""per_joint":false"#));
                (j.join().expect("joints"), c.join().expect("capable"))
            })
        };
        if [s, sj, sc].iter().any(|&s| s != 200) {
            errors += 1;
            continue;
        }
        rows.push((answer, base + joints, base + capable));
    }
    let order = if sequential {
        "capable, then each joint's own z"
    } else {
        "capable and each joint's own z at once"
    };
    println!("one page, {changes} changes (each computed: no cache; {order}), loopback {addr}");
    println!("errors {errors}");
    for (name, pick) in [
        ("answer", 0usize),
        ("each joint's own z", 1),
        ("capable shares", 2),
    ] {
        let mut v: Vec<f64> = rows.iter().map(|r| [r.0, r.1, r.2][pick]).collect();
        v.sort_by(f64::total_cmp);
        println!(
            "{name:>20}: n = {:>3}, p50 {:>8.1} ms, p99 {:>8.1} ms, max {:>8.1} ms",
            v.len(),
            quantile(&v, 0.5),
            quantile(&v, 0.99),
            v.last().copied().unwrap_or(f64::NAN)
        );
    }
}

/// The open connections of one position's requests, closed all at once when the box moves on
/// (the page's `AbortController`).
#[derive(Default)]
struct Aborter {
    aborted: std::sync::atomic::AtomicBool,
    open: std::sync::Mutex<Vec<TcpStream>>,
}

impl Aborter {
    fn abort(&self) {
        self.aborted
            .store(true, std::sync::atomic::Ordering::SeqCst);
        for s in self.open.lock().expect("connections").drain(..) {
            let _ = s.shutdown(std::net::Shutdown::Both);
        }
    }
    fn is_aborted(&self) -> bool {
        self.aborted.load(std::sync::atomic::Ordering::SeqCst)
    }
}

/// What one of a position's requests came to.
enum Answer {
    /// 200, with the body.
    Ok(String),
    /// 409: the server knows of a newer position.
    Superseded,
    /// Aborted by the client (the box moved on).
    Aborted,
    /// Anything else.
    Failed(String),
}

/// One POST of the page for a position: the page's headers; a 503 is retried after 150 ms
/// (as the page does) until `aborter` is set.
fn page_post(addr: SocketAddr, path: &str, body: &str, seq: usize, aborter: &Aborter) -> Answer {
    loop {
        if aborter.is_aborted() {
            return Answer::Aborted;
        }
        let reply = (|| -> std::io::Result<(u16, String)> {
            let mut s = TcpStream::connect(addr)?;
            s.set_read_timeout(Some(Duration::from_secs(300)))?;
            aborter
                .open
                .lock()
                .expect("connections")
                .push(s.try_clone()?);
            if aborter.is_aborted() {
                return Ok((0, String::new()));
            }
            write!(
                s,
                "POST {path} HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nx-dynlift-client: drag\r\nx-dynlift-seq: {seq}\r\nConnection: close\r\n\r\n{body}",
                body.len()
            )?;
            let mut out = Vec::new();
            s.read_to_end(&mut out)?;
            let text = String::from_utf8_lossy(&out);
            let status = text
                .split_whitespace()
                .nth(1)
                .and_then(|c| c.parse().ok())
                .unwrap_or(0);
            let body = text
                .split_once("\r\n\r\n")
                .map(|(_, b)| b.to_string())
                .unwrap_or_default();
            Ok((status, body))
        })();
        match reply {
            _ if aborter.is_aborted() => return Answer::Aborted,
            Ok((200, body)) => return Answer::Ok(body),
            Ok((409, _)) => return Answer::Superseded,
            Ok((503, _)) => std::thread::sleep(Duration::from_millis(150)),
            Ok((status, body)) => return Answer::Failed(format!("{path}: {status} {body}")),
            Err(e) => return Answer::Failed(format!("{path}: {e}")),
        }
    }
}

/// The page's task (as its `screenTask` builds it) with the lift's end at height `end_y`.
fn page_task(end_y: f64) -> String {
    format!(
        r#"{{"name":"page","subject":{{"stature_m":1.808,"mass_kg":82.17,"sex":"male"}},"box":{{"weight_n":233.73,"depth_m":0.3,"height_m":0.25}},"lift":{{"duration_s":1.44,"hand_start":{{"z_m":0.418,"y_m":0.07}},"hand_end":{{"z_m":0.417,"y_m":{end_y:.3}}}}},"niosh":{{"frequency_lifts_per_min":1,"work_duration":"short","coupling":"fair","asymmetry_deg":0}}}}"#
    )
}

/// When each stage of one position answered, ms after its first request (`None`: not
/// answered).
#[derive(Default, Clone)]
struct Stages {
    niosh: Option<f64>,
    headline: Option<f64>,
    /// The headline search's own `time_s` in the answer, ms (the rest of `headline` is the
    /// server's and the connection's).
    headline_search: Option<f64>,
    motion: Option<f64>,
    capable: Option<f64>,
    joints: Option<f64>,
    max_weight: Option<f64>,
    superseded: bool,
    error: Option<String>,
}

impl Stages {
    /// The full update: every stage answered (the motion only if the headline had one).
    fn full(&self, has_motion: bool) -> Option<f64> {
        let mut all = vec![
            self.niosh?,
            self.headline?,
            self.capable?,
            self.joints?,
            self.max_weight?,
        ];
        if has_motion {
            all.push(self.motion?);
        }
        all.into_iter().reduce(f64::max)
    }
}

/// The page's questions for one position, in its order (see the module doc).
fn page_stages(
    addr: SocketAddr,
    task: &str,
    seq: usize,
    aborter: &Aborter,
    t0: Instant,
    held: bool,
) -> (Stages, bool) {
    let ms = || t0.elapsed().as_secs_f64() * 1e3;
    let mut st = Stages::default();
    let mut has_motion = false;
    let note = |st: &mut Stages, a: &Answer| match a {
        Answer::Superseded => st.superseded = true,
        Answer::Failed(e) => st.error = Some(e.clone()),
        _ => {}
    };
    std::thread::scope(|sc| {
        let niosh = sc.spawn(|| {
            let a = page_post(
                addr,
                "/api/niosh",
                &format!(r#"{{"task":{task}}}"#),
                seq,
                aborter,
            );
            (a, ms())
        });
        let mut motion = None;
        let mut heaviest = None;
        // A held box is answered by the direct search alone (the page's provisional answer).
        let method = if held { r#","method":"direct""# } else { "" };
        let head = page_post(
            addr,
            "/api/percentile",
            &format!(r#"{{"task":{task},"per_joint":false{method}}}"#),
            seq,
            aborter,
        );
        'stages: {
            let Answer::Ok(body) = &head else {
                note(&mut st, &head);
                break 'stages;
            };
            st.headline = Some(ms());
            let p: serde_json::Value = serde_json::from_str(body).expect("percentile JSON");
            st.headline_search = p["time_s"].as_f64().map(|s| s * 1e3);
            if held {
                break 'stages;
            }
            let pred = &p["prediction"];
            if pred["x"].is_array() {
                has_motion = true;
                let body = format!(r#"{{"task":{task},"z":{},"x":{}}}"#, pred["z"], pred["x"]);
                motion = Some(sc.spawn(move || {
                    let a = page_post(addr, "/api/motion", &body, seq, aborter);
                    (a, ms())
                }));
            }
            // DRAG_ORDER=overlap: the heaviest box (its own long-search slot) is asked beside
            // the motion, right after the headline, instead of last.
            let overlap = std::env::var("DRAG_ORDER").is_ok_and(|o| o == "overlap");
            heaviest = overlap.then(|| {
                sc.spawn(move || {
                    let a = page_post(
                        addr,
                        "/api/max-weight",
                        &format!(r#"{{"task":{task},"z":0}}"#),
                        seq,
                        aborter,
                    );
                    (a, ms())
                })
            });
            let asks: &[(&str, &str, usize)] = &[
                ("/api/capable", r#""all":false,"per_joint":false"#, 0),
                ("/api/percentile", r#""per_joint":true"#, 1),
                ("/api/max-weight", r#""z":0"#, 2),
            ];
            let asks = if overlap { &asks[..2] } else { asks };
            for &(path, tail, slot) in asks {
                let a = page_post(
                    addr,
                    path,
                    &format!(r#"{{"task":{task},{tail}}}"#),
                    seq,
                    aborter,
                );
                if !matches!(a, Answer::Ok(_)) {
                    note(&mut st, &a);
                    break 'stages;
                }
                *[&mut st.capable, &mut st.joints, &mut st.max_weight][slot] = Some(ms());
            }
        }
        if let Some(h) = heaviest {
            let (a, t) = h.join().expect("heaviest box");
            match a {
                Answer::Ok(_) => st.max_weight = Some(t),
                a => note(&mut st, &a),
            }
        }
        if let Some(m) = motion {
            let (a, t) = m.join().expect("motion");
            match a {
                Answer::Ok(_) => st.motion = Some(t),
                a => note(&mut st, &a),
            }
        }
        let (a, t) = niosh.join().expect("niosh");
        match a {
            Answer::Ok(_) => st.niosh = Some(t),
            a => note(&mut st, &a),
        }
    });
    (st, has_motion)
}

/// The load average of the last minute, from /proc/loadavg.
fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "?".into())
}

/// When a position's stage answered (ms), from its stages and whether it had a motion.
type StageTime = dyn Fn(&(Stages, bool)) -> Option<f64>;

/// One user dragging the box (see the module doc).
fn drag(addr: SocketAddr, positions: usize, dwell_ms: usize, stop_every: usize) {
    let (positions, dwell_ms) = (positions.clamp(1, 400), dwell_ms.clamp(1, 60_000) as u64);
    const PAUSE_MS: u64 = 50; // the page's pause after a change (DEBOUNCE_MS)
    let load_before = load_average();
    let mut rows: Vec<(Stages, bool)> = Vec::new();
    let mut stops: Vec<bool> = Vec::new();
    // DRAG_HELD=1: the box is held down between stops; DRAG_TYPED=1: each position is typed
    // (see the module doc).
    let hold = std::env::var("DRAG_HELD").is_ok_and(|v| v == "1");
    let typed = std::env::var("DRAG_TYPED").is_ok_and(|v| v == "1");
    // Typed: the provisional answer's time from the change, and the certified headline's.
    let mut from_change: Vec<(Option<f64>, Option<f64>)> = Vec::new();
    let started = Instant::now();
    for k in 0..positions {
        let moved = Instant::now();
        let task = page_task(1.088 - 0.005 * k as f64);
        // Typed: the direct search at once, beside the pause; the certified search after the
        // pause, once it has answered (as the page asks).
        let provisional = typed.then(|| {
            let task = task.clone();
            std::thread::spawn(move || {
                let aborter = Aborter::default();
                page_stages(addr, &task, 2 * k + 1, &aborter, moved, true)
                    .0
                    .headline
            })
        });
        std::thread::sleep(Duration::from_millis(PAUSE_MS));
        let provisional = provisional.map(|h| h.join().expect("the direct search"));
        let aborter = std::sync::Arc::new(Aborter::default());
        let stop = stop_every > 0 && (k + 1) % stop_every == 0;
        let held = hold && !stop;
        if hold && stop {
            // The box rests here, held, until its provisional answer has come; then it is let
            // go (the page waits for that direct search, then asks the certified one).
            let _ = page_stages(addr, &task, 2 * k + 1, &aborter, Instant::now(), true);
        }
        let t0 = Instant::now();
        let (tx, rx) = std::sync::mpsc::channel();
        let worker = {
            let aborter = aborter.clone();
            std::thread::spawn(move || {
                let r = page_stages(addr, &task, 2 * k + 2, &aborter, t0, held);
                let _ = tx.send(());
                r
            })
        };
        let left = Duration::from_millis(dwell_ms).saturating_sub(moved.elapsed());
        if !stop && rx.recv_timeout(left).is_err() {
            aborter.abort();
        }
        let row = worker.join().expect("position");
        if typed {
            let waited = t0.duration_since(moved).as_secs_f64() * 1e3;
            from_change.push((provisional.flatten(), row.0.headline.map(|h| h + waited)));
        }
        stops.push(stop);
        // The next move comes DWELL_MS after this one, or at once if the update took longer.
        std::thread::sleep(Duration::from_millis(dwell_ms).saturating_sub(moved.elapsed()));
        rows.push(row);
    }
    let wall = started.elapsed().as_secs_f64();
    let load_after = load_average();
    let pick_where = |f: &StageTime, at_stop: Option<bool>| {
        let mut v: Vec<f64> = rows
            .iter()
            .zip(&stops)
            .filter(|(_, s)| at_stop.is_none_or(|a| a == **s))
            .filter_map(|(r, _)| f(r))
            .collect();
        v.sort_by(f64::total_cmp);
        v
    };
    let pick = |f: &StageTime| pick_where(f, None);
    println!(
        "one user dragging: {positions} positions 5 mm apart (each new: no cache), a move every {dwell_ms} ms, the page's {PAUSE_MS} ms pause not counted; loopback {addr}; wall {wall:.1} s; load average (1 min) {load_before} before, {load_after} after"
    );
    if typed {
        println!("each position typed: the direct search asked at once, the certified headline after the {PAUSE_MS} ms pause once it answered; from the change (the pause included):");
        for (name, i) in [("provisional answer", 0), ("certified headline", 1)] {
            let mut v: Vec<f64> = from_change
                .iter()
                .filter_map(|r| if i == 0 { r.0 } else { r.1 })
                .collect();
            v.sort_by(f64::total_cmp);
            print_row(name, &v);
        }
    }
    let full_n = rows.iter().filter(|r| r.0.full(r.1).is_some()).count();
    let errors: Vec<&String> = rows.iter().filter_map(|r| r.0.error.as_ref()).collect();
    println!(
        "full update reached {full_n} of {positions}; superseded (409) {}; errors {}{}",
        rows.iter().filter(|r| r.0.superseded).count(),
        errors.len(),
        errors
            .first()
            .map(|e| format!(" (first: {e})"))
            .unwrap_or_default()
    );
    let stages: [(&str, &StageTime); 10] = [
        ("headline (percentile)", &|r| r.0.headline),
        ("its search (time_s)", &|r| r.0.headline_search),
        ("headline − its search", &|r| {
            Some(r.0.headline? - r.0.headline_search?)
        }),
        ("full update", &|r| r.0.full(r.1)),
        ("niosh", &|r| r.0.niosh),
        ("motion", &|r| r.0.motion),
        ("capable shares", &|r| r.0.capable),
        ("each joint's own z", &|r| r.0.joints),
        ("heaviest box", &|r| r.0.max_weight),
        ("cut short at", &|r| {
            if r.0.full(r.1).is_some() {
                None
            } else {
                Some(r.0.headline.map_or(0.0, |_| 1.0))
            }
        }),
    ];
    for (name, f) in &stages[..9] {
        let v = pick(f);
        print_row(name, &v);
    }
    if stop_every > 0 {
        println!("after a stop (every {stop_every}th position, held until its full update):");
        for (name, f) in [&stages[0], &stages[3]] {
            let v = pick_where(f, Some(true));
            print_row(name, &v);
        }
    }
    let cut = pick(stages[9].1);
    println!(
        "cut short by the next move: {} (before the headline: {})",
        cut.len(),
        cut.iter().filter(|&&c| c == 0.0).count()
    );
}

fn main() {
    let page_mode = std::env::args().nth(1).as_deref() == Some("page");
    let drag_mode = std::env::args().nth(1).as_deref() == Some("drag");
    let arg = |i: usize, d: usize| {
        std::env::args()
            .nth(i)
            .and_then(|a| a.parse().ok())
            .unwrap_or(d)
    };
    let (clients, requests, distinct) = (
        arg(1, 8).clamp(1, 64),
        arg(2, 200).clamp(1, 1000),
        arg(3, 16).clamp(1, 16),
    );
    if drag_mode {
        if let Some(a) = std::env::args().nth(4).filter(|a| a != "-") {
            let addr: SocketAddr = a.parse().expect("ADDR: 127.0.0.1:PORT");
            drag(addr, arg(2, 60), arg(3, 1000), arg(5, 0));
            return;
        }
    }
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("runtime");
    let listener = runtime
        .block_on(tokio::net::TcpListener::bind("127.0.0.1:0"))
        .expect("bind 127.0.0.1:0");
    let addr = listener.local_addr().expect("address");
    let config = dynlift::serve::ServeConfig::default();
    let slots = config.max_concurrent_solves;
    runtime.spawn(dynlift::serve::serve(listener, config));
    if drag_mode {
        drag(addr, arg(2, 60), arg(3, 1000), arg(5, 0));
        runtime.shutdown_timeout(Duration::from_secs(1));
        return;
    }
    if page_mode {
        let sequential = std::env::args().nth(3).as_deref() == Some("sequential");
        page(addr, arg(2, 16).clamp(1, 40), sequential);
        if let Some(mb) = peak_rss_mb() {
            println!("peak memory (VmHWM, server and client in one process): {mb:.0} MB");
        }
        runtime.shutdown_timeout(Duration::from_secs(1));
        return;
    }

    let started = Instant::now();
    let handles: Vec<_> = (0..clients)
        .map(|c| {
            std::thread::spawn(move || {
                let mut rows = Vec::new(); // (latency ms, cache, retries, status)
                for r in 0..requests {
                    let body = task_body(c, r % distinct);
                    let t0 = Instant::now();
                    let mut retries = 0;
                    let (status, cache) = loop {
                        match post(addr, "/api/percentile", &body) {
                            Ok((503, _)) if retries < 600 => {
                                retries += 1;
                                std::thread::sleep(Duration::from_millis(200));
                            }
                            Ok(x) => break x,
                            Err(_) => break (0, String::new()),
                        }
                    };
                    rows.push((t0.elapsed().as_secs_f64() * 1e3, cache, retries, status));
                }
                rows
            })
        })
        .collect();
    let rows: Vec<_> = handles
        .into_iter()
        .flat_map(|h| h.join().expect("client"))
        .collect();
    let wall = started.elapsed().as_secs_f64();

    let ok: Vec<_> = rows.iter().filter(|r| r.3 == 200).collect();
    let errors = rows.len() - ok.len();
    let retries: usize = rows.iter().map(|r| r.2).sum();
    let lat = |cache: &str| {
        let mut v: Vec<f64> = ok.iter().filter(|r| r.1 == cache).map(|r| r.0).collect();
        v.sort_by(f64::total_cmp);
        v
    };
    let (miss, hit) = (lat("miss"), lat("hit"));
    let mut all: Vec<f64> = ok.iter().map(|r| r.0).collect();
    all.sort_by(f64::total_cmp);
    println!(
        "{clients} clients × {requests} percentile requests ({distinct} distinct tasks each), {slots} solve slots, loopback {addr}"
    );
    println!(
        "answered {} of {}, errors {errors}, 503 retries {retries}, wall {wall:.1} s",
        ok.len(),
        rows.len()
    );
    for (name, v) in [("all", &all), ("cache miss", &miss), ("cache hit", &hit)] {
        println!(
            "{name:>10}: n = {:>4}, p50 {:>8.1} ms, p99 {:>8.1} ms, max {:>8.1} ms",
            v.len(),
            quantile(v, 0.5),
            quantile(v, 0.99),
            v.last().copied().unwrap_or(f64::NAN)
        );
    }
    if let Some(mb) = peak_rss_mb() {
        println!("peak memory (VmHWM, server and clients in one process): {mb:.0} MB");
    }
    runtime.shutdown_timeout(Duration::from_secs(1));
}
