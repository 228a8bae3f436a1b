//! The subcommands, one file each (`track`, `eval`, `demo` and `synth`, `config`, `trax`), and the
//! output helpers they share. Each returns the exit code, or an error for `main` to print.

mod config;
mod demo;
mod eval;
mod targets;
mod track;
mod trax;

use crate::cli::{Cli, Command};
use anyhow::{Context, Result};
use llnf_track::eval::metrics::Scores;
use llnf_track::eval::runner::RunResult;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

pub fn run(cli: Cli) -> Result<i32> {
    match cli.command {
        Command::Track(a) => track::track(a),
        Command::Demo(a) => demo::demo(a),
        Command::Synth(a) => demo::synth_cmd(a),
        Command::Eval(a) => eval::eval(a),
        Command::Config(a) => config::config_cmd(a),
        Command::Trax(a) => trax::trax(a),
    }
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
