//! Frames in order for a run: decoded ahead on a worker thread (bounded queue, order
//! preserved) from image files, a Y4M stream or a video file (through ffmpeg), or taken
//! from memory.

use crate::error::{Error, Result};
use crate::frame::Frame;
use std::path::PathBuf;
use std::sync::mpsc;
use std::time::Instant;

/// One decoded frame (or its error), with the seconds its decoding took.
pub struct Decoded {
    pub index: usize,
    pub path: PathBuf,
    pub frame: Result<Frame>,
    pub decode_secs: f64,
}

/// How many bytes of decoded frames [`ahead`] lets wait in the queue: enough that decoding
/// goes on through the tracker's initialisation (milliseconds: dozens of small frames),
/// few frames of a large video (5 at 1080p).
pub const AHEAD_BYTES: usize = 32 << 20;

/// Queue depth for frames of `width × height`: as many as fit in [`AHEAD_BYTES`], 2 to 64.
pub fn ahead(width: u32, height: u32) -> usize {
    (AHEAD_BYTES / (3 * width as usize * height as usize).max(1)).clamp(2, 64)
}

/// [`ahead`] for image files like `first` (its header read for the size; 8 when it cannot
/// be read: the decoder then reports the error in order).
pub fn ahead_of(first: Option<&std::path::Path>) -> usize {
    first
        .and_then(|p| image::image_dimensions(p).ok())
        .map_or(8, |(w, h)| ahead(w, h))
}

/// Frames in order: from disk (decoded ahead on a worker thread) or from memory.
pub enum FrameSource<'a> {
    /// Frames decoded ahead by a worker thread, which is joined when the source is dropped
    /// (its channel closed first, so it stops after the frame in hand): no decoding thread
    /// outlives its run, and none is alive when the process exits (a thread still running
    /// then raced the libraries' exit-time destructors).
    Disk {
        rx: Option<mpsc::Receiver<Decoded>>,
        worker: Option<std::thread::JoinHandle<()>>,
        /// The ffmpeg child a video source reads from (killed before the worker is joined).
        decoder: Option<crate::eval::video::Ffmpeg>,
    },
    Memory {
        frames: &'a [Frame],
        next: usize,
    },
}

impl Drop for FrameSource<'_> {
    fn drop(&mut self) {
        if let FrameSource::Disk {
            rx,
            worker,
            decoder,
        } = self
        {
            drop(rx.take());
            if let Some(d) = decoder.as_mut() {
                d.kill();
            }
            if let Some(w) = worker.take() {
                let _ = w.join();
            }
            drop(decoder.take());
        }
    }
}

impl<'a> FrameSource<'a> {
    /// Decode `paths` ahead on a worker thread, at most `depth` frames in flight.
    pub fn disk(paths: Vec<PathBuf>, depth: usize) -> FrameSource<'static> {
        let (tx, rx) = mpsc::sync_channel(depth.max(1));
        let worker = std::thread::spawn(move || {
            for (index, path) in paths.into_iter().enumerate() {
                let t = Instant::now();
                let frame = Frame::load(&path);
                let decode_secs = t.elapsed().as_secs_f64();
                let d = Decoded {
                    index,
                    path,
                    frame,
                    decode_secs,
                };
                if tx.send(d).is_err() {
                    return;
                }
            }
        });
        FrameSource::Disk {
            rx: Some(rx),
            worker: Some(worker),
            decoder: None,
        }
    }

    /// A Y4M stream (a file, or stdin), decoded ahead on a worker thread. `joinable`: the
    /// reader cannot block for ever (a file), so the worker is joined on drop; a reader on
    /// stdin may wait for input that never comes after an early stop, and its worker is
    /// left to end with the process.
    pub fn y4m<R: std::io::BufRead + Send + 'static>(
        reader: crate::frame::Y4mReader<R>,
        name: String,
        depth: usize,
        joinable: bool,
    ) -> FrameSource<'static> {
        let (tx, rx) = mpsc::sync_channel(depth.max(1));
        let mut reader = reader;
        let worker = std::thread::spawn(move || {
            let mut index = 0;
            loop {
                let t = Instant::now();
                let Some(frame) = reader.next_frame() else {
                    return;
                };
                let stop = frame.is_err();
                let decode_secs = t.elapsed().as_secs_f64();
                let d = Decoded {
                    index,
                    path: PathBuf::from(format!("{name} frame {}", index + 1)),
                    frame,
                    decode_secs,
                };
                if tx.send(d).is_err() || stop {
                    return;
                }
                index += 1;
            }
        });
        FrameSource::Disk {
            rx: Some(rx),
            worker: joinable.then_some(worker),
            decoder: None,
        }
    }

    /// A video file, decoded by an `ffmpeg` child ([`crate::eval::video`]) to a Y4M stream
    /// read ahead on a worker thread; the child is killed and reaped when the source is
    /// dropped. An error names the file: no ffmpeg on PATH (and how to get it), or ffmpeg's
    /// own reason when it cannot decode the file.
    pub fn video(path: &std::path::Path) -> Result<FrameSource<'static>> {
        let (decoder, out) = crate::eval::video::Ffmpeg::spawn(path)?;
        let name = path.display().to_string();
        let reader = std::io::BufReader::new(out);
        match crate::frame::Y4mReader::new(reader, &name) {
            Ok(r) => {
                let depth = ahead(r.width, r.height);
                let mut s = FrameSource::y4m(r, name, depth, true);
                if let FrameSource::Disk { decoder: d, .. } = &mut s {
                    *d = Some(decoder);
                }
                Ok(s)
            }
            Err(_) => Err(Error::Sequence {
                path: path.to_path_buf(),
                reason: format!("ffmpeg cannot decode it: {}", decoder.finish()),
            }),
        }
    }

    /// Frames already in memory (synthetic sequences, tests).
    pub fn memory(frames: &'a [Frame]) -> FrameSource<'a> {
        FrameSource::Memory { frames, next: 0 }
    }

    /// The next frame, `None` at the end.
    pub fn next_frame(&mut self) -> Option<Decoded> {
        match self {
            FrameSource::Disk { rx, .. } => rx.as_ref()?.recv().ok(),
            FrameSource::Memory { frames, next } => {
                let i = *next;
                let f = frames.get(i)?;
                *next += 1;
                Some(Decoded {
                    index: i,
                    path: PathBuf::from(format!("frame {}", i + 1)),
                    frame: Ok(f.clone()),
                    decode_secs: 0.0,
                })
            }
        }
    }
}

impl Decoded {
    /// The frame, checked against the sequence's size (a frame of another size is an error
    /// naming its file, as a corrupt one is).
    pub fn into_frame(self, size: (u32, u32)) -> Result<Frame> {
        let Decoded { path, frame, .. } = self;
        let f = frame?;
        if (f.width, f.height) != size {
            return Err(Error::FrameSize {
                path,
                got_w: f.width,
                got_h: f.height,
                want_w: size.0,
                want_h: size.1,
            });
        }
        Ok(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decode_ahead_depth_follows_the_frame_size() {
        // Crossing-sized frames: the cap; 1080p: what fits in the budget; huge: the floor
        assert_eq!(ahead(360, 240), 64);
        assert_eq!(ahead(1920, 1080), 5);
        assert_eq!(ahead(20_000, 20_000), 2);
        assert_eq!(ahead(0, 0), 64);
        // a missing file: the fixed depth, its error comes from the decoder in order
        assert_eq!(ahead_of(Some(std::path::Path::new("/nonexistent.jpg"))), 8);
        assert_eq!(ahead_of(None), 8);
    }
}
