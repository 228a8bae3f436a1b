//! The subcommands, one file each (`track`, `eval`, `demo` and `synth`, `config`, `trax`), and the
//! output helpers they share. Each returns the exit code, or an error for `main` to print.

/// `println!` that returns a write error instead of panicking: a closed stdout (`… | head`)
/// goes up to `main`, which ends quietly.
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        anyhow::Context::context(writeln!(std::io::stdout(), $($t)*), "cannot write to stdout")?
    }};
}

mod config;
mod demo;
mod eval;
mod targets;
mod track;
mod trax;

use crate::cli::{Cli, Command, TrackArgs};
use anyhow::{Context, Result, bail};
use llnf_track::eval::formats::Sequence;
use llnf_track::eval::metrics::Scores;
use llnf_track::eval::runner::{self, FrameSource, RunResult};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

pub fn run(cli: Cli) -> Result<i32> {
    match cli.command {
        Command::Track(a) if a.targets.is_some() => targets::track_targets(a),
        Command::Track(a) => track::track(a),
        Command::Demo(a) => demo::demo(a),
        Command::Synth(a) => demo::synth_cmd(a),
        Command::Eval(a) => eval::eval(a),
        Command::Config(a) => config::config_cmd(a),
        Command::Trax(a) => trax::trax(a),
    }
}
/// The sequence of `track`'s input (a folder, a Y4M file or stream, a video file) and its
/// frame source ([`runner::open_input`]), with the ground truth's shortfall warned about.
/// The first mistakes get an answer that says what to do: a path that is not there (and,
/// for a video name, that it is read as a video file), a folder of sequences (`eval`).
fn open_input(a: &TrackArgs) -> Result<(Sequence, FrameSource<'static>)> {
    check_track_input(&a.seq_dir)?;
    let (seq, source) = runner::open_input(&a.seq_dir, a.format)?;
    if let Some(w) = llnf_track::eval::formats::groundtruth_shortfall(&seq) {
        eprintln!("llnf-track: warning: {w}");
    }
    Ok((seq, source))
}

/// `track`'s input before it is opened: there, and one sequence rather than a folder of them.
fn check_track_input(p: &Path) -> Result<()> {
    use llnf_track::eval::formats::detect;
    use llnf_track::eval::video::VIDEO_EXTENSIONS;
    if p.as_os_str() == "-" {
        return Ok(());
    }
    if !p.exists() {
        let ext = p.extension().map(|e| e.to_string_lossy().to_lowercase());
        let taken = match ext.as_deref() {
            Some("y4m") => " (a name ending in .y4m is read as a Y4M file)".to_string(),
            Some(e) if VIDEO_EXTENSIONS.contains(&e) => {
                format!(" (a name ending in .{e} is taken as a video file, decoded by ffmpeg)")
            }
            _ => " (expected a sequence folder, a video file, a .y4m file or `-`)".to_string(),
        };
        bail!("no such file or folder: {}{taken}", p.display());
    }
    if p.is_dir() && detect(p).is_none() && llnf_track::frame::list_frames(p).is_err() {
        let mut subs: Vec<String> = std::fs::read_dir(p)
            .map(|rd| {
                rd.filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|q| q.is_dir() && detect(q).is_some())
                    .filter_map(|q| q.file_name().map(|n| n.to_string_lossy().into_owned()))
                    .collect()
            })
            .unwrap_or_default();
        if !subs.is_empty() {
            subs.sort();
            let n = subs.len();
            let more = if n > 3 { ", …" } else { "" };
            subs.truncate(3);
            bail!(
                "{}: a folder of {n} sequences ({}{more}), not one sequence: `track` follows one target in one sequence; `llnf-track eval {}` runs them all",
                p.display(),
                subs.join(", "),
                p.display()
            );
        }
    }
    Ok(())
}

/// Worker threads: `--jobs N`, or the number of cores.
fn threads(jobs: Option<usize>) -> usize {
    jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1)
}

/// Create (truncate) a file for writing, failing early with the path in the message.
/// Missing parent folders are created (as `--render` and `--report` create theirs).
fn create(path: &Path) -> Result<std::fs::File> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("{}: cannot create its folder", path.display()))?;
    }
    std::fs::File::create(path).with_context(|| format!("{}: cannot write", path.display()))
}

/// The output files of `track`: boxes (`-o`, else stdout), scores (`--scores`, else next to
/// a regular `-o` file — not `/dev/null.scores.csv`), stats (`--stats`), all opened (and so
/// checked) before anything is tracked.
struct Outputs {
    boxes: Option<std::fs::File>,
    scores: Option<std::fs::File>,
    stats: Option<std::fs::File>,
    paths: Vec<PathBuf>,
}

impl Outputs {
    fn open(a: &crate::cli::TrackArgs) -> Result<Outputs> {
        let regular = |p: &Path| std::fs::metadata(p).map_or(true, |m| m.is_file());
        let scores_p = a
            .scores
            .clone()
            .or_else(|| a.output.as_deref().filter(|p| regular(p)).map(scores_path));
        let paths = [a.output.clone(), scores_p.clone(), a.stats.clone()]
            .into_iter()
            .flatten()
            .filter(|p| regular(p))
            .collect();
        Ok(Outputs {
            boxes: a.output.as_deref().map(create).transpose()?,
            scores: scores_p.as_deref().map(create).transpose()?,
            stats: a.stats.as_deref().map(create).transpose()?,
            paths,
        })
    }

    /// Nothing was tracked (no GPU, an unusable first frame or box): remove the files again,
    /// so no empty output is left behind.
    fn discard(self) {
        let paths = self.paths;
        drop((self.boxes, self.scores, self.stats));
        for p in paths {
            let _ = std::fs::remove_file(p);
        }
    }
}

fn scores_path(output: &Path) -> PathBuf {
    let stem = output
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "track".into());
    output.with_file_name(format!("{stem}.scores.csv"))
}

fn write_tracks(
    boxes: &mut dyn Write,
    scores: Option<&mut dyn Write>,
    res: &RunResult,
) -> std::io::Result<()> {
    llnf_track::eval::formats::write_tracks(boxes, scores, &res.tracks)
}

/// A progress bar on stderr (indicatif): hidden when stderr is not a terminal or `quiet`.
fn progress_bar(label: &str, total: usize, unit: &str, quiet: bool) -> indicatif::ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let pb = if total > 0 {
        indicatif::ProgressBar::new(total as u64)
    } else {
        indicatif::ProgressBar::new_spinner()
    };
    let template = if total > 0 {
        format!("{{prefix}} [{{bar:30}}] {{pos}}/{{len}} {unit} ({{per_sec}}, eta {{eta}})")
    } else {
        format!("{{prefix}} {{pos}} {unit} ({{per_sec}})")
    };
    if let Ok(style) = indicatif::ProgressStyle::with_template(&template) {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_prefix(label.to_string());
    pb
}

fn progress_printer(label: String, total: usize, quiet: bool) -> impl FnMut(usize) {
    let pb = progress_bar(&label, total, "frames", quiet);
    move |i| {
        pb.set_position(i as u64);
        if total > 0 && i >= total {
            pb.finish_and_clear();
        }
    }
}

fn mean_scores(v: &[Scores]) -> Scores {
    let n = v.len().max(1) as f64;
    Scores {
        mean_iou: v.iter().map(|s| s.mean_iou).sum::<f64>() / n,
        auc: v.iter().map(|s| s.auc).sum::<f64>() / n,
        precision_20px: v.iter().map(|s| s.precision_20px).sum::<f64>() / n,
        failures: v.iter().map(|s| s.failures).sum(),
        bobot: v.iter().map(|s| s.bobot).sum::<f64>() / n,
        visible: v.iter().map(|s| s.visible).sum(),
        lost_recall: llnf_track::eval::metrics::mean_defined(v.iter().map(|s| s.lost_recall)),
        false_lost: llnf_track::eval::metrics::mean_defined(v.iter().map(|s| s.false_lost)),
    }
}
