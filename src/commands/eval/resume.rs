//! Runs that survive being killed: every run's files are written as the run ends, each under
//! a temporary name renamed when complete (`<stem>.txt`, `<stem>.scores.csv`, then the
//! record `<stem>.run.json` last, which marks the run complete); `--resume` takes the runs
//! whose record is there instead of tracking them again; SIGINT stops the runs, keeps the
//! files already complete and says how to resume.

use super::protocol::RunSpec;
use crate::cli::Protocol;
use anyhow::{Context, Result, bail};
use llnf_track::eval::runner::{self, RunResult};
use std::io::Write;
use std::path::Path;

/// What a run was: a record is taken on `--resume` only for the same sequence, variant
/// (preset, clusterer, hue and `--set` overrides), seed and protocol run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub(super) struct Record {
    pub sequence: String,
    pub variant: String,
    pub seed: u64,
    /// A TRE or SRE run: which one, its start frame and first box (none for OPE: an OPE
    /// record has no `run` key).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub run: Option<ProtocolRun>,
}

/// The protocol run of a [`Record`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub(super) struct ProtocolRun {
    /// `tre07`, `sre03`.
    pub run: String,
    /// 0-based.
    pub start: usize,
    pub init: llnf_track::BBox,
}

impl Record {
    pub(super) fn of(sequence: &str, variant: &str, seed: u64, run: &RunSpec) -> Record {
        Record {
            sequence: sequence.to_string(),
            variant: variant.to_string(),
            seed,
            run: (run.protocol != Protocol::Ope).then(|| ProtocolRun {
                run: run.label(),
                start: run.start,
                init: run.init,
            }),
        }
    }
    /// `sequence / variant / seed N` (and the protocol run).
    fn describe(&self) -> String {
        let run = self.run.as_ref().map_or(String::new(), |r| {
            format!(" / {} from frame {}", r.run, r.start + 1)
        });
        format!(
            "{} / {} / seed {}{run}",
            self.sequence, self.variant, self.seed
        )
    }
}

/// The record file: what the run was and its whole result (boxes at full precision, the
/// timings), so a resumed eval scores and reports it as the run that wrote it.
#[derive(serde::Serialize, serde::Deserialize)]
struct RunFile {
    format: String,
    #[serde(flatten)]
    record: Record,
    result: RunResult,
}

const FORMAT: &str = "llnf-track run 1";

/// Write `bytes` to `path` atomically: a temporary file in the same folder, flushed to disk,
/// renamed over `path`. A kill at any moment leaves either the old file or the new one.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".tmp{}", std::process::id()));
    let tmp = std::path::PathBuf::from(tmp);
    let r = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if r.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    r.with_context(|| format!("{}: cannot write", path.display()))
}

/// A run's files in `dir` (boxes, scores, then its record).
pub(super) fn write(dir: &Path, stem: &str, record: &Record, res: &RunResult) -> Result<()> {
    let (mut boxes, mut scores) = (Vec::new(), Vec::new());
    llnf_track::eval::formats::write_tracks(&mut boxes, Some(&mut scores), &res.tracks)?;
    write_atomic(&dir.join(format!("{stem}.txt")), &boxes)?;
    write_atomic(&dir.join(format!("{stem}.scores.csv")), &scores)?;
    let file = RunFile {
        format: FORMAT.into(),
        record: record.clone(),
        result: res.clone(),
    };
    write_atomic(
        &dir.join(format!("{stem}.run.json")),
        &serde_json::to_vec(&file)?,
    )
}

/// The complete result of a run in `dir`, if its record is there. A record of another run
/// under the same name (another variant or seed, after flags changed) is a usage error: the
/// folder belongs to another eval.
pub(super) fn read(dir: &Path, stem: &str, record: &Record) -> Result<Option<RunResult>> {
    let p = dir.join(format!("{stem}.run.json"));
    let bytes = match std::fs::read(&p) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e).with_context(|| format!("{}: cannot read", p.display())),
    };
    let file: RunFile = match serde_json::from_slice(&bytes) {
        Ok(f) => f,
        // written by rename only, so never torn; unreadable means not ours: track again
        Err(e) => {
            eprintln!(
                "llnf-track: warning: --resume: {}: not a run record ({e}); tracking the run again",
                p.display()
            );
            return Ok(None);
        }
    };
    if file.format != FORMAT {
        bail!(
            "--resume: {}: written by another version ({:?}); use another --results folder",
            p.display(),
            file.format
        );
    }
    if file.record != *record {
        crate::usage!(
            "--resume: {} is the record of {}, not of {}: this --results folder belongs to another eval",
            p.display(),
            file.record.describe(),
            record.describe()
        );
    }
    Ok(Some(file.result))
}

/// Stop the runs on the first SIGINT (the files already written stay, none is left half
/// written); a second SIGINT exits at once. Returns whether a handler is in place.
pub(super) fn on_sigint(results: Option<&Path>) -> bool {
    let keep = results.map(|d| d.display().to_string());
    ctrlc::set_handler(move || {
        if runner::cancelled() {
            eprintln!("llnf-track: interrupted again: exiting now");
            std::process::exit(130);
        }
        runner::cancel();
        match &keep {
            Some(d) => eprintln!(
                "llnf-track: interrupted: stopping the runs; the complete ones stay in {d} (Ctrl-C again to exit at once)"
            ),
            None => eprintln!("llnf-track: interrupted: stopping the runs (Ctrl-C again to exit at once)"),
        }
    })
    .is_ok()
}

/// After an interruption: say how to go on; exit code 130 (as a shell reports SIGINT).
pub(super) fn interrupted(results: Option<&Path>, _handler: bool) -> i32 {
    match results {
        Some(d) => {
            let n = std::fs::read_dir(d)
                .map(|r| {
                    r.filter_map(|e| e.ok())
                        .filter(|e| e.file_name().to_string_lossy().ends_with(".run.json"))
                        .count()
                })
                .unwrap_or(0);
            eprintln!(
                "llnf-track: eval interrupted: {n} run(s) complete in {}; run the same command with --resume to continue",
                d.display()
            );
        }
        None => eprintln!(
            "llnf-track: eval interrupted: no --results folder, nothing kept; give --results DIR (then --resume after an interruption)"
        ),
    }
    130
}
