//! Command-line arguments (clap) and their conversion into validated configurations.

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::{Args, Parser, Subcommand};
use llnf_track::config::{Preset, TrackerConfig};
use llnf_track::eval::formats::Format;
use llnf_track::evaluator::Backend;
use llnf_track::features::HueMode;
use llnf_track::model::ClustererKind;
use std::path::PathBuf;

mod values;
pub use values::{Protocol, Seeds, parse_seeds};

/// A flag's value that cannot be used: exit code 2 (as clap's own parse errors), where a
/// problem with the input data exits 1.
#[derive(Debug)]
pub struct Usage(pub String);

impl std::fmt::Display for Usage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Usage {}

/// Return a [`Usage`] error from the enclosing function.
#[macro_export]
macro_rules! usage {
    ($($t:tt)*) => {
        return Err($crate::cli::Usage(format!($($t)*)).into())
    };
}

/// The clusterers' names and help.
const CLUSTERERS: &[(&str, &str)] = &[
    ("pso", "Particle swarm optimisation of eq. 6 (paper eq. 5)"),
    ("ga", "Genetic algorithm on eq. 6"),
    (
        "kmeans",
        "k-means (Lloyd, k-means++ seeding), the baseline the paper argues against",
    ),
];

/// The hue modes' names and help.
const HUES: &[(&str, &str)] = &[
    ("plain", "The paper's plain arithmetic mean of hue"),
    (
        "circular",
        "Mean of `(cos 2πh, sin 2πh)`, folded back to a hue",
    ),
];

/// The parser of a flag whose value is one of a library type's names: clap lists them with
/// their help (as for a `ValueEnum`), the library's `FromStr` makes the value.
fn choice<T>(values: &'static [(&'static str, &'static str)]) -> impl TypedValueParser<Value = T>
where
    T: std::str::FromStr + Clone + Send + Sync + 'static,
    T::Err: std::error::Error + Send + Sync + 'static,
{
    PossibleValuesParser::new(
        values
            .iter()
            .map(|&(name, help)| PossibleValue::new(name).help(help)),
    )
    .try_map(|s| s.parse::<T>())
}

#[derive(Parser, Debug)]
#[command(
    name = "llnf-track",
    version,
    about = "Single-object video tracker: evolutionary clustering + LLNF model + predictor swarm, on the CPU or any GPU (wgpu)"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Track the target through one sequence: a sequence folder (OTB, GOT-10k or BoBoT), a
    /// video file, a .y4m file, or `-` for a Y4M stream on stdin (a folder of sequences is
    /// for `eval`).
    Track(TrackArgs),
    /// Generate the synthetic set in memory, track every sequence, print the scores.
    Demo(DemoArgs),
    /// Write the synthetic set as OTB sequence folders.
    Synth(SynthArgs),
    /// Score the tracker on OTB sequences (or the built-in synthetic set), with ablations.
    Eval(EvalArgs),
    /// List every configuration field of a preset: its `--set` name, value, range, unit,
    /// and whether the value is the paper's, a resolution of what the paper leaves open, or
    /// an addition.
    Config(ConfigArgs),
    /// Serve the TraX v4 protocol (the VOT toolkit's) on stdin/stdout, or on the TCP port
    /// of `TRAX_SOCKET` (127.0.0.1): a tracker the toolkit starts as a child process.
    Trax(TraxArgs),
}

#[derive(Args, Debug)]
pub struct TraxArgs {
    /// Seed of every random draw (each (re-)initialisation starts from it).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub tracker: TrackerArgs,
}

#[derive(Args, Debug)]
pub struct ConfigArgs {
    /// The preset to list.
    #[arg(long, value_parser = preset_parser(), default_value_t = Preset::Default)]
    pub preset: Preset,
    /// Overrides, as for the other commands (checked the same way).
    #[arg(long = "set", value_name = "FIELD=VALUE")]
    pub set: Vec<String>,
    /// Print JSON (`{"preset", "fields": [{"name", "stage", "value", "range", "unit",
    /// "origin", "help"}]}`) instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The flags every command that runs the tracker shares (`track`, `demo`, `trax`, `eval`):
/// the evaluator, the overrides and the logger's level.
#[derive(Args, Debug, Clone)]
pub struct SharedArgs {
    /// Evaluator of the hot path: a GPU when there is one (auto), the CPU, or any GPU.
    #[arg(long, value_parser = backend_parser(), default_value_t = Backend::Auto)]
    pub backend: Backend,
    /// Override one field of the configuration (of every variant, for `eval`), e.g.
    /// `--set threshold=0.7` (repeatable); `llnf-track config` lists every field with its
    /// range and unit.
    #[arg(long = "set", value_name = "FIELD=VALUE")]
    pub set: Vec<String>,
    /// Quiet: no progress, no backend notes (warnings and errors still print).
    #[arg(long, short)]
    pub quiet: bool,
    /// Verbose: also the library's debug notes (GPU adapter and buffers, batches).
    #[arg(long, short, conflicts_with = "quiet")]
    pub verbose: bool,
}

impl SharedArgs {
    /// The logger's level: `-q` notes off (warnings and errors print), `-v` debug notes on,
    /// else notes (`info`).
    pub fn log_level(&self) -> log::LevelFilter {
        match (self.quiet, self.verbose) {
            (true, _) => log::LevelFilter::Warn,
            (false, true) => log::LevelFilter::Debug,
            (false, false) => log::LevelFilter::Info,
        }
    }
}

/// Options of every command that runs one tracker configuration.
#[derive(Args, Debug, Clone)]
pub struct TrackerArgs {
    /// Clusterer of the first frame's samples (default: the preset's).
    #[arg(long, value_parser = choice::<ClustererKind>(CLUSTERERS))]
    pub clusterer: Option<ClustererKind>,
    /// Hue averaging of the features (default: the preset's).
    #[arg(long, value_parser = choice::<HueMode>(HUES))]
    pub hue: Option<HueMode>,
    /// Parameter set: the paper as written, or the product's tuned default.
    #[arg(long, value_parser = preset_parser(), default_value_t = Preset::Default)]
    pub preset: Preset,
    #[command(flatten)]
    pub shared: SharedArgs,
}

#[derive(Args, Debug)]
pub struct TrackArgs {
    /// The input: a sequence folder (OTB: img/ with .jpg/.png frames sorted by name and
    /// groundtruth_rect.txt; GOT-10k; BoBoT), a video file (decoded by ffmpeg), a .y4m
    /// file, or `-` for a Y4M stream on stdin. A folder of sequences is for `eval`.
    #[arg(value_name = "INPUT")]
    pub seq_dir: PathBuf,
    /// Initial box x,y,w,h (OTB 1-based pixels); default: the first ground-truth line.
    #[arg(long, value_name = "x,y,w,h", allow_hyphen_values = true)]
    pub init: Option<String>,
    /// Write one x,y,w,h line per frame here (default: stdout). Found/score go to
    /// FILE's stem + ".scores.csv" next to it. Missing folders of the path are created.
    #[arg(long, short)]
    pub output: Option<PathBuf>,
    /// Write per-frame `frame,found,score` here (default: next to --output). Missing
    /// folders of the path are created.
    #[arg(long)]
    pub scores: Option<PathBuf>,
    /// Write run statistics (frames, backend, adapter, init_ms, tracker_fps, decode_fps, e2e_fps) as JSON.
    /// Missing folders of the path are created.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// Seed of every random draw.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write every frame with our box (green; red when lost) and the ground truth (yellow)
    /// as DIR/NNNN.png, plus DIR/contact_sheet.png.
    #[arg(long, value_name = "DIR")]
    pub render: Option<PathBuf>,
    /// Annotation format of the folder (default: detected from its files).
    #[arg(long, value_parser = format_parser())]
    pub format: Option<Format>,
    /// Stop at the first corrupt or mis-sized frame instead of warning and holding the box.
    #[arg(long)]
    pub strict: bool,
    /// Track many targets in one pass: FILE has one `id,frame,x,y,w,h` line per target
    /// (frame 1-based, box in OTB 1-based pixels, `#` comments). Each target starts on its
    /// frame with its own tracker and seed (derived from --seed and the id); the output is
    /// MOTChallenge CSV `frame,id,x,y,w,h,conf,-1,-1,-1`, and --scores gets
    /// `frame,id,found,score`.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["init", "render"])]
    pub targets: Option<PathBuf>,
    /// With --targets: CPU threads the targets are spread over (default: the number of
    /// cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    #[command(flatten)]
    pub tracker: TrackerArgs,
}

#[derive(Args, Debug)]
pub struct DemoArgs {
    /// One scenario, or all.
    #[arg(long, default_value = "all")]
    pub scenario: String,
    /// Seed of the generator and the tracker.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[command(flatten)]
    pub tracker: TrackerArgs,
}

#[derive(Args, Debug)]
pub struct SynthArgs {
    /// Output folder; one OTB sequence folder per scenario is written in it.
    #[arg(long)]
    pub out: PathBuf,
    /// One scenario, or all.
    #[arg(long, default_value = "all")]
    pub scenario: String,
    /// Seed of the generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// OTB sequence folders, or folders of them. May be empty with --synth.
    pub inputs: Vec<PathBuf>,
    /// Write report.md with tables, success/precision plots and per-frame overlap plots here.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Other trackers' results in the same tables and plots: NAME=DIR with DIR/<sequence>.txt
    /// (OTB boxes, 1-based), e.g. results of OpenCV trackers (repeatable).
    #[arg(long, value_name = "NAME=DIR")]
    pub compare: Vec<String>,
    /// Write a contact sheet per run (12 labelled frames with our box and the ground truth):
    /// DIR/<sequence>.png for one variant and seed, else
    /// DIR/<sequence>.<variant>.seed<N>.png; and every frame of the first variant's first
    /// seed as DIR/<sequence>/NNNN.png.
    #[arg(long, value_name = "DIR")]
    pub render: Option<PathBuf>,
    /// Annotation format of the sequences (default: detected per folder).
    #[arg(long, value_parser = format_parser())]
    pub format: Option<Format>,
    /// Also evaluate the built-in synthetic set (generated in memory with the run's seed).
    #[arg(long)]
    pub synth: bool,
    /// Generate the synthetic set with this seed for every run instead of each run's own
    /// (its sequences are then named `synth-<scene>-scene<N>`), so that a `--seed` range
    /// varies the tracker's random draws alone, on the same scenes.
    #[arg(long, value_name = "N", requires = "synth")]
    pub synth_seed: Option<u64>,
    /// Presets to compare, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "default", value_parser = preset_parser())]
    pub preset: Vec<Preset>,
    /// Clusterers to compare, comma-separated (default: each preset's).
    #[arg(long, value_delimiter = ',', value_parser = choice::<ClustererKind>(CLUSTERERS))]
    pub clusterer: Vec<ClustererKind>,
    /// Hue variants to compare, comma-separated (default: each preset's).
    #[arg(long, value_delimiter = ',', value_parser = choice::<HueMode>(HUES))]
    pub hue: Vec<HueMode>,
    /// Seeds: a comma-separated list of seeds and ranges, e.g. `0-9` or `0-2,5`; several
    /// give each sequence's mean and its [min-max] over seeds.
    #[arg(long, value_name = "SEEDS", default_value = "0", value_parser = parse_seeds)]
    pub seed: Seeds,
    /// Evaluation protocols, comma-separated (OTB: Wu, Lim, Yang, CVPR 2013): `ope` one
    /// pass from the ground-truth box; `tre` 20 runs from the start frames of OTB's
    /// splitSeqTRE.m (spread over the frames with a ground-truth box, the last leaving 20
    /// frames), each from that frame's ground truth to the end, a sequence's score pooled
    /// over the frames of all 20; `sre` 12 runs from the first
    /// frame with the box perturbed as OTB's toolkit does: moved left, right, up, down by
    /// ceil(10 %) of its width/height, one corner (top-left, top-right, bottom-left,
    /// bottom-right) moved out by 10 % with the opposite corner fixed, or scaled to 0.8,
    /// 0.9, 1.1, 1.2 about its centre, rounded to whole pixels, a sequence's score pooled
    /// over the 12. Each run's files: `<stem>.tre07.txt`, `<stem>.sre03.txt` (OPE's
    /// unchanged). docs/protocols.md says what was chosen where OTB leaves it open.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "ope")]
    pub protocol: Vec<Protocol>,
    /// Write the scores as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write our boxes as DIR/<sequence>.txt (OTB format) and DIR/<sequence>.scores.csv,
    /// and the run's record DIR/<sequence>.run.json (every file written under a temporary
    /// name and renamed when complete, as each run ends).
    #[arg(long)]
    pub results: Option<PathBuf>,
    /// With --results DIR: skip the runs whose complete results are in DIR (an earlier
    /// run of the same command that was killed or interrupted), scoring them from there.
    #[arg(long)]
    pub resume: bool,
    /// On a GPU, do not run the sequences in lockstep GPU batches (one dispatch per frame
    /// step for all of them); run them one by one instead.
    #[arg(long)]
    pub no_batch: bool,
    /// Sequences per GPU batch.
    #[arg(long, default_value_t = 64)]
    pub batch_size: usize,
    /// Only the sequences of shard K of N (1-based), chosen by a hash of each sequence's
    /// name: every machine of a job array runs `--shard $K/$N` over the same corpus.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Do not track: score the `--results` folders of earlier runs (e.g. one per shard)
    /// for the given sequences, and write one JSON/report over all of them (repeatable).
    #[arg(long, value_name = "DIR")]
    pub merge: Vec<PathBuf>,
    /// Sequences tracked in parallel on the CPU (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    #[command(flatten)]
    pub shared: SharedArgs,
}

impl Cli {
    /// The logger's level for this command: its [`SharedArgs::log_level`], notes (`info`)
    /// for the commands that do not run the tracker.
    pub fn log_level(&self) -> log::LevelFilter {
        self.command
            .shared()
            .map_or(log::LevelFilter::Info, SharedArgs::log_level)
    }
}

impl Command {
    /// The shared flags of a command that runs the tracker.
    pub fn shared(&self) -> Option<&SharedArgs> {
        match self {
            Command::Track(a) => Some(&a.tracker.shared),
            Command::Demo(a) => Some(&a.tracker.shared),
            Command::Trax(a) => Some(&a.tracker.shared),
            Command::Eval(a) => Some(&a.shared),
            Command::Synth(_) | Command::Config(_) => None,
        }
    }
}

/// `--backend`: the library's [`Backend`] names (its `FromStr`), with their help.
fn backend_parser() -> impl clap::builder::TypedValueParser<Value = Backend> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
    PossibleValuesParser::new(Backend::ALL.map(|b| {
        PossibleValue::new(b.name()).help(match b {
            Backend::Auto => "A GPU when one is there, else the CPU (says why on stderr)",
            Backend::Cpu => "The CPU reference evaluator",
            Backend::Gpu => "Any wgpu adapter (lavapipe included); an error when none exists",
        })
    }))
    .map(|s| s.parse::<Backend>().expect("one of the possible values"))
}

/// `--preset`: the library's [`Preset`] names (its `FromStr`), with their help.
fn preset_parser() -> impl clap::builder::TypedValueParser<Value = Preset> {
    PossibleValuesParser::new(Preset::ALL.map(|p| PossibleValue::new(p.name()).help(p.about())))
        .try_map(|s| s.parse::<Preset>())
}

/// `--format`: the library's [`Format`] names (its `FromStr`).
fn format_parser() -> impl clap::builder::TypedValueParser<Value = Format> {
    use clap::builder::{PossibleValuesParser, TypedValueParser};
    PossibleValuesParser::new(Format::ALL.map(Format::name))
        .map(|s| s.parse::<Format>().expect("one of the possible values"))
}

impl TrackerArgs {
    /// The tracker configuration these flags select.
    pub fn config(&self, seed: u64) -> anyhow::Result<TrackerConfig> {
        let mut cfg = TrackerConfig::preset(self.preset);
        no_seed_set(&self.shared.set)?;
        apply_sets(&mut cfg, &self.shared.set)?;
        cfg.seed = seed;
        if let Some(c) = self.clusterer {
            cfg.clustering.clusterer = c;
        }
        if let Some(h) = self.hue {
            cfg.features.hue = h;
        }
        cfg.validate()?;
        Ok(cfg)
    }
}

/// A `--set seed=…` on a command with `--seed`: a usage error, not an override that
/// `--seed` (default 0) would silently undo.
pub fn no_seed_set(sets: &[String]) -> anyhow::Result<()> {
    if let Some(s) = sets
        .iter()
        .find(|s| s.split_once('=').is_some_and(|(k, _)| k.trim() == "seed"))
    {
        crate::usage!("--set {s}: the seed is the --seed flag here (e.g. --seed 3)");
    }
    Ok(())
}

/// Apply `--set FIELD=VALUE` overrides.
pub fn apply_sets(cfg: &mut TrackerConfig, sets: &[String]) -> anyhow::Result<()> {
    for s in sets {
        let Some((k, v)) = s.split_once('=') else {
            return Err(llnf_track::Error::Config(format!(
                "--set {s:?}: expected FIELD=VALUE (`llnf-track config` lists the fields)"
            ))
            .into());
        };
        cfg.set(k.trim(), v)?;
    }
    Ok(())
}

/// Parse `x,y,w,h` (OTB 1-based) from `--init`.
pub fn parse_init(s: &str) -> anyhow::Result<llnf_track::BBox> {
    match llnf_track::eval::formats::parse_box_line(s) {
        Ok(Some(b)) => Ok(b),
        Ok(None) => crate::usage!("--init {s:?}: the box is empty (NaN or zero size)"),
        Err(e) => crate::usage!("--init {s:?}: {e}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn library_names_are_the_flag_values_and_q_v_set_the_level() {
        let parse = |args: &[&str]| Cli::try_parse_from(args.iter().copied());
        for b in Backend::ALL {
            let c = parse(&["llnf-track", "track", "s", "--backend", b.name()]).unwrap();
            let Command::Track(a) = &c.command else {
                panic!("track")
            };
            assert_eq!(a.tracker.shared.backend, b);
            assert_eq!(c.log_level(), log::LevelFilter::Info);
        }
        for f in Format::ALL {
            let c = parse(&["llnf-track", "eval", "s", "--format", f.name(), "-v"]).unwrap();
            let Command::Eval(a) = &c.command else {
                panic!("eval")
            };
            assert_eq!(a.format, Some(f));
            assert_eq!(c.log_level(), log::LevelFilter::Debug);
        }
        let c = parse(&["llnf-track", "track", "s", "-q"]).unwrap();
        assert_eq!(c.log_level(), log::LevelFilter::Warn);
        assert!(parse(&["llnf-track", "track", "s", "--backend", "tpu"]).is_err());
        assert!(parse(&["llnf-track", "track", "s", "-q", "-v"]).is_err());
    }

    #[test]
    fn seeds_are_lists_and_ranges() {
        let p = |s: &str| parse_seeds(s).map(|v| v.0);
        assert_eq!(p("0-2"), Ok(vec![0, 1, 2]));
        assert_eq!(p("0-2"), p("0,1,2"));
        assert_eq!(p("0-2,5"), Ok(vec![0, 1, 2, 5]));
        assert_eq!(p(" 7 "), Ok(vec![7]));
        assert_eq!(p("3-3"), Ok(vec![3]));
        assert!(p("5-2").unwrap_err().contains("backwards"));
        assert!(p("0-2,1").unwrap_err().contains("seed 1 is given twice"));
        assert!(p("x").unwrap_err().contains("\"x\" is not a seed"));
        assert!(p("-1").is_err());
        assert!(p("1,").is_err());
        assert!(p("0-99999999999").unwrap_err().contains("more than"));
    }
}
