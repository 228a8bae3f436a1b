//! Where one TraX session stands between messages ([`Session`]): the region of the next
//! `initialize`, whether tracking started, the frame looked ahead at; and what it does with
//! an `initialize` and a `frame`.

use super::image::ImageRef;
use super::message::Message;
use super::prefetch::{Prefetcher, Read};
use super::region::Region;
use super::server::Tracking;
use crate::geometry::BBox;
use crate::tracker::Track;
use std::path::PathBuf;

/// Where a session stands: the region of the next frame's initialize, whether tracking
/// started, the frame looked ahead at, how many frames and lines came.
#[derive(Default)]
pub(super) struct Session {
    prefetch: Option<Prefetcher>,
    /// The frame read ahead and already started on (see [`Tracking::look_ahead`]): its
    /// path, and the frame (or why it could not be read) as the read-ahead gave it.
    ahead: Option<(PathBuf, Read)>,
    /// Whether the tracking started on `ahead`'s frame.
    started_ahead: bool,
    pending: Option<BBox>,
    started: bool,
    frames: usize,
    pub(super) line_no: usize,
}

impl Session {
    /// A session whose frames by path are read ahead when `prefetch`.
    pub(super) fn new(prefetch: bool) -> Session {
        Session {
            prefetch: prefetch.then(Prefetcher::new),
            ..Session::default()
        }
    }

    /// `initialize` with one region (tracking starts on the next frame) or none (a reset).
    pub(super) fn initialize(
        &mut self,
        msg: &Message,
        tracking: &mut impl Tracking,
    ) -> Result<(), String> {
        let line_no = self.line_no;
        match msg.args.len() {
            0 => {
                tracking.reset();
                self.pending = None;
                self.started = false;
            }
            1 => {
                let region = Region::parse(&msg.args[0])
                    .map_err(|e| format!("initialize (message {line_no}): {e}"))?;
                self.pending = Some(region.bbox());
            }
            n => {
                return Err(format!(
                    "initialize (message {line_no}): {n} regions; this tracker follows one object (no trax.multiobject)"
                ));
            }
        }
        Ok(())
    }

    /// `frame`: the image loaded (or taken from the prefetcher) and tracked.
    pub(super) fn frame(
        &mut self,
        msg: &Message,
        tracking: &mut impl Tracking,
    ) -> Result<Track, String> {
        self.frames += 1;
        let (frames, line_no) = (self.frames, self.line_no);
        if msg.args.len() != 1 {
            return Err(format!(
                "frame {frames} (message {line_no}): {} arguments; expected one image (channels: color)",
                msg.args.len()
            ));
        }
        let image = ImageRef::parse(&msg.args[0]).map_err(|e| format!("frame {frames}: {e}"))?;
        // the frame looked ahead at, when this is its path (else it is dropped, and the
        // tracker's next call undoes the look-ahead)
        let ahead = self.ahead.take();
        let started_ahead = std::mem::take(&mut self.started_ahead);
        let (read, hit) = match (&image, ahead) {
            (ImageRef::Path(p), Some((q, r))) if *p == q => (r, started_ahead),
            _ => (
                match (&image, self.prefetch.as_mut()) {
                    (ImageRef::Path(p), Some(pf)) => pf.get(p),
                    _ => image.load(),
                },
                false,
            ),
        };
        let frame = read.map_err(|e| format!("frame {frames}: {e}"))?;
        if let Some(b) = self.pending.take() {
            self.started = true;
            tracking.start(&frame, b)
        } else if hit && self.started {
            tracking.next_ahead(&frame)
        } else if self.started {
            tracking.next(&frame)
        } else {
            return Err(format!(
                "frame {frames} (message {line_no}): a frame before initialize"
            ));
        }
        .map_err(|e| format!("frame {frames}: {e}"))
    }

    /// After an answer: the next numbered frame, when the read-ahead has it, taken from it
    /// and started on (only while tracking and with no initialize pending).
    pub(super) fn look_ahead(&mut self, tracking: &mut impl Tracking) {
        if !self.started || self.pending.is_some() {
            return;
        }
        let Some((path, read)) = self.prefetch.as_mut().and_then(|pf| pf.ahead()) else {
            return;
        };
        self.started_ahead = match &read {
            Ok(frame) => tracking.look_ahead(frame),
            Err(_) => false,
        };
        self.ahead = Some((path, read));
    }
}
