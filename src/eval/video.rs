//! Video files through `ffmpeg`: a child process decoding to an 8-bit 4:2:0 Y4M stream on its
//! stdout, read like any other Y4M source ([`FrameSource::video`](super::runner::FrameSource::video)).
//! The child is killed and reaped when its source is dropped — at the end of the run, on an
//! error or an early stop — so no decoder outlives the run.

use crate::error::{Error, Result};
use std::path::Path;
use std::process::{Child, ChildStdout, Command, Stdio};

/// The file extensions taken for video files (anything else that is a file, too, in
/// `track`; a folder of sequences for `eval` picks these).
pub const VIDEO_EXTENSIONS: &[&str] = &[
    "mp4", "m4v", "mov", "mkv", "webm", "avi", "mpg", "mpeg", "ts", "wmv", "flv", "ogv",
];

/// Whether `p` looks like a video file by its extension.
pub fn is_video(p: &Path) -> bool {
    p.is_file()
        && p.extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| VIDEO_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
}

/// A running `ffmpeg -i VIDEO -pix_fmt yuv420p -f yuv4mpegpipe -`.
#[derive(Debug)]
pub struct Ffmpeg {
    child: Child,
}

impl Ffmpeg {
    /// Start decoding `video`; its Y4M stream is the returned stdout.
    pub fn spawn(video: &Path) -> Result<(Ffmpeg, ChildStdout)> {
        let mut child = Command::new("ffmpeg")
            .args(["-nostdin", "-loglevel", "error", "-i"])
            .arg(video)
            .args(["-pix_fmt", "yuv420p", "-f", "yuv4mpegpipe", "-"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| Error::Sequence {
                path: video.to_path_buf(),
                reason: if e.kind() == std::io::ErrorKind::NotFound {
                    "a video file is read through ffmpeg, which is not on PATH: install it \
                     (Debian/Ubuntu: apt-get install ffmpeg), or give a folder of frames, a \
                     .y4m file, or a Y4M stream on stdin (ffmpeg -i clip.mp4 -pix_fmt yuv420p \
                     -f yuv4mpegpipe - | llnf-track track - --init x,y,w,h)"
                        .into()
                } else {
                    format!("cannot run ffmpeg: {e}")
                },
            })?;
        let out = child.stdout.take().expect("piped");
        Ok((Ffmpeg { child }, out))
    }

    /// Wait for ffmpeg to end and return the last line it wrote on stderr (why it failed).
    pub fn finish(mut self) -> String {
        use std::io::Read;
        let mut err = String::new();
        if let Some(mut e) = self.child.stderr.take() {
            let _ = e.read_to_string(&mut err);
        }
        let _ = self.child.wait();
        err.lines()
            .last()
            .unwrap_or("no output (not a video?)")
            .to_string()
    }

    /// Stop it (a reader blocked on its stdout then sees the end of the stream).
    pub fn kill(&mut self) {
        let _ = self.child.kill();
    }
}

impl Drop for Ffmpeg {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
