use std::path::PathBuf;

/// Errors of the result writers and of the OpenFAST output reader; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    // The cause is the error's source, not part of its text: `{:#}` (the CLI) prints the
    // chain once, `path: <io error>`.
    #[error("{}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: MCAP error", path.display())]
    Mcap {
        path: PathBuf,
        #[source]
        source: mcap::McapError,
    },
    #[error("{}: row has {got} values but begin() declared {expected} channels", path.display())]
    RowLength {
        path: PathBuf,
        expected: usize,
        got: usize,
    },
    #[error("{}: {what}", path.display())]
    Sequence { path: PathBuf, what: &'static str },
    #[error("{}: invalid channel list: {message}", path.display())]
    Channels { path: PathBuf, message: String },
    #[error("{}: time {time} s cannot be written: {reason}", path.display())]
    Time {
        path: PathBuf,
        time: f64,
        reason: &'static str,
    },
    #[error("{}:{line}: {message}", path.display())]
    Parse {
        path: PathBuf,
        line: usize,
        message: String,
    },
    /// A malformed binary file (`.outb`, or the `.outb.part` row file of its writer).
    #[error("{}: byte {offset}: {message}", path.display())]
    Binary {
        path: PathBuf,
        offset: u64,
        message: String,
    },
    #[error("unknown output format {name:?} (known: {known})")]
    UnknownFormat { name: String, known: String },
    #[error("several writers failed: {}", .0.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("; "))]
    Several(Vec<OutputError>),
}

impl OutputError {
    pub(crate) fn io(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
        move |source| OutputError::Io {
            path: path.to_owned(),
            source,
        }
    }
}
