//! `eval`'s flags as one validated value: [`EvalPlan::new`] checks every flag before a
//! sequence is read or tracked, and the steps (`inputs`, `run`, `summary`, `report`,
//! `resume`) take the plan, never the raw flags. A new flag is its declaration in
//! `cli.rs`, its field (and check) here, and the step that uses it.

use super::inputs::parse_shard;
use crate::cli::{EvalArgs, Protocol, apply_sets, no_seed_set};
use anyhow::Result;
use llnf_track::config::TrackerConfig;
use llnf_track::eval::formats::Format;
use llnf_track::evaluator::Backend;
use std::path::{Path, PathBuf};

/// One configuration an eval compares: a preset × clusterer × hue, with the `--set`
/// overrides applied; `name` is also part of its results' file names.
pub(super) struct Variant {
    pub name: String,
    pub cfg: TrackerConfig,
}

/// Where the sequences come from.
pub(super) struct Sources {
    /// Sequence folders, folders of them, annotated video files.
    pub inputs: Vec<PathBuf>,
    /// `--format`: the annotation format (else detected per folder).
    pub format: Option<Format>,
    /// `--synth`: the synthetic set too; `Some(Some(n))` generated with seed `n` for every
    /// run (`--synth-seed`), `Some(None)` with each run's own seed.
    pub synth: Option<Option<u64>>,
    /// `--shard K/N`, 1-based.
    pub shard: Option<(u64, u64)>,
}

/// What is written, besides the console tables.
pub(super) struct Outputs {
    pub json: Option<PathBuf>,
    /// `--results DIR`: every run's files, as it ends.
    pub results: Option<PathBuf>,
    /// `--report DIR` and the `--compare NAME=DIR` trackers in it.
    pub report: Option<PathBuf>,
    pub compare: Vec<(String, PathBuf)>,
    /// `--render DIR`: contact sheets and frames of the OPE runs.
    pub render: Option<PathBuf>,
}

/// How the runs are made.
pub(super) enum Mode {
    /// Track every run (`resume`: not those complete in `--results`).
    Track {
        backend: Backend,
        /// Runs per GPU batch; `None` (`--no-batch`): one by one.
        batch: Option<usize>,
        resume: bool,
    },
    /// `--merge DIR…`: score the result folders of earlier runs.
    Merge(Vec<PathBuf>),
}

/// `eval`'s flags, checked.
pub(super) struct EvalPlan {
    pub sources: Sources,
    /// `--seed`: the runs of every sequence, in the given order.
    pub seeds: Vec<u64>,
    pub variants: Vec<Variant>,
    /// `--protocol`, each once, in the order OPE, TRE, SRE.
    pub protocols: Vec<Protocol>,
    /// `--set`, as given (for the JSON).
    pub set: Vec<String>,
    pub mode: Mode,
    /// `--jobs`: CPU threads of the runs.
    pub threads: usize,
    pub outputs: Outputs,
    pub quiet: bool,
}

impl EvalPlan {
    /// The plan of `a`, or the usage error of its first unusable flag.
    pub(super) fn new(a: EvalArgs) -> Result<EvalPlan> {
        if a.inputs.is_empty() && !a.synth {
            crate::usage!(
                "give OTB sequence folders (or folders of them), or --synth for the built-in synthetic set"
            );
        }
        let variants = variants(&a)?;
        let shard = a.shard.as_deref().map(parse_shard).transpose()?;
        let compare = compare(&a.compare)?;
        if a.resume && a.results.is_none() {
            crate::usage!(
                "--resume continues from the files of --results DIR: give --results DIR too"
            );
        }
        if a.resume && !a.merge.is_empty() {
            crate::usage!("--resume is for runs that track; --merge only scores folders");
        }
        if !compare.is_empty() && a.report.is_none() {
            crate::usage!("--compare puts other trackers into the report: give --report DIR too");
        }
        let mut protocols = a.protocol.clone();
        protocols.sort();
        protocols.dedup();
        if !compare.is_empty() && !protocols.contains(&Protocol::Ope) {
            crate::usage!(
                "--compare folders hold other trackers' one-pass (OPE) results: add ope to --protocol"
            );
        }
        let mode = if a.merge.is_empty() {
            Mode::Track {
                backend: a.shared.backend,
                batch: (!a.no_batch).then_some(a.batch_size),
                resume: a.resume,
            }
        } else {
            Mode::Merge(a.merge)
        };
        Ok(EvalPlan {
            sources: Sources {
                inputs: a.inputs,
                format: a.format,
                synth: a.synth.then_some(a.synth_seed),
                shard,
            },
            seeds: a.seed.0,
            variants,
            protocols,
            set: a.shared.set,
            mode,
            threads: super::super::threads(a.jobs),
            outputs: Outputs {
                json: a.json,
                results: a.results,
                report: a.report,
                compare,
                render: a.render,
            },
            quiet: a.shared.quiet,
        })
    }
}

/// Every preset × clusterer × hue of the flags, with `--set` applied and validated.
fn variants(a: &EvalArgs) -> Result<Vec<Variant>> {
    let set = &a.shared.set;
    no_seed_set(set)?;
    let mut variants = Vec::new();
    for &p in &a.preset {
        let base = TrackerConfig::preset(p);
        let clus = if a.clusterer.is_empty() {
            vec![base.clustering.clusterer]
        } else {
            a.clusterer.clone()
        };
        let hues = if a.hue.is_empty() {
            vec![base.features.hue]
        } else {
            a.hue.clone()
        };
        for &c in &clus {
            for &h in &hues {
                let mut cfg = base.clone();
                cfg.clustering.clusterer = c;
                cfg.features.hue = h;
                apply_sets(&mut cfg, set)?;
                cfg.validate()?;
                // the overrides are part of the variant's name (and of its results' file names)
                let mut name = format!("{p}/{c}/{h:?}").to_lowercase();
                if !set.is_empty() {
                    name += &format!("+{}", set.join("+"));
                }
                variants.push(Variant { name, cfg });
            }
        }
    }
    Ok(variants)
}

/// `--compare NAME=DIR`, each DIR a folder.
fn compare(flags: &[String]) -> Result<Vec<(String, PathBuf)>> {
    let mut compare = Vec::new();
    for c in flags {
        let Some((name, dir)) = c
            .split_once('=')
            .filter(|(n, d)| !n.is_empty() && !d.is_empty())
        else {
            crate::usage!(
                "--compare {c:?}: expected NAME=DIR (a folder of <sequence>.txt results)"
            );
        };
        if !Path::new(dir).is_dir() {
            crate::usage!("--compare {c:?}: {dir} is not a folder");
        }
        compare.push((name.to_string(), PathBuf::from(dir)));
    }
    Ok(compare)
}
