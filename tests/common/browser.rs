//! Headless Chromium (Debian's `chromium`) for the browser tests: run it on a URL, read the
//! dumped DOM, check its log and a screenshot.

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

/// Run headless Chromium on `url` with `extra` flags and its own profile directory `profile`
/// (removed afterwards), killed after `timeout_s`; returns (stdout, stderr). A failed run
/// fails the test with Chromium's log.
pub fn run_chromium(url: &str, extra: &[&str], profile: &Path, timeout_s: u32) -> (String, String) {
    let out = Command::new("timeout")
        .arg(timeout_s.to_string())
        .arg(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--enable-logging=stderr",
            "--v=0",
        ])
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
