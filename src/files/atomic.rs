//! The one way dynlift writes a file, and the one way it makes a path from user text.
//!
//! [`write_atomic`] writes a temporary file beside the target (`.dynlift.tmp-PID-N`, at most
//! 44 bytes whatever the target's name, so a target name the file system allows always leaves
//! room for it), flushes it to the disk, and renames it into place: a reader, a killed run or a
//! full disk never sees a half-written file under its final name, and on any error the
//! temporary is removed.
//!
//! [`OutputDir`] is a directory chosen by the user; the names joined to it (task names,
//! database names) must be plain file names, so nothing is ever written outside it.

use crate::error::{Error, Result};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// Whether [`write_atomic`] flushes each file to the disk before its rename ([`set_fsync`]).
static FSYNC_EACH_FILE: AtomicBool = AtomicBool::new(true);

/// Whether [`write_atomic`] flushes each file (and its directory) to the disk before and after
/// the rename; on by default. Off, a file is still written to a temporary and renamed into
/// place, so a reader, a killed run or a full disk never sees half of it; only a power cut may
/// lose what was written. `dynlift study` turns it off: its files can be recomputed, and a
/// task's cache entry records its files' sizes, so a task whose files a power cut truncated is
/// recomputed rather than reused ([`crate::percentile::study::reuse_cached`]). An fsync costs
/// 5–10 ms on this machine's disk, and a study writes about 270 files.
pub fn set_fsync(on: bool) {
    FSYNC_EACH_FILE.store(on, Ordering::Relaxed);
}

/// Counter that keeps the temporaries of concurrent writers in one process apart.
static TEMPORARY_COUNTER: AtomicU64 = AtomicU64::new(0);

/// The marker in every temporary file name (`.dynlift.tmp-PID-N`), so a later run can remove
/// what a killed run left behind.
pub const TEMPORARY_MARKER: &str = ".tmp-";

/// The temporary beside `path`: `.dynlift.tmp-PID-N` in the same directory (so the rename
/// stays on one file system), of bounded length: the target's own name is not in it, since a
/// target name near the file system's limit (255 bytes on most) would make a temporary
/// `.NAME.tmp-…` too long to create.
fn temporary_beside(path: &Path) -> PathBuf {
    path.with_file_name(format!(
        ".dynlift{TEMPORARY_MARKER}{}-{}",
        std::process::id(),
        TEMPORARY_COUNTER.fetch_add(1, Ordering::Relaxed)
    ))
}

/// A write failure injected for tests: when the environment variable
/// `DYNLIFT_FAIL_WRITES_MATCHING` is set, every file whose name contains its value fails with
/// "No space left on device" after half of its bytes (a full disk, without a full disk).
fn injected_failure(path: &Path) -> Option<std::io::Error> {
    let pattern = std::env::var_os("DYNLIFT_FAIL_WRITES_MATCHING")?;
    let pattern = pattern.to_string_lossy();
    let name = path.file_name()?.to_string_lossy();
    (!pattern.is_empty() && name.contains(pattern.as_ref()))
        .then(|| std::io::Error::from_raw_os_error(28))
}

/// Write `contents` to `path` atomically: a temporary file in the same directory, fsync
/// (unless [`set_fsync`] turned it off), rename. The parent directory is created if missing. On error the temporary is removed and
/// the error names `path` (never the temporary).
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    if let Some(d) = dir {
        create_dir(d)?;
    }
    if path.file_name().is_none() {
        return Err(Error::input(
            path.display().to_string(),
            "path",
            "not a file name",
        ));
    }
    if path.is_dir() {
        return Err(Error::input(
            path.display().to_string(),
            "path",
            "is a directory; give a file name",
        ));
    }
    // The rename below replaces whatever has the name: a device (`/dev/null`, `/dev/full`),
    // a pipe or a socket would be removed and a regular file left in its place (as root, even
    // in /dev). Only a regular file (or a missing one) may be replaced.
    if let Ok(meta) = std::fs::metadata(path) {
        if !meta.is_file() {
            return Err(Error::input(
                path.display().to_string(),
                "path",
                "exists and is not a regular file (a device, pipe or socket): dynlift writes a \
                 file by renaming a new one over the old, which would remove it; give the path \
                 of a regular file",
            ));
        }
    }
    let tmp = temporary_beside(path);
    let sync = FSYNC_EACH_FILE.load(Ordering::Relaxed);
    let written = (|| -> std::io::Result<()> {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        if let Some(e) = injected_failure(path) {
            f.write_all(&contents[..contents.len() / 2])?;
            return Err(e);
        }
        f.write_all(contents)?;
        if sync {
            f.sync_all()?;
        }
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        // The temporary's name is short, so a name too long is the target's own: a bad input.
        if e.kind() == std::io::ErrorKind::InvalidFilename {
            return Err(Error::input(
                path.display().to_string(),
                "file name",
                format!(
                    "the file system refuses the name ({e}): it is {} bytes, and most file \
                     systems allow at most 255 bytes per name (4096 per path); give a shorter \
                     name",
                    path.file_name().map_or(0, |n| n.len())
                ),
            ));
        }
        return Err(Error::io(path, e));
    }
    // Make the rename itself durable (best effort: not every file system allows it).
    if let Some(d) = dir.filter(|_| sync) {
        if let Ok(f) = std::fs::File::open(d) {
            let _ = f.sync_all();
        }
    }
    Ok(())
}

/// Serialise a value as pretty JSON and write it atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| Error::Numerical(format!("cannot serialise {}: {e}", path.display())))?;
    write_atomic(path, text.as_bytes())
}

/// Create a directory (and its parents); a path that exists as a file is a bad input.
/// A symbolic link to a missing target is a bad input too (not the operating system's "File
/// exists"); a file where a parent directory must be is named (not only "Not a directory").
pub fn create_dir(dir: &Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(Error::input(
            dir.display().to_string(),
            "output directory",
            "exists and is not a directory; give a directory (it is created if missing)",
        ));
    }
    if !dir.exists() && std::fs::symlink_metadata(dir).is_ok() {
        return Err(Error::input(
            dir.display().to_string(),
            "output directory",
            "is a symbolic link to a missing target; create the target or give another \
             directory",
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| {
        // The operating system says only "Not a directory": name the file that is in the way.
        // (An output failure, exit 1, as tests/report.rs expects of a parent that is a file.)
        let in_the_way = dir
            .ancestors()
            .skip(1)
            .find(|a| !a.as_os_str().is_empty() && a.exists() && !a.is_dir());
        match in_the_way {
            Some(file) => Error::io(
                dir,
                std::io::Error::new(
                    e.kind(),
                    format!(
                        "cannot create this directory: its parent {} is a file, not a directory",
                        file.display()
                    ),
                ),
            ),
            None => Error::io(dir, e),
        }
    })
}

pub use crate::error::check_file_name;

/// A directory chosen by the user for dynlift's output. Paths inside it are made only from
/// names that pass [`check_file_name`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OutputDir {
    root: PathBuf,
}

impl OutputDir {
    /// Create (if missing) and claim `root` as an output directory; a file in its place is a
    /// bad input.
    pub fn create(root: &Path) -> Result<OutputDir> {
        create_dir(root)?;
        Ok(OutputDir {
            root: root.to_path_buf(),
        })
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.root
    }

    /// `root/name`, with `name` checked to be one plain path component.
    pub fn join(&self, name: &str) -> Result<PathBuf> {
        check_file_name(&self.root.display().to_string(), "name", name)?;
        Ok(self.root.join(name))
    }

    /// The sub-directory `root/name` (checked, created).
    pub fn subdir(&self, name: &str) -> Result<OutputDir> {
        let p = self.join(name)?;
        OutputDir::create(&p)
    }
}

/// Remove the temporary files ([`TEMPORARY_MARKER`]) that a killed run left in `dirs`.
pub fn remove_stale_temporaries<'a>(dirs: impl IntoIterator<Item = &'a Path>) {
    for d in dirs {
        let Ok(entries) = std::fs::read_dir(d) else {
            continue;
        };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') && name.contains(TEMPORARY_MARKER) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("dynlift-atomic-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn entries(d: &Path) -> Vec<String> {
        std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect()
    }

    /// A name of 250 bytes is legal on the file systems dynlift runs on (255 bytes), and its
    /// temporary must fit too: `.NAME.tmp-PID-N` did not ("File name too long").
    #[test]
    fn a_long_legal_name_is_written_through_a_short_temporary() {
        let d = scratch("long");
        let target = d.join(format!("{}.html", "b".repeat(245)));
        assert_eq!(target.file_name().unwrap().len(), 250);
        write_atomic(&target, b"report").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"report");
        assert_eq!(entries(&d).len(), 1, "{:?}", entries(&d));
        let tmp = temporary_beside(&target);
        let tmp_name = tmp.file_name().unwrap().to_string_lossy().into_owned();
        assert!(tmp_name.len() <= 44, "{tmp_name}");
        assert_eq!(tmp.parent(), target.parent());
        assert!(tmp_name.starts_with('.') && tmp_name.contains(TEMPORARY_MARKER));
        let _ = std::fs::remove_dir_all(&d);
    }

    /// A name longer than the file system allows is a bad input naming the target, never the
    /// temporary, and leaves nothing behind.
    #[test]
    fn a_name_too_long_is_an_input_error_naming_the_target() {
        let d = scratch("too-long");
        let name = format!("{}.html", "c".repeat(295));
        let e = write_atomic(&d.join(&name), b"report").unwrap_err();
        assert!(e.is_input(), "{e}");
        let msg = e.to_string();
        assert!(msg.contains(&name) && msg.contains("300 bytes"), "{msg}");
        assert!(!msg.contains(TEMPORARY_MARKER), "{msg}");
        assert!(entries(&d).is_empty(), "{:?}", entries(&d));
        let _ = std::fs::remove_dir_all(&d);
    }
}
