//! Frames decoded ahead for the server: after answering `…/00000007.jpg` it decodes
//! `…/00000008.jpg` on a worker thread while the client reads the answer and sends the next
//! request (the toolkit's frames are numbered files).

use crate::colour::ColourStats;
use crate::frame::Frame;
use std::path::{Path, PathBuf};
use std::sync::mpsc;

/// A frame decoded ahead on the worker thread.
type Ahead = (PathBuf, Result<(Frame, ColourStats), String>);

/// The worker that decodes the guessed next frame; dropped (and joined) with the session.
pub(super) struct Prefetcher {
    tx: Option<mpsc::Sender<PathBuf>>,
    rx: mpsc::Receiver<Ahead>,
    worker: Option<std::thread::JoinHandle<()>>,
    pending: Option<PathBuf>,
}

impl Prefetcher {
    pub(super) fn new() -> Prefetcher {
        let (tx, jobs) = mpsc::channel::<PathBuf>();
        let (done, rx) = mpsc::channel();
        let worker = std::thread::spawn(move || {
            for p in jobs {
                let r = Frame::load(&p)
                    .map(|f| {
                        let s = ColourStats::of(&f);
                        (f, s)
                    })
                    .map_err(|e| e.to_string());
                if done.send((p, r)).is_err() {
                    return;
                }
            }
        });
        Prefetcher {
            tx: Some(tx),
            rx,
            worker: Some(worker),
            pending: None,
        }
    }

    /// The frame at `path`: the one decoded ahead when it is that path, else decoded now.
    pub(super) fn get(&mut self, path: &Path) -> Result<(Frame, Option<ColourStats>), String> {
        // a guess for another path is received and dropped
        if let Some(p) = self.pending.take()
            && let Ok((q, r)) = self.rx.recv()
            && q == path
            && p == q
        {
            return r.map(|(f, s)| (f, Some(s)));
        }
        Frame::load(path)
            .map(|f| (f, None))
            .map_err(|e| e.to_string())
    }

    /// Start decoding the frame after `path` (its number + 1, same width) if it exists.
    pub(super) fn ahead_of(&mut self, path: &Path) {
        let Some(next) = next_path(path).filter(|p| p.is_file()) else {
            return;
        };
        if let Some(tx) = &self.tx
            && tx.send(next.clone()).is_ok()
        {
            self.pending = Some(next);
        }
    }
}

impl Drop for Prefetcher {
    fn drop(&mut self) {
        drop(self.tx.take());
        if let Some(w) = self.worker.take() {
            let _ = w.join();
        }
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
