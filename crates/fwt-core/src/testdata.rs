//! Locating the shared reference data (`../shared` beside the repository) for tests and validation.
//!
//! A test whose input is missing skips with a `SKIPPED: ...` message on stderr. When the
//! environment variable [`REQUIRE_REFERENCE_VAR`] (`FWT_REQUIRE_REFERENCE=1`, set by `.ci/run`) is
//! set, the same message is a panic instead, so that CI, which always has `../shared` and the ROSCO
//! library, fails rather than passing a test that compared nothing.

use std::path::PathBuf;

/// The environment variable that turns a skip into a failure when set to `1`.
pub const REQUIRE_REFERENCE_VAR: &str = "FWT_REQUIRE_REFERENCE";

/// True when `FWT_REQUIRE_REFERENCE=1`: missing test inputs are failures, not skips.
pub fn reference_required() -> bool {
    std::env::var(REQUIRE_REFERENCE_VAR).is_ok_and(|v| v.trim() == "1")
}

/// Called where a test's input (reference file, ROSCO library, ...) is missing. Prints
/// `SKIPPED: <what>` and returns `false`, so a test can `if !require_or_skip(..) { return }`;
/// with `FWT_REQUIRE_REFERENCE=1` it panics with the same message (the test fails).
pub fn require_or_skip(what: &str) -> bool {
    skip_or_fail(reference_required(), what)
}

fn skip_or_fail(required: bool, what: &str) -> bool {
    let message = format!("SKIPPED: {what}");
    if required {
        panic!("{message} ({REQUIRE_REFERENCE_VAR}=1: a missing test input is a failure)");
    }
    eprintln!("{message}");
    false
}

/// `Some(value)` when present; otherwise [`require_or_skip`] with `what` and `None`.
pub fn or_skip<T, E: std::fmt::Display>(value: Result<T, E>, what: &str) -> Option<T> {
    match value {
        Ok(v) => Some(v),
        Err(e) => {
            require_or_skip(&format!("{what}: {e}"));
            None
        }
    }
}

fn shared_dir_quiet() -> Option<PathBuf> {
    let dir = match std::env::var_os("FWT_SHARED_DIR") {
        Some(d) => PathBuf::from(d),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"),
    };
    dir.is_dir().then(|| dir.canonicalize().unwrap_or(dir))
}

fn reference_dir_quiet() -> Option<PathBuf> {
    if let Some(d) = std::env::var_os("FWT_REFERENCE_DIR") {
        let d = PathBuf::from(d);
        return d.is_dir().then_some(d);
    }
    shared_dir_quiet()
        .map(|s| s.join("reference"))
        .filter(|d| d.is_dir())
}

/// The shared data folder: `$FWT_SHARED_DIR` if set, otherwise `<workspace>/../shared`.
/// Returns `None` when the folder does not exist, so tests can skip with a clear message
/// (a panic with `FWT_REQUIRE_REFERENCE=1`).
pub fn shared_dir() -> Option<PathBuf> {
    let d = shared_dir_quiet();
    if d.is_none() {
        require_or_skip(
            "shared data folder not found (set FWT_SHARED_DIR or place shared/ beside the repository)",
        );
    }
    d
}

/// The reference data folder: `$FWT_REFERENCE_DIR` if set, otherwise `shared_dir()/reference`.
/// `None` (a panic with `FWT_REQUIRE_REFERENCE=1`) when it does not exist.
pub fn reference_dir() -> Option<PathBuf> {
    let d = reference_dir_quiet();
    if d.is_none() {
        require_or_skip(
            "reference data not found (set FWT_REFERENCE_DIR or place shared/ beside the repository)",
        );
    }
    d
}

/// A file below the reference folder, or `None` (with a message on stderr naming what is missing)
/// so that a test can `return` early: `let Some(p) = reference_file("hydro/iti_barge/Barge.1") else { return };`.
/// With `FWT_REQUIRE_REFERENCE=1` a missing file is a panic with the same message.
pub fn reference_file(relative: &str) -> Option<PathBuf> {
    match reference_dir_quiet() {
        Some(d) if d.join(relative).exists() => Some(d.join(relative)),
        Some(d) => {
            require_or_skip(&format!(
                "reference file {} not found",
                d.join(relative).display()
            ));
            None
        }
        None => {
            require_or_skip(&format!(
                "reference data not found (set FWT_REFERENCE_DIR or place shared/ beside the repository); needed {relative}"
            ));
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn panic_message(r: std::thread::Result<bool>) -> String {
        let e = r.expect_err("a missing input must panic when required");
        e.downcast::<String>().map(|s| *s).unwrap_or_default()
    }

    // The environment variable itself is process-wide and is not changed here (tests run in
    // parallel threads); the decision is tested through the flag it is read into.
    #[test]
    fn a_missing_input_skips_or_fails_by_the_flag() {
        assert!(!skip_or_fail(false, "nothing here"));
        let msg = panic_message(std::panic::catch_unwind(|| {
            skip_or_fail(true, "reference file no/such/file.txt not found")
        }));
        assert!(
            msg.starts_with("SKIPPED: reference file no/such/file.txt not found")
                && msg.contains(REQUIRE_REFERENCE_VAR),
            "{msg}"
        );
    }

    #[test]
    fn a_missing_reference_file_follows_the_variable() {
        let r = std::panic::catch_unwind(|| reference_file("no/such/file.txt").is_some());
        if reference_required() {
            assert!(panic_message(r).contains("no/such/file.txt"));
        } else {
            assert_eq!(r.ok(), Some(false));
        }
        assert_eq!(or_skip::<i32, String>(Ok(3), "lib"), Some(3));
    }
}
