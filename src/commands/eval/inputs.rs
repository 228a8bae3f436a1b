//! `eval`'s inputs: the sequences under the given paths (sequence folders, folders of them,
//! annotated video files), their data, `--shard`'s split and `--merge`'s result folders.

use anyhow::{Context, Result, bail};
use llnf_track::eval::formats::{Format, Sequence, detect};
use llnf_track::eval::runner::RunResult;
use llnf_track::frame::Frame;
use llnf_track::geometry::BBox;
use std::path::{Path, PathBuf};

/// `K/N` of `--shard` (1 ≤ K ≤ N).
pub(super) fn parse_shard(s: &str) -> Result<(u64, u64)> {
    let bad = || {
        anyhow::Error::new(crate::cli::Usage(format!(
            "--shard {s:?}: expected K/N with 1 <= K <= N, e.g. 2/8"
        )))
    };
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (u64, u64) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || k == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// The shard (0-based) of a sequence: a hash of its name modulo N, so the split depends
/// only on the names (not on the order or the other sequences of the corpus). FNV-1a, then
/// MurmurHash3's 64-bit finaliser: FNV-1a's low bits depend only on the low bits of the
/// bytes (its parity is that of the bytes' sum), so `% 2` alone put all four of
/// `../shared/data/otb`'s clips in the same shard.
pub(super) fn shard_of(name: &str, n: u64) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    fmix64(h) % n
}

/// MurmurHash3's 64-bit finaliser: every input bit reaches every output bit.
fn fmix64(mut h: u64) -> u64 {
    h ^= h >> 33;
    h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
    h ^= h >> 33;
    h = h.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
    h ^ (h >> 33)
}

/// A run's results from the first `--merge` folder that has them: its record
/// `<stem>.run.json` (written by `--results`: boxes at full precision and the timings, so the
/// merged figures are the single run's), else `<stem>.txt` (found/score from
/// `<stem>.scores.csv` when present; another tool's results, without timings).
pub(super) fn read_results(
    dirs: &[PathBuf],
    stem: &str,
    record: &super::resume::Record,
) -> std::result::Result<RunResult, String> {
    for d in dirs {
        if let Some(r) = super::resume::read(d, stem, record).map_err(|e| format!("{e:#}"))? {
            return Ok(r);
        }
        let p = d.join(format!("{stem}.txt"));
        if !p.is_file() {
            continue;
        }
        let sp = d.join(format!("{stem}.scores.csv"));
        let tracks =
            llnf_track::eval::formats::read_tracks(&p, sp.is_file().then_some(sp.as_path()))
                .map_err(|e| e.to_string())?;
        return Ok(RunResult {
            tracks,
            backend: "merged".into(),
            ..Default::default()
        });
    }
    Err(format!("{stem}: no {stem}.txt in any --merge folder"))
}

/// Every sequence folder under the inputs: a folder with img/ (or ground truth) is one,
/// else each such subfolder is one.
pub(super) fn collect_sequences(inputs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    use llnf_track::eval::video::is_video;
    // a video file counts when its annotation <name>.txt lies beside it
    let annotated = |q: &Path| is_video(q) && q.with_extension("txt").is_file();
    let mut out = Vec::new();
    for p in inputs {
        if is_video(p) {
            if !annotated(p) {
                bail!(
                    "{}: no annotation {} beside it (OTB boxes x,y,w,h, 1-based, one line per frame)",
                    p.display(),
                    p.with_extension("txt").display()
                );
            }
            out.push(p.clone());
            continue;
        }
        if !p.is_dir() {
            bail!("{}: no such folder", p.display());
        }
        let entries: Vec<PathBuf> = std::fs::read_dir(p)
            .with_context(|| format!("{}: cannot list", p.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        // a folder of annotated videos is not a BoBoT sequence: its `<name>.txt` lines
        // (`x,y,w,h`) read as a BoBoT header to `detect`
        let videos = entries.iter().any(|q| annotated(q));
        if detect(p).is_some_and(|f| !(videos && f == Format::Bobot)) {
            out.push(p.clone());
            continue;
        }
        let mut subs: Vec<PathBuf> = entries
            .into_iter()
            .filter(|q| (q.is_dir() && detect(q).is_some()) || annotated(q))
            .collect();
        subs.sort();
        if subs.is_empty() {
            bail!(
                "{}: neither an OTB sequence (img/) nor a folder of them (or of video files with an annotation <name>.txt each)",
                p.display()
            );
        }
        out.extend(subs);
    }
    Ok(out)
}

pub(super) enum Data {
    Disk(Sequence),
    /// A video file (`dir` is its path) with its annotation, decoded by ffmpeg per run.
    Video(Sequence),
    Memory(String, Vec<Frame>, Vec<Option<BBox>>),
}

impl Data {
    pub(super) fn name(&self) -> &str {
        match self {
            Data::Disk(s) | Data::Video(s) => &s.name,
            Data::Memory(n, ..) => n,
        }
    }
    pub(super) fn groundtruth(&self) -> &[Option<BBox>] {
        match self {
            Data::Disk(s) | Data::Video(s) => &s.groundtruth,
            Data::Memory(_, _, g) => g,
        }
    }
}

/// The data of an eval: every (seed, sequence) run's data, and what could not be read.
pub(super) struct Loaded {
    pub(super) data: Vec<(u64, std::sync::Arc<Data>)>,
    pub(super) errors: Vec<String>,
    pub(super) warnings: Vec<String>,
}

/// The sequences under the plan's inputs (folders, annotated videos) and the synthetic
/// set, per seed (the synthetic set depends on the seed; disk sequences do not). A sequence
/// that cannot be read is an error of its own; the others go on.
pub(super) fn load(plan: &super::EvalPlan) -> Result<Loaded> {
    use llnf_track::eval::formats::open_sequence;
    use llnf_track::eval::synth::SCENARIOS;
    let a = &plan.sources;
    let mut errors = Vec::new();
    let mut disk = Vec::new();
    let mut videos = Vec::new();
    let mut warnings: Vec<String> = Vec::new();
    for p in collect_sequences(&a.inputs)? {
        if llnf_track::eval::video::is_video(&p) {
            // a video file and its annotation <name>.txt beside it (OTB boxes, 1-based)
            let ann = p.with_extension("txt");
            match llnf_track::eval::formats::read_otb_boxes(&ann) {
                Ok(gt) if gt.first().copied().flatten().is_some() => videos.push(Sequence {
                    name: p
                        .file_stem()
                        .map(|s| s.to_string_lossy().into_owned())
                        .unwrap_or_default(),
                    dir: p.clone(),
                    frames: Vec::new(),
                    groundtruth: gt,
                }),
                Ok(_) => errors.push(format!(
                    "{}: no visible first ground-truth box",
                    ann.display()
                )),
                Err(e) => errors.push(e.to_string()),
            }
            continue;
        }
        match open_sequence(&p, a.format) {
            Ok(s) if s.groundtruth.first().copied().flatten().is_some() => {
                if let Some(w) = llnf_track::eval::formats::groundtruth_shortfall(&s) {
                    eprintln!("llnf-track: warning: {w}");
                    warnings.push(w);
                }
                disk.push(s)
            }
            Ok(s) => errors.push(format!(
                "{}: no visible first ground-truth box",
                s.dir.display()
            )),
            Err(e) => errors.push(e.to_string()),
        }
    }
    let mut data: Vec<(u64, std::sync::Arc<Data>)> = Vec::new();
    let fixed: Vec<_> = match a.synth {
        Some(Some(n)) => SCENARIOS
            .iter()
            .map(|name| synth_data(name, n, format!("synth-{name}-scene{n}")))
            .collect(),
        _ => Vec::new(),
    };
    for &seed in &plan.seeds {
        for s in &disk {
            data.push((seed, std::sync::Arc::new(Data::Disk(s.clone()))));
        }
        for s in &videos {
            data.push((seed, std::sync::Arc::new(Data::Video(s.clone()))));
        }
        if let Some(synth_seed) = a.synth {
            match synth_seed {
                // the same scenes for every seed: generated once, shared
                Some(_) => data.extend(fixed.iter().map(|s| (seed, s.clone()))),
                None => data.extend(
                    SCENARIOS
                        .iter()
                        .map(|name| (seed, synth_data(name, seed, format!("synth-{name}")))),
                ),
            }
        }
    }
    Ok(Loaded {
        data,
        errors,
        warnings,
    })
}

/// Synthetic scene `name` generated with `seed`, as the in-memory sequence `label`.
fn synth_data(name: &str, seed: u64, label: String) -> std::sync::Arc<Data> {
    let s = llnf_track::eval::synth::generate(name, seed).expect("known");
    std::sync::Arc::new(Data::Memory(label, s.frames, s.groundtruth))
}

#[cfg(test)]
mod tests {
    use super::{fmix64, shard_of};

    /// Names that differ only in bytes of the same parity still spread over the shards:
    /// plain FNV-1a modulo 2 puts every name of one prefix in the same shard (its parity
    /// is that of the bytes' sum). The four shared clips do not all land in one of two, and
    /// the finaliser is MurmurHash3's (a known answer).
    #[test]
    fn shards_spread_names_whose_bytes_share_their_low_bits() {
        for prefix in ["clip-", "seq_", "Walk"] {
            let names: Vec<String> = (b'a'..=b'y')
                .step_by(2)
                .map(|c| format!("{prefix}{}", c as char))
                .collect();
            for n in 2..=4u64 {
                let mut count = vec![0usize; n as usize];
                for name in &names {
                    count[shard_of(name, n) as usize] += 1;
                }
                // 13 names: none of the n shards empty (the plain hash leaves all but one)
                assert!(
                    count.iter().all(|&c| c >= 1),
                    "{prefix}*, {n} shards: {count:?}"
                );
            }
        }
        let clips = ["BoBoT-ped-a", "Crossing", "Girl", "VOT-bag"];
        let first = shard_of(clips[0], 2);
        assert!(clips.iter().any(|c| shard_of(c, 2) != first));
        assert_eq!(fmix64(1), 0xb456_bcfc_34c2_cb2c);
    }
}
