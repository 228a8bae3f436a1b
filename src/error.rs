//! The library's one error type. Every message names what to fix: a file, a line, a flag.

use std::path::PathBuf;

/// Everything that can go wrong in the library. "Target not found" is not an error:
/// it is a [`crate::Track`] with `found == false`.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration field is out of range; the message names the field (for the command
    /// line, a usage error: exit code 2).
    #[error("invalid configuration: {0}")]
    Config(String),
    /// A frame the tracker cannot take: a buffer of the wrong length, a frame of another
    /// size than the one the tracker was initialised on, sample points outside it.
    #[error("{0}")]
    Input(String),
    /// A sequence with no frames at all.
    #[error("the sequence has no frames")]
    EmptySequence,
    /// The library's API used out of order (`finish` without `prepare`, a wrong number of
    /// outputs).
    #[error("API misuse: {0}")]
    Api(String),
    /// A fault of this program, not of its input (an embedded resource unreadable, an
    /// impossible state): please report it.
    #[error("internal error: {0}")]
    Internal(String),
    /// The initial box cannot be tracked (zero/negative/NaN size, or wholly outside the frame).
    #[error("invalid initial box {bbox}: {reason}")]
    InitBox { bbox: String, reason: String },
    /// A frame could not be read or decoded.
    #[error("{}: cannot read frame: {reason}", path.display())]
    Frame { path: PathBuf, reason: String },
    /// A frame whose size differs from the first frame's.
    #[error("{}: frame is {got_w}x{got_h}, but the sequence started at {want_w}x{want_h}", path.display())]
    FrameSize {
        path: PathBuf,
        got_w: u32,
        got_h: u32,
        want_w: u32,
        want_h: u32,
    },
    /// A sequence folder that is missing, empty, or has no frames.
    #[error("{}: {reason}", path.display())]
    Sequence { path: PathBuf, reason: String },
    /// A malformed annotation line.
    #[error("{}:{line}: {reason}", path.display())]
    Annotation {
        path: PathBuf,
        line: usize,
        reason: String,
    },
    /// Any other I/O problem, with the path it happened on.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// `update` was called before `init`.
    #[error("tracker used before init(): call init(frame, box) first")]
    NotInitialised,
    /// The run was stopped on request (e.g. on SIGINT) before it completed. Whoever stops
    /// runs returns this; the error type knows nothing of how a stop is asked for.
    #[error("interrupted")]
    Interrupted,
    /// No GPU adapter, device creation failed, device lost, or a shader/validation error.
    #[error("GPU: {0}")]
    Gpu(String),
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Wrap an I/O error with the path it happened on.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}
