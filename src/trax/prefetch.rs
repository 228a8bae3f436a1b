//! Frames decoded ahead for the server: after `…/00000007.jpg` is asked for, a worker thread
//! decodes `…/00000008.jpg`, `…/00000009.jpg`, … (the toolkit's frames are numbered files)
//! into a short queue, so that the next request finds its frame ready and the server's
//! answer waits on no other thread. A request for any other path (a restart elsewhere, a
//! client that skips frames) drops the queue, is decoded at once, and the read-ahead
//! restarts after it.

use crate::frame::Frame;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;

/// A frame as the session gets it: decoded, or why it could not be read.
pub(super) type Read = Result<Frame, String>;

/// A frame decoded ahead on the worker thread.
type Ahead = (PathBuf, Read);

/// Frames read ahead at most (bounded memory: 4 decoded frames).
const DEPTH: usize = 4;

/// The worker reading ahead from one path on; stopped (and joined) when dropped.
struct Stream {
    rx: Option<mpsc::Receiver<Ahead>>,
    /// The path the next frame of the queue is.
    expect: PathBuf,
    stop: Arc<AtomicBool>,
    worker: Option<std::thread::JoinHandle<()>>,
}

impl Stream {
    fn start(first: PathBuf) -> Stream {
        let (tx, rx) = mpsc::sync_channel::<Ahead>(DEPTH);
        let stop = Arc::new(AtomicBool::new(false));
        let halt = stop.clone();
        let mut p = first.clone();
        let worker = std::thread::spawn(move || {
            while !halt.load(Ordering::Relaxed) && p.is_file() {
                let r = Frame::load(&p).map_err(|e| e.to_string());
                let next = next_path(&p);
                if tx.send((p, r)).is_err() {
                    return;
                }
                match next {
                    Some(n) => p = n,
                    None => return,
                }
            }
        });
        Stream {
            rx: Some(rx),
            expect: first,
            stop,
            worker: Some(worker),
        }
    }

    /// The queue's next frame if it is `path`'s (`None`: another path, or the worker
    /// stopped: the file after the last one did not exist when it looked).
    fn take(&mut self, path: &Path) -> Option<Read> {
        if self.expect != path {
            return None;
        }
        let (q, r) = self.rx.as_ref()?.recv().ok()?;
        debug_assert_eq!(q, path);
        self.expect = next_path(&q)?;
        Some(r)
    }
}

impl Drop for Stream {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        // a worker blocked on a full queue gets an error from its send
        drop(self.rx.take());
        if let Some(w) = self.worker.take() {
            let _ = w.join();
        }
    }
}

/// The read-ahead of a session (none until the first frame by path).
#[derive(Default)]
pub(super) struct Prefetcher {
    stream: Option<Stream>,
}

impl Prefetcher {
    pub(super) fn new() -> Prefetcher {
        Prefetcher::default()
    }

    /// The queue's next frame taken now, with its path (or why it could not be read), for a
    /// look-ahead; `None` when nothing is read ahead or the worker stopped (the next file did
    /// not exist when it looked). The queue then continues after it.
    pub(super) fn ahead(&mut self) -> Option<(PathBuf, Read)> {
        let s = self.stream.as_mut()?;
        let p = s.expect.clone();
        let r = s.take(&p)?;
        Some((p, r))
    }

    /// The frame at `path`: the one read ahead when it is that path, else decoded now (and
    /// the read-ahead restarted after it).
    pub(super) fn get(&mut self, path: &Path) -> Read {
        if let Some(r) = self.stream.as_mut().and_then(|s| s.take(path)) {
            return r;
        }
        self.stream = None;
        let r = Frame::load(path).map_err(|e| e.to_string());
        if let Some(next) = next_path(path) {
            self.stream = Some(Stream::start(next));
        }
        r
    }
}

/// The path of the next numbered file: the last run of digits in the file name plus one,
/// zero-padded to the same width (`00000009.jpg` → `00000010.jpg`); `None` without digits.
pub fn next_path(path: &Path) -> Option<PathBuf> {
    let name = path.file_name()?.to_str()?;
    let end = name.rfind(|c: char| c.is_ascii_digit())? + 1;
    let start = name[..end]
        .rfind(|c: char| !c.is_ascii_digit())
        .map_or(0, |i| i + 1);
    let n: u64 = name[start..end].parse().ok()?;
    let width = end - start;
    let next = format!(
        "{}{:0width$}{}",
        &name[..start],
        n.checked_add(1)?,
        &name[end..]
    );
    Some(path.with_file_name(next))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Numbered 8×8 PNGs 001..=n, each of one grey level (its number).
    fn frames(dir: &Path, n: u8) -> Vec<PathBuf> {
        (1..=n)
            .map(|k| {
                let p = dir.join(format!("{k:03}.png"));
                image::RgbImage::from_pixel(8, 8, image::Rgb([k, k, k]))
                    .save(&p)
                    .unwrap();
                p
            })
            .collect()
    }

    #[test]
    fn numbered_frames_come_read_ahead_and_a_jump_restarts_the_read_ahead() {
        let d = tempfile::tempdir().unwrap();
        let fs = frames(d.path(), 6);
        let mut pf = Prefetcher::new();
        let grey = |r: &Frame| r.rgb[0];
        // which worker reads ahead (a new one after a frame decoded at once); the handle
        // kept keeps its address from being reused by the next one
        let worker = |pf: &Prefetcher| pf.stream.as_ref().unwrap().stop.clone();
        // the first is decoded at once and starts the read-ahead; the next two come from
        // its queue (the same worker)
        assert_eq!(grey(&pf.get(&fs[0]).unwrap()), 1);
        let first = worker(&pf);
        for k in [1, 2] {
            assert_eq!(grey(&pf.get(&fs[k]).unwrap()), k as u8 + 1);
            assert!(Arc::ptr_eq(&worker(&pf), &first));
        }
        // a skipped frame: decoded at once, then the queue continues after it
        assert_eq!(grey(&pf.get(&fs[4]).unwrap()), 5);
        let second = worker(&pf);
        assert!(!Arc::ptr_eq(&second, &first));
        assert_eq!(grey(&pf.get(&fs[5]).unwrap()), 6);
        assert!(Arc::ptr_eq(&worker(&pf), &second));
        // back to an earlier frame (a restart): still that frame
        assert_eq!(grey(&pf.get(&fs[1]).unwrap()), 2);
        // past the last file: an error naming it, not a hang
        let e = pf.get(&d.path().join("007.png")).unwrap_err();
        assert!(e.contains("007.png"), "{e}");
    }
}
