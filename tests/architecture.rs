//! The rooms of docs/ARCHITECTURE.md, checked on the source: every `crate::ROOM` (or, in the
//! binary, `dynlift::ROOM`) path of a file under `src/` names a room that its own room may use;
//! `report` and `files` never construct a `Model`; no `json!` in the CLI; no `fs::write` or
//! `File::create` outside the one atomic writer; no `process::exit` (every exit code is decided
//! in `cli::run`). The table below is the one of docs/ARCHITECTURE.md; a test checks the two
//! agree.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Room → the rooms it may use (besides itself and the crate root's `Error`, `Result`, `Real`,
/// `GRAVITY_M_S2`). A room is a module path; a file belongs to the longest room that is a
/// prefix of its module path, and so does a path it names.
const ROOMS: &[(&str, &[&str])] = &[
    ("error", &[]),
    ("model", &[]),
    ("motion", &[]),
    ("solver", &[]),
    ("strength", &["model"]),
    ("dynamics", &["model"]),
    ("niosh", &[]),
    ("niosh::task", &["niosh", "lifting"]),
    ("posture", &["model", "dynamics", "solver"]),
    (
        "lifting",
        &[
            "model", "dynamics", "strength", "motion", "solver", "posture", "niosh",
        ],
    ),
    (
        "percentile",
        &[
            "model", "dynamics", "strength", "motion", "solver", "lifting",
        ],
    ),
    (
        "capture",
        &[
            "model", "dynamics", "strength", "motion", "posture", "lifting",
        ],
    ),
    (
        "files",
        &[
            "model",
            "dynamics",
            "strength",
            "motion",
            "lifting",
            "percentile",
        ],
    ),
    (
        "report",
        &[
            "model",
            "dynamics",
            "strength",
            "motion",
            "lifting",
            "percentile",
            "posture",
            "capture",
            "niosh",
            "niosh::task",
            "files",
        ],
    ),
    (
        "api",
        &[
            "model",
            "dynamics",
            "strength",
            "motion",
            "solver",
            "lifting",
            "percentile",
            "posture",
            "capture",
            "niosh",
            "niosh::task",
            "files",
            "report",
        ],
    ),
    (
        "serve",
        &[
            "api",
            "model",
            "dynamics",
            "strength",
            "motion",
            "solver",
            "lifting",
            "percentile",
            "posture",
            "capture",
            "niosh",
            "niosh::task",
            "files",
            "report",
        ],
    ),
    // The binary: the library's public API (the compiler keeps it to what is public).
    (
        "cli",
        &[
            "api",
            "model",
            "dynamics",
            "strength",
            "motion",
            "solver",
            "lifting",
            "percentile",
            "posture",
            "capture",
            "niosh",
            "niosh::task",
            "files",
            "report",
            "serve",
        ],
    ),
];

/// Uses that break the table today, each with who removes it. A listed use that is no longer
/// in the source fails the test too, so the list only shrinks.
const KNOWN_EXCEPTIONS: &[(&str, &str)] = &[];

/// The one file that may write files directly: the atomic writer.
const ATOMIC_WRITER: &str = "src/files/atomic.rs";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// Every `.rs` file under `src/`, relative to the crate root (`src/lifting/task.rs`).
fn sources() -> Vec<(String, String)> {
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    files
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            let rel = p
                .strip_prefix(root())
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            (rel, text)
        })
        .collect()
}

/// The source with comments (line, block and doc) and the contents of string and char
/// literals blanked out, so that a path in prose or in a message is not an import.
fn code_only(src: &str) -> String {
    let b = src.as_bytes();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if c == b'/' && b.get(i + 1) == Some(&b'*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
                    depth += 1;
                    i += 2;
                } else if b[i] == b'*' && b.get(i + 1) == Some(&b'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    if b[i] == b'\n' {
                        out.push('\n');
                    }
                    i += 1;
                }
            }
        } else if c == b'r'
            && (b.get(i + 1) == Some(&b'"') || b.get(i + 1) == Some(&b'#'))
            && !prev_is_ident(b, i)
        {
            // Raw string r"…" or r#"…"#.
            let mut j = i + 1;
            let mut hashes = 0;
            while b.get(j) == Some(&b'#') {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&b'"') {
                out.push(c as char);
                i += 1;
                continue;
            }
            j += 1;
            loop {
                if j >= b.len() {
                    break;
                }
                if b[j] == b'"' && (0..hashes).all(|k| b.get(j + 1 + k) == Some(&b'#')) {
                    j += 1 + hashes;
                    break;
                }
                if b[j] == b'\n' {
                    out.push('\n');
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                if b[i] == b'\\' {
                    i += 1;
                }
                if i < b.len() && b[i] == b'\n' {
                    out.push('\n');
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if c == b'\'' && is_char_literal(b, i) {
            // 'x', '\n', '\''; not a lifetime.
            let mut j = i + 1;
            if b.get(j) == Some(&b'\\') {
                j += 2;
            } else {
                j += 1;
            }
            while j < b.len() && b[j] != b'\'' {
                j += 1;
            }
            out.push_str("' '");
            i = j + 1;
        } else {
            // Keep multi-byte characters whole.
            let ch = src[i..].chars().next().unwrap();
            out.push(ch);
            i += ch.len_utf8();
        }
    }
    out
}

fn prev_is_ident(b: &[u8], i: usize) -> bool {
    i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_')
}

fn is_char_literal(b: &[u8], i: usize) -> bool {
    match (b.get(i + 1), b.get(i + 2), b.get(i + 3)) {
        (Some(b'\\'), _, _) => true,
        (Some(_), Some(b'\''), _) => true,
        // A multi-byte character: 'é', '·'.
        (Some(c), _, _) if *c >= 0x80 => true,
        _ => false,
    }
}

/// The module path of a source file: `src/lifting/task.rs` → `lifting::task`,
/// `src/niosh/mod.rs` → `niosh`, `src/main.rs` and `src/cli/…` → `cli…`.
fn module_of(file: &str) -> String {
    let p = file.trim_start_matches("src/").trim_end_matches(".rs");
    let p = p.trim_end_matches("/mod");
    if p == "main" {
        return "cli".into();
    }
    p.replace('/', "::")
}

/// The room of a module path: the longest room that is a prefix of it (at a `::` boundary).
fn room_of(module: &str) -> Option<&'static str> {
    ROOMS
        .iter()
        .map(|(r, _)| *r)
        .filter(|r| module == *r || module.starts_with(&format!("{r}::")))
        .max_by_key(|r| r.len())
}

fn may_use(room: &str) -> &'static [&'static str] {
    ROOMS
        .iter()
        .find(|(r, _)| *r == room)
        .map_or(&[], |(_, u)| u)
}

/// The module paths a file names after `prefix` (`crate::` or `dynlift::`), with `use
/// prefix{a, b::c}` groups expanded one level: `lifting::task::Task` and the like.
fn named_paths(code: &str, prefix: &str) -> Vec<String> {
    let mut paths = Vec::new();
    let mut rest = code;
    while let Some(k) = rest.find(prefix) {
        let before_ok = k == 0 || {
            let p = rest.as_bytes()[k - 1];
            !(p.is_ascii_alphanumeric() || p == b'_')
        };
        let after = &rest[k + prefix.len()..];
        rest = after;
        if !before_ok {
            continue;
        }
        if let Some(group) = after.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            for item in group[..end].split(',') {
                let item = item.trim();
                if !item.is_empty() {
                    paths.push(path_prefix(item));
                }
            }
        } else {
            paths.push(path_prefix(after));
        }
    }
    paths
}

/// The `a::b::c` at the start of `s` (identifiers joined by `::`).
fn path_prefix(s: &str) -> String {
    let mut out = String::new();
    let mut rest = s;
    loop {
        let n = rest
            .find(|c: char| !(c.is_alphanumeric() || c == '_'))
            .unwrap_or(rest.len());
        if n == 0 {
            break;
        }
        if !out.is_empty() {
            out.push_str("::");
        }
        out.push_str(&rest[..n]);
        match rest[n..].strip_prefix("::") {
            Some(r) if r.starts_with(|c: char| c.is_alphanumeric() || c == '_') => rest = r,
            _ => break,
        }
    }
    out
}

/// The rooms a file uses that its room may not use: (file, its room, the room used, path).
/// `code` (comments and strings already removed) without its `#[cfg(test)]` items: a unit test
/// may check a room's code against another room's (strength's hand-derived derivatives against
/// `dynamics::dual`), which the library itself never depends on.
fn without_unit_tests(code: &str) -> String {
    const ATTR: &str = "#[cfg(test)]";
    let mut out = String::with_capacity(code.len());
    let mut rest = code;
    while let Some(at) = rest.find(ATTR) {
        out.push_str(&rest[..at]);
        let after = &rest[at + ATTR.len()..];
        let brace = after.find('{');
        let semi = after.find(';');
        let end = match (brace, semi) {
            (Some(b), Some(s)) if s < b => s + 1,
            (None, Some(s)) => s + 1,
            (Some(b), _) => {
                let mut depth = 0usize;
                let mut end = after.len();
                for (i, c) in after[b..].char_indices() {
                    match c {
                        '{' => depth += 1,
                        '}' => {
                            depth -= 1;
                            if depth == 0 {
                                end = b + i + 1;
                                break;
                            }
                        }
                        _ => {}
                    }
                }
                end
            }
            (None, None) => after.len(),
        };
        // Keep the line count, so that nothing after shifts.
        out.extend(after[..end].chars().filter(|&c| c == '\n'));
        rest = &after[end..];
    }
    out.push_str(rest);
    out
}

#[test]
fn unit_test_items_are_left_out_and_the_rest_is_kept() {
    let code = "use crate::model::X;\n#[cfg(test)]\nmod tests {\n use crate::dynamics::Y;\n fn f() { g(); }\n}\n#[cfg(test)] use crate::files::Z;\nfn h() {}\n";
    let kept = without_unit_tests(code);
    assert!(
        kept.contains("crate::model::X") && kept.contains("fn h()"),
        "{kept}"
    );
    assert!(
        !kept.contains("dynamics") && !kept.contains("files"),
        "{kept}"
    );
    assert_eq!(kept.lines().count(), code.lines().count());
}

fn violations() -> Vec<(String, String, String, String)> {
    let mut found = Vec::new();
    for (file, text) in sources() {
        let module = module_of(&file);
        let Some(room) = room_of(&module) else {
            continue; // lib.rs: the crate root
        };
        let code = without_unit_tests(&code_only(&text));
        let prefix = if room == "cli" {
            "dynlift::"
        } else {
            "crate::"
        };
        let mut seen = BTreeSet::new();
        for path in named_paths(&code, prefix) {
            let Some(target) = room_of(&path) else {
                continue; // a crate-root item: Error, Result, Real, GRAVITY_M_S2
            };
            let own_sub_room = target.starts_with(&format!("{room}::"));
            // `error` is the crate root's `Error`/`Result`, open to every room.
            if target == room
                || target == "error"
                || own_sub_room
                || may_use(room).contains(&target)
            {
                continue;
            }
            if seen.insert(target) {
                found.push((file.clone(), room.to_string(), target.to_string(), path));
            }
        }
    }
    found
}

#[test]
fn every_room_uses_only_the_rooms_its_row_allows() {
    let all = violations();
    let mut unexpected = Vec::new();
    for (file, room, target, path) in &all {
        if !KNOWN_EXCEPTIONS
            .iter()
            .any(|(f, t)| f == file && t == target)
        {
            unexpected.push(format!("{file} (room {room}) uses {target}: crate::{path}"));
        }
    }
    let stale: Vec<String> = KNOWN_EXCEPTIONS
        .iter()
        .filter(|(f, t)| {
            !all.iter()
                .any(|(file, _, target, _)| file == f && target == t)
        })
        .map(|(f, t)| format!("{f} → {t}"))
        .collect();
    assert!(
        unexpected.is_empty(),
        "uses that docs/ARCHITECTURE.md does not allow:\n  {}",
        unexpected.join("\n  ")
    );
    assert!(
        stale.is_empty(),
        "known exceptions that are gone (remove them from KNOWN_EXCEPTIONS): {}",
        stale.join(", ")
    );
}

#[test]
fn the_checker_sees_a_forbidden_use_and_ignores_prose() {
    let code = code_only(
        "//! See crate::files for the format.\nuse crate::{files::atomic, Error};\nfn f() { let s = \"crate::cli\"; crate::solver::solve(); }\n",
    );
    let paths = named_paths(&code, "crate::");
    assert_eq!(paths, vec!["files::atomic", "Error", "solver::solve"]);
    assert_eq!(room_of("niosh::task::task_niosh"), Some("niosh::task"));
    assert_eq!(room_of("niosh::WorkDuration"), Some("niosh"));
    assert_eq!(room_of("Error"), None);
    assert_eq!(module_of("src/niosh/mod.rs"), "niosh");
    assert!(!may_use("model").contains(&"files"));
}

#[test]
fn model_dynamics_strength_and_motion_never_use_files_the_cli_or_the_solver() {
    for room in ["model", "dynamics", "strength", "motion"] {
        for never in ["files", "cli", "solver", "api", "serve", "report"] {
            assert!(!may_use(room).contains(&never), "{room} may use {never}");
        }
    }
}

#[test]
fn report_and_files_never_construct_a_model() {
    let mut found = Vec::new();
    for (file, text) in sources() {
        if !(file.starts_with("src/report/") || file.starts_with("src/files/")) {
            continue;
        }
        let code = code_only(&text);
        for pattern in ["Model::new(", "Model::from_", "anthropometry::build("] {
            if code.contains(pattern) {
                found.push(format!("{file}: {pattern}"));
            }
        }
    }
    assert!(
        found.is_empty(),
        "a Model built in report or files: {found:?}"
    );
}

#[test]
fn the_cli_has_no_json_macro() {
    let found: Vec<String> = sources()
        .into_iter()
        .filter(|(f, _)| f.starts_with("src/cli/") || f == "src/main.rs")
        .filter(|(_, t)| code_only(t).contains("json!"))
        .map(|(f, _)| f)
        .collect();
    assert!(
        found.is_empty(),
        "json! in the CLI (its --json is an api type, serialised): {found:?}"
    );
}

#[test]
fn only_the_atomic_writer_writes_files() {
    let mut found = Vec::new();
    for (file, text) in sources() {
        if file == ATOMIC_WRITER {
            continue;
        }
        let code = code_only(&text);
        for pattern in ["fs::write(", "File::create(", "fs::rename("] {
            if code.contains(pattern) {
                found.push(format!("{file}: {pattern}"));
            }
        }
    }
    assert!(
        found.is_empty(),
        "files written outside {ATOMIC_WRITER}: {found:?}"
    );
}

#[test]
fn the_cli_prints_standard_output_only_through_outln() {
    // `println!` panics on a closed pipe (`dynlift … | head -1`); `outln!`/`out!` return the
    // error that `cli::run` turns into exit code 0.
    let mut found = Vec::new();
    for (file, text) in sources() {
        if !(file.starts_with("src/cli/") || file == "src/main.rs") {
            continue;
        }
        let code = code_only(&text);
        for pattern in ["println!", "print!(", "std::io::stdout()"] {
            for (k, _) in code.match_indices(pattern) {
                let before = code[..k].chars().last().unwrap_or(' ');
                let allowed = file == "src/cli/output.rs" && pattern == "std::io::stdout()";
                if !(before.is_alphanumeric() || before == '_' || allowed) {
                    found.push(format!("{file}: {pattern}"));
                }
            }
        }
    }
    assert!(
        found.is_empty(),
        "standard output written around outln!: {found:?}"
    );
}

#[test]
fn every_exit_code_is_decided_in_cli_run() {
    let found: Vec<String> = sources()
        .into_iter()
        .filter(|(_, t)| code_only(t).contains("process::exit"))
        .map(|(f, _)| f)
        .collect();
    assert!(
        found.is_empty(),
        "process::exit outside cli::run: {found:?}"
    );
    let main = std::fs::read_to_string(root().join("src/main.rs")).unwrap();
    assert!(
        code_only(&main).contains("fn main() -> std::process::ExitCode {\n    cli::run()\n}"),
        "main returns cli::run()'s ExitCode"
    );
}

#[test]
fn the_architecture_document_lists_every_room_of_the_table() {
    let doc = std::fs::read_to_string(root().join("docs/ARCHITECTURE.md")).unwrap();
    for (room, uses) in ROOMS {
        let row = doc
            .lines()
            .find(|l| l.starts_with(&format!("| `{room}` |")))
            .unwrap_or_else(|| panic!("docs/ARCHITECTURE.md has no row for `{room}`"));
        let cell = row.rsplit('|').nth(1).unwrap_or("");
        let listed: BTreeSet<&str> = cell
            .split(',')
            .map(|s| s.trim().trim_matches('`'))
            .filter(|s| !s.is_empty() && *s != "—")
            .collect();
        let want: BTreeSet<&str> = uses.iter().copied().collect();
        assert_eq!(listed, want, "the row of `{room}` in docs/ARCHITECTURE.md");
    }
    // Every top-level module of lib.rs has a row.
    let lib = std::fs::read_to_string(root().join("src/lib.rs")).unwrap();
    for line in lib.lines() {
        if let Some(m) = line.strip_prefix("pub mod ") {
            let m = m.trim_end_matches(';');
            assert!(
                ROOMS.iter().any(|(r, _)| *r == m),
                "the module `{m}` of src/lib.rs has no room in the table"
            );
        }
    }
}
