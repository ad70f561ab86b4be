//! Headless Chromium (Debian's `chromium`) for the browser tests: run it on a URL, read the
//! dumped DOM, check its log and a screenshot; or drive it with real input events through the
//! DevTools protocol ([`Cdp`]).

use std::path::{Path, PathBuf};
use std::process::Command;

/// The Chromium binary: `DYNLIFT_CHROMIUM`, else /usr/bin/chromium (a clear failure if absent).
pub fn chromium() -> PathBuf {
    let p = std::env::var_os("DYNLIFT_CHROMIUM")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/bin/chromium"));
    assert!(
        p.exists(),
        "{} not found: install it (apt-get install -y chromium) or set DYNLIFT_CHROMIUM",
        p.display()
    );
    p
}

/// The flags of every headless run: no sandbox, GPU, first-run page or background traffic.
const HEADLESS: [&str; 7] = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
];

/// Run headless Chromium on `url` with `extra` flags and its own profile directory `profile`
/// (removed afterwards), killed after `timeout_s`; returns (stdout, stderr). A failed run
/// fails the test with Chromium's log.
pub fn run_chromium(url: &str, extra: &[&str], profile: &Path, timeout_s: u32) -> (String, String) {
    let out = Command::new("timeout")
        .arg(timeout_s.to_string())
        .arg(chromium())
        .args(HEADLESS)
        .args(["--enable-logging=stderr", "--v=0"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .output()
        .expect("run chromium");
    let _ = std::fs::remove_dir_all(profile);
    assert!(
        out.status.success(),
        "chromium failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// HTML entities of an attribute value or text, undone.
pub fn unescape(s: &str) -> String {
    s.replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&")
}

/// The opening tag of the element with `id` in a DOM dump.
pub fn tag<'a>(dom: &'a str, id: &str) -> Option<&'a str> {
    let start = dom.find(&format!("id=\"{id}\""))?;
    let open = dom[..start].rfind('<')?;
    let end = start + dom[start..].find('>')?;
    Some(&dom[open..end])
}

/// Attribute `name` of the element with `id` (unescaped).
pub fn attr(dom: &str, id: &str, name: &str) -> Option<String> {
    let t = tag(dom, id)?;
    let key = format!(" {name}=\"");
    let i = t.find(&key)? + key.len();
    let rest = &t[i..];
    Some(unescape(&rest[..rest.find('"')?]))
}

/// No uncaught exception and no console error in Chromium's log.
pub fn assert_no_console_errors(log: &str) {
    for line in log.lines() {
        let console = line.contains("CONSOLE");
        assert!(
            !(line.contains("Uncaught")
                || console && (line.contains("ERROR") || line.contains("Error"))),
            "console error: {line}"
        );
    }
}

/// A screenshot is drawn: decoded at `size` px, more than 2 % and less than 90 % of its
/// pixels ink (a channel below 200), and more than `min_coloured` of them coloured (channels
/// more than 60 apart).
pub fn assert_screenshot_drawn(png: &Path, log: &str, size: (u32, u32), min_coloured: f64) {
    let img = image::open(png)
        .unwrap_or_else(|e| panic!("{e}: {log}"))
        .to_rgb8();
    assert_eq!(img.dimensions(), size);
    let total = (img.width() * img.height()) as f64;
    let ink = img
        .pixels()
        .filter(|p| p.0.iter().any(|c| *c < 200))
        .count() as f64;
    let coloured = img
        .pixels()
        .filter(|p| {
            let (mx, mn) = (*p.0.iter().max().unwrap(), *p.0.iter().min().unwrap());
            mx - mn > 60
        })
        .count() as f64;
    assert!(
        ink / total > 0.02,
        "screenshot nearly blank: {:.3} % ink",
        100.0 * ink / total
    );
    assert!(ink / total < 0.9, "screenshot nearly all ink");
    assert!(
        coloured / total > min_coloured,
        "no colour in the screenshot: {:.3} %",
        100.0 * coloured / total
    );
}

/// Headless Chromium driven through the Chrome DevTools Protocol over a pipe
/// (`--remote-debugging-pipe`: Chromium reads commands on its fd 3 and writes answers and
/// events on its fd 4, each message JSON ended by a NUL byte). `sh` maps the child's stdin and
/// stdout pipes to fds 3 and 4, so std alone is enough. Input goes through `Input.*`: real
/// mouse and keyboard events, hit-tested by the browser like a user's. Every wait has a
/// timeout and the browser runs under `timeout`, so a test using it stops by itself.
pub struct Cdp {
    child: std::process::Child,
    to: std::process::ChildStdin,
    from: std::sync::mpsc::Receiver<serde_json::Value>,
    next_id: u64,
    session: Option<String>,
    /// Every event received so far (`method`, `params`).
    pub events: Vec<serde_json::Value>,
    profile: PathBuf,
}

/// How long one protocol call may take before the test fails.
const CDP_CALL_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(60);

impl Cdp {
    /// Start headless Chromium with its own profile directory `profile` (removed on drop),
    /// killed after `timeout_s` whatever happens; its log goes to `profile`.log.
    pub fn launch(profile: &Path, timeout_s: u32) -> Cdp {
        use std::io::Read;
        use std::process::Stdio;
        let _ = std::fs::remove_dir_all(profile);
        std::fs::create_dir_all(profile).expect("profile directory");
        let log = std::fs::File::create(profile.with_extension("log")).expect("chromium log");
        let mut child = Command::new("sh")
            .arg("-c")
            // fd 3 ← our stdin pipe (commands), fd 4 → our stdout pipe (answers); Chromium's own
            // stdout goes to the log.
            .arg("exec 3<&0 4>&1 0</dev/null 1>&2; exec timeout \"$0\" \"$@\"")
            .arg(timeout_s.to_string())
            .arg(chromium())
            .args(HEADLESS)
            .args(["--remote-debugging-pipe", "--window-size=1400,1200"])
            .arg(format!("--user-data-dir={}", profile.display()))
            .arg("about:blank")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::from(log))
            .spawn()
            .expect("start chromium");
        let to = child.stdin.take().unwrap();
        let mut out = child.stdout.take().unwrap();
        let (tx, from) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let mut buf = Vec::new();
            let mut chunk = [0u8; 65536];
            while let Ok(n) = out.read(&mut chunk) {
                if n == 0 {
                    break;
                }
                buf.extend_from_slice(&chunk[..n]);
                while let Some(end) = buf.iter().position(|b| *b == 0) {
                    let msg: Vec<u8> = buf.drain(..=end).collect();
                    match serde_json::from_slice(&msg[..end]) {
                        Ok(v) => {
                            if tx.send(v).is_err() {
                                return;
                            }
                        }
                        Err(e) => panic!("CDP message is not JSON: {e}"),
                    }
                }
            }
        });
        Cdp {
            child,
            to,
            from,
            next_id: 0,
            session: None,
            events: Vec::new(),
            profile: profile.to_path_buf(),
        }
    }

    /// Chromium's log so far.
    pub fn log(&self) -> String {
        std::fs::read_to_string(self.profile.with_extension("log")).unwrap_or_default()
    }

    /// Call `method` with `params` (on the page, once [`Cdp::open`] has attached to one) and
    /// return its result; an error answer, a closed pipe or no answer within a minute fails
    /// the test.
    pub fn call(&mut self, method: &str, params: serde_json::Value) -> serde_json::Value {
        use std::io::Write;
        self.next_id += 1;
        let id = self.next_id;
        let mut msg = serde_json::json!({ "id": id, "method": method, "params": params });
        if let Some(s) = &self.session {
            msg["sessionId"] = serde_json::Value::String(s.clone());
        }
        let mut bytes = serde_json::to_vec(&msg).unwrap();
        bytes.push(0);
        self.to
            .write_all(&bytes)
            .and_then(|_| self.to.flush())
            .unwrap_or_else(|e| panic!("CDP {method}: {e}\n{}", self.log()));
        let deadline = std::time::Instant::now() + CDP_CALL_TIMEOUT;
        loop {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            let m = self
                .from
                .recv_timeout(left)
                .unwrap_or_else(|e| panic!("CDP {method}: no answer ({e})\n{}", self.log()));
            if m["id"].as_u64() == Some(id) {
                if let Some(e) = m.get("error") {
                    panic!("CDP {method}: {e}");
                }
                return m["result"].clone();
            }
            if m.get("method").is_some() {
                self.events.push(m);
            }
        }
    }

    /// Open a page of `width` × `height` CSS pixels, attach to it and load `url` (console,
    /// exceptions and the log reported as events).
    pub fn open(&mut self, url: &str, width: u32, height: u32) {
        let target = self.call(
            "Target.createTarget",
            serde_json::json!({ "url": "about:blank" }),
        );
        let attached = self.call(
            "Target.attachToTarget",
            serde_json::json!({ "targetId": target["targetId"], "flatten": true }),
        );
        self.session = Some(attached["sessionId"].as_str().unwrap().to_string());
        for domain in ["Runtime.enable", "Page.enable", "Log.enable"] {
            self.call(domain, serde_json::json!({}));
        }
        self.call(
            "Emulation.setDeviceMetricsOverride",
            serde_json::json!({
                "width": width, "height": height, "deviceScaleFactor": 1, "mobile": false
            }),
        );
        self.call("Page.navigate", serde_json::json!({ "url": url }));
    }

    /// The value of the JavaScript expression `expr` in the page (an exception fails the test).
    pub fn eval(&mut self, expr: &str) -> serde_json::Value {
        let r = self.call(
            "Runtime.evaluate",
            serde_json::json!({ "expression": expr, "returnByValue": true }),
        );
        if let Some(e) = r.get("exceptionDetails") {
            panic!("{expr}: {e}");
        }
        r["result"]["value"].clone()
    }

    /// Evaluate `expr` every 50 ms until it is truthy (not false, null, 0 or ""); fails the
    /// test after `timeout_s` with `what`.
    pub fn wait_for(&mut self, expr: &str, timeout_s: f64, what: &str) -> serde_json::Value {
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs_f64(timeout_s);
        loop {
            let v = self.eval(expr);
            let truthy = match &v {
                serde_json::Value::Null => false,
                serde_json::Value::Bool(b) => *b,
                serde_json::Value::Number(n) => n.as_f64() != Some(0.0),
                serde_json::Value::String(s) => !s.is_empty(),
                _ => true,
            };
            if truthy {
                return v;
            }
            assert!(
                std::time::Instant::now() < deadline,
                "{what}: not within {timeout_s} s"
            );
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
    }

    /// One mouse event of `kind` (`mousePressed`, `mouseMoved`, `mouseReleased`) at CSS pixel
    /// (`x`, `y`), the left button held for a press, a move while pressed, and a release.
    pub fn mouse(&mut self, kind: &str, x: f64, y: f64, held: bool) {
        let mut p = serde_json::json!({ "type": kind, "x": x, "y": y });
        if held || kind != "mouseMoved" {
            p["button"] = "left".into();
            p["buttons"] = 1.into();
        }
        if kind != "mouseMoved" {
            p["clickCount"] = 1.into();
        }
        self.call("Input.dispatchMouseEvent", p);
    }

    /// Drag with the mouse from (`x`, `y`) by (`dx`, `dy`) CSS pixels in `steps` moves.
    pub fn drag(&mut self, x: f64, y: f64, dx: f64, dy: f64, steps: usize) {
        self.mouse("mouseMoved", x, y, false);
        self.mouse("mousePressed", x, y, true);
        for k in 1..=steps {
            let f = k as f64 / steps as f64;
            self.mouse("mouseMoved", x + dx * f, y + dy * f, true);
        }
        self.mouse("mouseReleased", x + dx, y + dy, true);
    }

    /// Type `text` into the input with `id` as a user does: focus it, clear it, insert the text
    /// (the browser fires the input event).
    pub fn type_into(&mut self, id: &str, text: &str) {
        self.eval(&format!(
            "(() => {{ const e = document.getElementById({id:?}); e.focus(); e.value = ''; \
             return true; }})()"
        ));
        self.call("Input.insertText", serde_json::json!({ "text": text }));
    }

    /// A PNG screenshot of the page.
    pub fn screenshot(&mut self) -> Vec<u8> {
        let r = self.call(
            "Page.captureScreenshot",
            serde_json::json!({ "format": "png" }),
        );
        base64_decode(r["data"].as_str().expect("screenshot data"))
    }

    /// Console errors, uncaught exceptions and error log entries so far, except the network
    /// log's lines for the answers the page expects and handles: 409 (superseded by newer
    /// inputs) and 503 (every solve slot busy: retried).
    pub fn console_errors(&self) -> Vec<String> {
        let mut out = Vec::new();
        for e in &self.events {
            let p = &e["params"];
            match e["method"].as_str().unwrap_or("") {
                "Runtime.exceptionThrown" => {
                    out.push(format!("exception: {}", p["exceptionDetails"]))
                }
                "Runtime.consoleAPICalled"
                    if matches!(p["type"].as_str(), Some("error" | "assert")) =>
                {
                    out.push(format!("console.{}: {}", p["type"], p["args"]))
                }
                "Log.entryAdded" if p["entry"]["level"] == "error" => {
                    let text = p["entry"]["text"].as_str().unwrap_or("");
                    let handled = p["entry"]["source"] == "network"
                        && (text.contains("status of 409") || text.contains("status of 503"));
                    if !handled {
                        out.push(format!("log: {}", p["entry"]));
                    }
                }
                _ => {}
            }
        }
        out
    }
}

impl Drop for Cdp {
    fn drop(&mut self) {
        self.session = None;
        // Ask politely, then make sure.
        let _ = std::io::Write::write_all(
            &mut self.to,
            b"{\"id\":999999,\"method\":\"Browser.close\",\"params\":{}}\0",
        );
        for _ in 0..50 {
            if matches!(self.child.try_wait(), Ok(Some(_))) {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.profile);
    }
}

/// Standard base64 (with or without padding) to bytes; a bad character fails the test.
pub fn base64_decode(s: &str) -> Vec<u8> {
    let value = |c: u8| -> u32 {
        match c {
            b'A'..=b'Z' => (c - b'A') as u32,
            b'a'..=b'z' => (c - b'a') as u32 + 26,
            b'0'..=b'9' => (c - b'0') as u32 + 52,
            b'+' => 62,
            b'/' => 63,
            _ => panic!("not base64: {:?}", c as char),
        }
    };
    let clean: Vec<u8> = s
        .bytes()
        .filter(|c| !c.is_ascii_whitespace() && *c != b'=')
        .collect();
    let mut out = Vec::with_capacity(clean.len() * 3 / 4);
    for chunk in clean.chunks(4) {
        let mut n = 0u32;
        for (i, c) in chunk.iter().enumerate() {
            n |= value(*c) << (18 - 6 * i);
        }
        let bytes = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&bytes[..chunk.len().saturating_sub(1)]);
    }
    out
}
