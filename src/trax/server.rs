//! The TraX session (server side): the hello, then `initialize` / `frame` / `quit` from the
//! client, a `state` for every `frame`.
//!
//! - `initialize "<region>"` sets the box the *next* `frame` starts the tracker on (TraX v4:
//!   the image follows in its own `frame` message); an empty `initialize` resets the
//!   tracker. A new `initialize` restarts it (re-initialisation) with a fresh tracker, so
//!   the boxes of every start are those of a first run with the same seed.
//! - `frame "<image>"` (one image: the `color` channel) answers
//!   `state "<x>,<y>,<w>,<h>" "confidence=<score>" "found=1|0"`; the start's own frame
//!   answers the (clipped) initial box, found, with the first frame's confidence.
//! - `quit` ends the session: [`Ended::Quit`].
//!
//! Whatever the server cannot use — a malformed message, a region it cannot track, an image
//! it cannot read, a message out of order, the input ending without `quit` — ends the
//! session: it sends `quit "trax.reason=<why>"` (when the client can still read it) and
//! returns the reason as the error. Nothing is written but TraX messages.
//!
//! Frames named by path are decoded ahead: after answering `…/00000007.jpg` the server
//! decodes `…/00000008.jpg` on a worker thread while the client reads the answer and sends
//! the next request (the toolkit's frames are numbered files), as `track` decodes ahead.
//! A request for another path discards the guess.

use super::message::{self, Message, MessageType, read_line};
use super::region::format_rectangle;
use super::session::Session;
use crate::TrackerConfig;
use crate::evaluator::{self, Backend, Evaluator};
use crate::frame::Frame;
use crate::geometry::BBox;
use crate::tracker::{Track, Tracker};
use std::io::{BufRead, Write};

/// What tracks for the server: started on a frame and a box, then updated frame by frame.
pub trait Tracking {
    /// Start (or restart) on `frame` at `bbox`; the first state.
    fn start(&mut self, frame: &Frame, bbox: BBox) -> crate::Result<Track>;
    /// The next frame (after a `start`).
    fn next(&mut self, frame: &Frame) -> crate::Result<Track>;
    /// Forget the target (an empty `initialize`).
    fn reset(&mut self);
    /// Called after each answer is sent, while the client reads it: work `next` may leave
    /// for later (the tracker's filter training).
    fn idle(&mut self) {}
    /// Also while the client reads: start on `frame`, probably the next one asked for
    /// (`false`: nothing started). Its request then goes to [`next_ahead`](Self::next_ahead);
    /// any other call must give what it gives without the look-ahead.
    fn look_ahead(&mut self, _frame: &Frame) -> bool {
        false
    }
    /// The frame `look_ahead` started on, asked for.
    fn next_ahead(&mut self, frame: &Frame) -> crate::Result<Track> {
        self.next(frame)
    }
}

/// [`Tracking`] with the library's [`Tracker`]: a fresh tracker (same configuration, same
/// seed) at every start, on an evaluator of the chosen backend. The first evaluator is made
/// at once (so that a missing GPU fails before the hello); each restart makes another.
pub struct TrackerSession {
    cfg: TrackerConfig,
    backend: Backend,
    quiet: bool,
    spare: Option<Box<dyn Evaluator>>,
    tracker: Option<Tracker>,
}

impl TrackerSession {
    pub fn new(cfg: TrackerConfig, backend: Backend, quiet: bool) -> crate::Result<Self> {
        cfg.validate()?;
        let spare = Some(evaluator::create(backend, quiet)?);
        Ok(TrackerSession {
            cfg,
            backend,
            quiet,
            spare,
            tracker: None,
        })
    }

    /// `"cpu"` or `"gpu"`: the backend the first evaluator runs on.
    pub fn backend_name(&self) -> &'static str {
        self.spare
            .as_ref()
            .map(|e| e.backend_name())
            .or_else(|| self.tracker.as_ref().map(|t| t.backend_name()))
            .unwrap_or("cpu")
    }
}

impl Tracking for TrackerSession {
    fn start(&mut self, frame: &Frame, bbox: BBox) -> crate::Result<Track> {
        self.tracker = None;
        let eval = match self.spare.take() {
            Some(e) => e,
            None => evaluator::create(self.backend, self.quiet)?,
        };
        let mut t = Tracker::with_evaluator(self.cfg.clone(), eval)?;
        t.init(frame, bbox)?;
        let first = Track {
            bbox: bbox.clip_to(frame.width, frame.height),
            found: true,
            score: t.first_score(),
        };
        self.tracker = Some(t);
        Ok(first)
    }

    fn next(&mut self, frame: &Frame) -> crate::Result<Track> {
        let t = self.tracker.as_mut().ok_or(crate::Error::NotInitialised)?;
        t.update_answer_first(frame)
    }

    fn idle(&mut self) {
        if let Some(t) = self.tracker.as_mut() {
            t.train_pending();
        }
    }

    fn look_ahead(&mut self, frame: &Frame) -> bool {
        let Some(t) = self.tracker.as_mut() else {
            return false;
        };
        t.look_ahead(frame).is_ok()
    }

    fn next_ahead(&mut self, frame: &Frame) -> crate::Result<Track> {
        let t = self.tracker.as_mut().ok_or(crate::Error::NotInitialised)?;
        t.finish_ahead(frame)
    }

    fn reset(&mut self) {
        self.tracker = None;
    }
}

/// How a session ended without error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ended {
    /// The client sent `quit`.
    Quit,
}

/// The tracker's self-description in the hello.
#[derive(Debug, Clone)]
pub struct Hello {
    pub name: String,
    pub description: String,
    pub family: String,
}

impl Default for Hello {
    fn default() -> Self {
        Hello {
            name: "llnf-track".into(),
            description: "LLNF tracker (evolutionary clustering + locally linear neuro-fuzzy model). \
                A polygon region is tracked as its axis-aligned box (min/max of its x and y); \
                answers rectangles with confidence=<score> and found=1|0 (0: target lost, box held)."
                .into(),
            family: "llnf".into(),
        }
    }
}

/// One TraX session over a reader and a writer (stdin/stdout, or a socket).
pub struct Server<W: Write> {
    out: W,
    hello: Hello,
    prefetch: bool,
}

impl<W: Write> Server<W> {
    /// A session writing to `out`; `prefetch`: decode the next numbered frame ahead.
    pub fn new(out: W, hello: Hello, prefetch: bool) -> Server<W> {
        Server {
            out,
            hello,
            prefetch,
        }
    }

    fn send(&mut self, m: &Message) -> Result<(), String> {
        self.out
            .write_all(m.to_line().as_bytes())
            .and_then(|_| self.out.flush())
            .map_err(|e| format!("cannot write to the client: {e}"))
    }

    /// Run the session to its end: the hello, then every request. On an error the client
    /// gets `quit` with the reason (if it still reads), and the reason is returned.
    pub fn run(
        &mut self,
        input: &mut impl BufRead,
        tracking: &mut impl Tracking,
    ) -> Result<Ended, String> {
        let r = self.session(input, tracking);
        if let Err(reason) = &r {
            let _ =
                self.send(&Message::new(MessageType::Quit).property("trax.reason", reason.clone()));
        }
        r
    }

    /// The `hello` this server introduces itself with.
    fn hello_message(&self) -> Message {
        Message::new(MessageType::Hello)
            .property("trax.version", "4")
            .property("trax.name", self.hello.name.clone())
            .property("trax.description", self.hello.description.clone())
            .property("trax.family", self.hello.family.clone())
            .property("trax.region", "rectangle;polygon;")
            .property("trax.image", "path;memory;buffer;")
            .property("trax.channels", "color;")
    }

    fn session(
        &mut self,
        input: &mut impl BufRead,
        tracking: &mut impl Tracking,
    ) -> Result<Ended, String> {
        self.send(&self.hello_message())?;
        let mut s = Session::new(self.prefetch);
        loop {
            let Some((line, cut)) = read_line(input, message::MAX_LINE)
                .map_err(|e| format!("cannot read from the client: {e}"))?
            else {
                return Err("the client closed the connection without quit".into());
            };
            s.line_no += 1;
            let line_no = s.line_no;
            if cut && line.starts_with(message::PREFIX) {
                return Err(format!(
                    "message {line_no}: longer than {} MiB",
                    message::MAX_LINE >> 20
                ));
            }
            let msg = match message::parse_line(&line) {
                Ok(Some(m)) => m,
                Ok(None) => continue,
                Err(e) => return Err(format!("message {line_no}: {e}")),
            };
            match msg.kind {
                MessageType::Quit => return Ok(Ended::Quit),
                MessageType::Initialize => s.initialize(&msg, tracking)?,
                MessageType::Frame => {
                    let track = s.frame(&msg, tracking)?;
                    self.send(&state(&track))?;
                    tracking.idle();
                    s.look_ahead(tracking);
                }
                MessageType::Hello | MessageType::State => {
                    return Err(format!(
                        "message {line_no}: {} is a tracker's message, not a client's",
                        msg.kind.as_str()
                    ));
                }
            }
        }
    }
}

/// The `state` answer for a track.
pub fn state(t: &Track) -> Message {
    Message::new(MessageType::State)
        .arg(format_rectangle(&t.bbox))
        .property("confidence", format!("{:.4}", t.score))
        .property("found", if t.found { "1" } else { "0" })
}

#[cfg(test)]
mod tests {
    use super::super::prefetch::next_path;
    use super::*;
    use std::path::Path;

    /// Boxes moving one pixel right per frame, score 0.5; `start` refuses boxes wider than
    /// 100 (as a tracker refuses a box it cannot use).
    #[derive(Default)]
    struct Fake {
        last: Option<BBox>,
        starts: usize,
    }

    impl Tracking for Fake {
        fn start(&mut self, _: &Frame, b: BBox) -> crate::Result<Track> {
            if b.w > 100.0 {
                return Err(crate::Error::InitBox {
                    bbox: b.to_string(),
                    reason: "too wide".into(),
                });
            }
            self.starts += 1;
            self.last = Some(b);
            Ok(Track {
                bbox: b,
                found: true,
                score: 1.0,
            })
        }
        fn next(&mut self, _: &Frame) -> crate::Result<Track> {
            let b = self.last.as_mut().ok_or(crate::Error::NotInitialised)?;
            b.x += 1.0;
            Ok(Track {
                bbox: *b,
                found: false,
                score: 0.5,
            })
        }
        fn reset(&mut self) {
            self.last = None;
        }
    }

    fn session(input: &str) -> (Result<Ended, String>, Vec<Message>, Fake) {
        let mut out = Vec::new();
        let mut fake = Fake::default();
        let r = Server::new(&mut out, Hello::default(), false).run(
            &mut std::io::Cursor::new(input.as_bytes().to_vec()),
            &mut fake,
        );
        let msgs = String::from_utf8(out)
            .unwrap()
            .lines()
            .map(|l| message::parse_line(l.as_bytes()).unwrap().unwrap())
            .collect();
        (r, msgs, fake)
    }

    fn memory_frame() -> String {
        format!(
            "\"image:4;3;gray8;{}\"",
            super::super::image::base64_encode(&[9; 12])
        )
    }

    #[test]
    fn hello_start_states_reinit_and_quit() {
        let f = memory_frame();
        let (r, msgs, fake) = session(&format!(
            "some log line\n@@TRAX:initialize \"1,1,2,2\"\n@@TRAX:frame {f}\n@@TRAX:frame {f}\n\
             @@TRAX:initialize\n@@TRAX:initialize \"0,0,1,1,2,0,2,2\"\n@@TRAX:frame {f}\n@@TRAX:quit\n"
        ));
        assert_eq!(r, Ok(Ended::Quit));
        assert_eq!(msgs[0].kind, MessageType::Hello);
        assert_eq!(msgs[0].get("trax.version"), Some("4"));
        assert_eq!(msgs[0].get("trax.region"), Some("rectangle;polygon;"));
        assert_eq!(msgs[0].get("trax.image"), Some("path;memory;buffer;"));
        assert!(
            msgs[0]
                .get("trax.description")
                .unwrap()
                .contains("axis-aligned box")
        );
        let states: Vec<&Message> = msgs[1..].iter().collect();
        assert_eq!(states.len(), 3);
        assert_eq!(states[0].args, vec!["1,1,2,2"]);
        assert_eq!(states[0].get("found"), Some("1"));
        assert_eq!(states[1].args, vec!["2,1,2,2"]);
        assert_eq!(states[1].get("confidence"), Some("0.5000"));
        assert_eq!(states[1].get("found"), Some("0"));
        // the polygon's box: x and y from their min to their max
        assert_eq!(states[2].args, vec!["0,0,2,2"]);
        assert_eq!(fake.starts, 2);
    }

    #[test]
    fn errors_end_in_quit_with_the_reason() {
        let f = memory_frame();
        for (input, why) in [
            (format!("@@TRAX:frame {f}\n"), "a frame before initialize"),
            (
                "@@TRAX:initialize \"nan,nan,nan,nan\"\n".into(),
                "not a finite number",
            ),
            ("@@TRAX:initialize \"1,2,3,4\n".into(), "unterminated quote"),
            (
                "@@TRAX:initialize \"1,1,200,2\"\n".to_string() + &format!("@@TRAX:frame {f}\n"),
                "too wide",
            ),
            (
                "@@TRAX:initialize \"1,1,2,2\"\n@@TRAX:frame \"file:///no/such.jpg\"\n".into(),
                "frame 1: /no/such.jpg",
            ),
            (
                "@@TRAX:initialize \"1,1,2,2\" \"3,3,2,2\"\n".into(),
                "one object",
            ),
            (
                format!("@@TRAX:initialize \"1,1,2,2\"\n@@TRAX:frame {f} {f}\n"),
                "expected one image",
            ),
            ("@@TRAX:state \"1,1,2,2\"\n".into(), "not a client's"),
            ("@@TRAX:initialize \"1,1,2,2\"\n".into(), "without quit"),
            ("\u{1}\u{2}garbage\n".into(), "without quit"),
        ] {
            let (r, msgs, _) = session(&input);
            let e = r.unwrap_err();
            assert!(e.contains(why), "{input:?}: {e}");
            let last = msgs.last().unwrap();
            assert_eq!(last.kind, MessageType::Quit, "{input:?}");
            assert_eq!(last.get("trax.reason"), Some(e.as_str()));
        }
    }

    #[test]
    fn next_numbered_path() {
        let n = |s: &str| next_path(Path::new(s)).map(|p| p.display().to_string());
        assert_eq!(
            n("/s/color/00000009.jpg").as_deref(),
            Some("/s/color/00000010.jpg")
        );
        assert_eq!(n("/s/img/0099.png").as_deref(), Some("/s/img/0100.png"));
        assert_eq!(n("/s/frame_7_b.jpg").as_deref(), Some("/s/frame_8_b.jpg"));
        assert_eq!(n("99.jpg").as_deref(), Some("100.jpg"));
        assert_eq!(n("/s/first.jpg"), None);
    }
}
