//! Running a tracker over a whole sequence: frames from a [`FrameSource`] (decoded ahead
//! on a worker thread), timings split into decoding, `init` and `update`; many sequences
//! on CPU threads ([`run_parallel`]), and the process-wide stop request ([`cancel`]).

use crate::TrackerConfig;
use crate::error::{Error, Result};
use crate::evaluator::{self, Backend};
use crate::geometry::BBox;
use crate::tracker::{Track, Tracker};
use std::time::Instant;

pub use crate::eval::source::{AHEAD_BYTES, Decoded, FrameSource, ahead, ahead_of};

/// A sequence to track and its frames, from a path as a user gives it: a sequence folder
/// (OTB, GOT-10k or BoBoT, `format` or detected; its ground truth read), a `.y4m` file, `-`
/// for a Y4M stream on stdin, or any other file as a video decoded by ffmpeg. Frames are
/// decoded ahead on a thread.
pub fn open_input(
    path: &std::path::Path,
    format: Option<crate::eval::formats::Format>,
) -> Result<(crate::eval::formats::Sequence, FrameSource<'static>)> {
    use crate::eval::formats::{Sequence, open_sequence};
    let stdin = path.as_os_str() == "-";
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "stdin".into());
    let bare = || Sequence {
        name: stem.clone(),
        dir: path.to_path_buf(),
        frames: Vec::new(),
        groundtruth: Vec::new(),
    };
    let is_y4m = stdin
        || path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("y4m"));
    if !is_y4m && path.is_file() {
        // any other file is a video: ffmpeg decodes it to a Y4M pipe
        return Ok((bare(), FrameSource::video(path)?));
    }
    if is_y4m {
        let name = if stdin {
            "stdin".to_string()
        } else {
            path.display().to_string()
        };
        let reader: Box<dyn std::io::BufRead + Send> = if stdin {
            Box::new(std::io::BufReader::new(std::io::stdin()))
        } else {
            Box::new(std::io::BufReader::new(
                std::fs::File::open(path).map_err(|e| Error::io(path, e))?,
            ))
        };
        let r = crate::frame::Y4mReader::new(reader, &name)?;
        let depth = ahead(r.width, r.height);
        return Ok((bare(), FrameSource::y4m(r, name, depth, !stdin)));
    }
    let seq = open_sequence(path, format)?;
    let source = FrameSource::disk(
        seq.frames.clone(),
        ahead_of(seq.frames.first().map(|p| p.as_path())),
    );
    Ok((seq, source))
}

/// What a run over one sequence produced.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct RunResult {
    /// One per frame; frame 0 is the init box.
    pub tracks: Vec<Track>,
    /// Frames that could not be used (corrupt, another size): `path: reason`.
    pub bad_frames: Vec<String>,
    pub backend: String,
    pub adapter: Option<String>,
    pub init_ms: f64,
    pub update_secs: f64,
    pub decode_secs: f64,
    pub wall_secs: f64,
    pub rules: usize,
}

impl RunResult {
    /// Frames per second inside `update`.
    pub fn tracker_fps(&self) -> f64 {
        let n = self.tracks.len().saturating_sub(1) as f64;
        if self.update_secs > 0.0 {
            n / self.update_secs
        } else {
            0.0
        }
    }
    /// Frames per second of decoding alone.
    pub fn decode_fps(&self) -> f64 {
        if self.decode_secs > 0.0 {
            self.tracks.len() as f64 / self.decode_secs
        } else {
            0.0
        }
    }
    /// Frames per second of the whole run (wall clock).
    pub fn e2e_fps(&self) -> f64 {
        if self.wall_secs > 0.0 {
            self.tracks.len() as f64 / self.wall_secs
        } else {
            0.0
        }
    }
    /// The boxes, with `None` where the target was reported not found.
    pub fn reported(&self) -> Vec<Option<BBox>> {
        self.tracks
            .iter()
            .map(|t| t.found.then_some(t.bbox))
            .collect()
    }
    /// The boxes as shown (held while lost).
    pub fn boxes(&self) -> Vec<BBox> {
        self.tracks.iter().map(|t| t.bbox).collect()
    }
}

impl RunResult {
    /// An unusable frame: warn naming it (a `warn` log record), and hold the last box with
    /// `found = false`.
    pub fn hold_bad_frame(&mut self, e: &Error) {
        log::warn!("{e}; holding the last box for this frame");
        self.bad_frames.push(e.to_string());
        let last = *self.tracks.last().expect("frame 0 is there");
        self.tracks.push(Track {
            found: false,
            ..last
        });
    }
}

/// Set by [`cancel`]: runs stop at their next frame with [`Error::Interrupted`], and the
/// executors start no further job. One per process, as the signals that set it are.
static CANCELLED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Stop every run of this process at its next frame (e.g. from a SIGINT handler; safe to
/// call from any thread). A result already complete is kept; [`cancelled`] tells.
pub fn cancel() {
    CANCELLED.store(true, std::sync::atomic::Ordering::SeqCst);
}

/// Whether [`cancel`] was called.
pub fn cancelled() -> bool {
    CANCELLED.load(std::sync::atomic::Ordering::SeqCst)
}

/// Options of a run.
#[derive(Debug, Clone, Copy)]
pub struct RunOptions {
    pub backend: Backend,
    /// Stop at the first unusable frame (else warn, hold the box, and go on).
    pub strict: bool,
    /// No backend notes (the `info` record of `--backend auto`'s choice); warnings about
    /// unusable frames are always logged.
    pub quiet: bool,
}

/// Track `init` through a whole source. The first frame must decode; later unusable frames
/// are reported in `bad_frames` (and logged as warnings) and carry the last box with
/// `found = false`, unless `strict`.
pub fn run(
    cfg: &TrackerConfig,
    init: BBox,
    source: FrameSource,
    opts: RunOptions,
    progress: impl FnMut(usize),
) -> Result<RunResult> {
    match run_partial(cfg, init, source, opts, progress) {
        (res, None) => Ok(res),
        (_, Some(e)) => Err(e),
    }
}

/// [`run`], but what was tracked before an error is kept: the result so far and the error
/// (none if the run completed). With `strict`, the first unusable frame is that error; a
/// caller writes the boxes up to it.
pub fn run_partial(
    cfg: &TrackerConfig,
    init: BBox,
    mut source: FrameSource,
    opts: RunOptions,
    mut progress: impl FnMut(usize),
) -> (RunResult, Option<Error>) {
    let wall = Instant::now();
    let mut tracker = match evaluator::create(opts.backend, opts.quiet)
        .and_then(|eval| Tracker::with_evaluator(cfg.clone(), eval))
    {
        Ok(t) => t,
        Err(e) => return (RunResult::default(), Some(e)),
    };
    let mut res = RunResult {
        backend: tracker.backend_name().into(),
        adapter: tracker.adapter(),
        ..Default::default()
    };
    let size = match start(&mut tracker, &mut source, init, &mut res) {
        Ok(s) => s,
        Err(e) => return (res, Some(e)),
    };
    progress(1);
    while let Some(d) = source.next_frame() {
        if cancelled() {
            res.wall_secs = wall.elapsed().as_secs_f64();
            return (res, Some(Error::Interrupted));
        }
        res.decode_secs += d.decode_secs;
        let index = d.index;
        match d.into_frame(size) {
            Ok(f) => {
                let t = Instant::now();
                let tr = match tracker.update(&f) {
                    Ok(t) => t,
                    Err(e) => return (res, Some(e)),
                };
                res.update_secs += t.elapsed().as_secs_f64();
                res.tracks.push(tr);
            }
            Err(e) if !opts.strict => res.hold_bad_frame(&e),
            Err(e) => {
                res.wall_secs = wall.elapsed().as_secs_f64();
                return (res, Some(e));
            }
        }
        progress(index + 1);
    }
    res.wall_secs = wall.elapsed().as_secs_f64();
    (res, None)
}

/// One run of [`run_parallel`]: the configuration, the first frame's box, the frames.
pub struct Job<'a> {
    pub cfg: TrackerConfig,
    pub init: BBox,
    pub source: FrameSource<'a>,
}

/// Run `n` jobs on `threads` threads of the one work queue ([`crate::eval::queue::drain`]:
/// scoped, the caller's among them, all joined before this returns), each
/// job made by `job(k)` on the thread that runs it (so a disk source starts decoding only
/// when its run starts; a job that cannot be made is that job's error), `done(k, result)`
/// on the worker thread as each job `k` completes (e.g. to write its files at once, so
/// that a run killed later keeps them). The results come in job order. After [`cancel`]
/// no job starts and the unstarted ones are [`Error::Interrupted`].
pub fn run_parallel<'a>(
    n: usize,
    threads: usize,
    opts: RunOptions,
    job: impl Fn(usize) -> Result<Job<'a>> + Sync,
    done: impl Fn(usize, &Result<RunResult>) + Sync,
) -> Vec<Result<RunResult>> {
    let results = std::sync::Mutex::new(Vec::with_capacity(n));
    let threads = threads.clamp(1, n.max(1));
    crate::eval::queue::drain(0..n, threads, |k| {
        let r = if cancelled() {
            Err(Error::Interrupted)
        } else {
            job(k).and_then(|Job { cfg, init, source }| run(&cfg, init, source, opts, |_| {}))
        };
        done(k, &r);
        results.lock().expect("no panics while held").push((k, r));
    });
    let mut r = results.into_inner().expect("threads joined");
    r.sort_by_key(|(k, _)| *k);
    r.into_iter().map(|(_, r)| r).collect()
}

/// The first frame of a run: decode it, `init` the tracker on `init`, and record the first
/// track (the clipped box, found, the first frame's confidence), the decoding and init
/// times and the rule count in `res`. Returns the frame size every later frame must have.
/// The one start of the sequential runner and the GPU batch.
pub fn start(
    tracker: &mut Tracker,
    source: &mut FrameSource,
    init: BBox,
    res: &mut RunResult,
) -> Result<(u32, u32)> {
    let first = source.next_frame().ok_or(Error::EmptySequence)?;
    res.decode_secs += first.decode_secs;
    let f0 = first.frame?;
    let t = Instant::now();
    tracker.init(&f0, init)?;
    res.init_ms = t.elapsed().as_secs_f64() * 1e3;
    res.rules = tracker.model().rules.len();
    res.tracks.push(Track {
        bbox: init.clip_to(f0.width, f0.height),
        found: true,
        score: tracker.first_score(),
    });
    Ok((f0.width, f0.height))
}
