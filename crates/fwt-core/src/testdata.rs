//! Locating the shared reference data (`../shared` beside the repository) for tests and validation.

use std::path::PathBuf;

/// The shared data folder: `$FWT_SHARED_DIR` if set, otherwise `<workspace>/../shared`.
/// Returns `None` when the folder does not exist, so tests can skip with a clear message.
pub fn shared_dir() -> Option<PathBuf> {
    let dir = match std::env::var_os("FWT_SHARED_DIR") {
        Some(d) => PathBuf::from(d),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"),
    };
    dir.is_dir().then(|| dir.canonicalize().unwrap_or(dir))
}

/// The reference data folder: `$FWT_REFERENCE_DIR` if set, otherwise `shared_dir()/reference`.
pub fn reference_dir() -> Option<PathBuf> {
    if let Some(d) = std::env::var_os("FWT_REFERENCE_DIR") {
        let d = PathBuf::from(d);
        return d.is_dir().then_some(d);
    }
    shared_dir()
        .map(|s| s.join("reference"))
        .filter(|d| d.is_dir())
}

/// A file below the reference folder, or `None` (with a message on stderr naming what is missing)
/// so that a test can `return` early: `let Some(p) = reference_file("hydro/iti_barge/Barge.1") else { return };`
pub fn reference_file(relative: &str) -> Option<PathBuf> {
    match reference_dir() {
        Some(d) if d.join(relative).exists() => Some(d.join(relative)),
        Some(d) => {
            eprintln!(
                "SKIPPED: reference file {} not found",
                d.join(relative).display()
            );
            None
        }
        None => {
            eprintln!(
                "SKIPPED: reference data not found (set FWT_REFERENCE_DIR or place shared/ beside the repository); needed {relative}"
            );
            None
        }
    }
}
