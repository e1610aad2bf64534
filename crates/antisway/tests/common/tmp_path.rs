//! A test's path in the system's temporary directory, removed when the test is done with
//! it. Shared by the test files of several crates (`#[path = ".../tmp_path.rs"] mod
//! tmp_path;`): it uses only the standard library.
#![allow(dead_code)] // not every test file that shares this module uses all of it
use std::ffi::OsStr;
use std::ops::Deref;
use std::path::{Path, PathBuf};

/// `antisway-FILE-PID-NAME` in the system's temporary directory: FILE the test file, PID
/// this process and NAME the test's own, so that parallel tests and concurrent runs never
/// share it. It is fresh (removed if it exists, not created): the test, or the program it
/// runs, makes a directory or a file there.
///
/// Dropped, it removes that directory or file, unless the thread is panicking: a failed
/// test keeps it, and says where on stderr, to be looked at. It stands where a `&Path` or
/// `PathBuf` did (`dir.join(..)`, `dir.to_str()`, `&dir`, `Command::arg(&dir)`); a test
/// that spawns a process writing there stops it before this is dropped.
#[must_use = "dropped, it removes the path at once"]
pub struct TmpPath(PathBuf);

impl TmpPath {
    /// The fresh `antisway-{file}-{pid}-{name}`.
    pub fn fresh(file: &str, name: &str) -> TmpPath {
        let p = std::env::temp_dir().join(format!("antisway-{file}-{}-{name}", std::process::id()));
        remove(&p);
        TmpPath(p)
    }

    /// The same, created as an empty directory.
    pub fn dir(file: &str, name: &str) -> TmpPath {
        let d = TmpPath::fresh(file, name);
        std::fs::create_dir_all(&d.0).unwrap_or_else(|e| panic!("{}: {e}", d.0.display()));
        d
    }

    pub fn path(&self) -> &Path {
        &self.0
    }
}

/// Removes the directory or file at `p`, if there is one.
fn remove(p: &Path) {
    let Ok(meta) = std::fs::symlink_metadata(p) else {
        return;
    };
    let removed = if meta.is_dir() {
        std::fs::remove_dir_all(p)
    } else {
        std::fs::remove_file(p)
    };
    if let Err(e) = removed {
        eprintln!("could not remove {}: {e}", p.display());
    }
}

impl Drop for TmpPath {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            remove(&self.0);
        } else if std::fs::symlink_metadata(&self.0).is_ok() {
            eprintln!("the failed test's files are kept: {}", self.0.display());
        }
    }
}

impl Deref for TmpPath {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for TmpPath {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<OsStr> for TmpPath {
    fn as_ref(&self) -> &OsStr {
        self.0.as_os_str()
    }
}

impl std::fmt::Debug for TmpPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}
