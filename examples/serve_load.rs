//! A bounded load test of `dynlift serve` on loopback: starts the web app in-process on
//! 127.0.0.1 (any free port), runs CLIENTS threads × REQUESTS percentile requests each, and
//! prints p50/p99 latency of answered requests (cache misses and hits apart), 503 retries,
//! errors and peak memory. It stops by itself.
//!
//!     cargo run --release --example serve_load -- [CLIENTS=8] [REQUESTS=200] [DISTINCT=16]
//!     cargo run --release --example serve_load -- page [CHANGES=16, at most 40] [sequential]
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

fn main() {
    let page_mode = std::env::args().nth(1).as_deref() == Some("page");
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
