//! Dataset formats: OTB, GOT-10k, BoBoT and VOT ([`super::vot`]), detected from the folder's files (or forced
//! with `--format`).
//!
//! - OTB: `SEQ/img/0001.jpg …` and `SEQ/groundtruth_rect.txt`, one
//!   `x,y,w,h` per frame (top-left corner, **1-based** pixels; separators commas, tabs or
//!   spaces; a line of `NaN` or `0,0,0,0` marks a frame without a visible target).
//! - GOT-10k: frames `00000001.jpg …` in the sequence folder, `groundtruth.txt` (`x,y,w,h`,
//!   0-based pixels) and optionally `absence.label` (one `0`/`1` per frame, 1 = absent).
//! - BoBoT: frames in the folder (or `img/`) and one annotation `.txt` whose first line is
//!   the video's name, then one `frame x y w h` line per frame with the box as fractions of
//!   the image size (`0 0 0 0` = target absent).
//!
//! Inside the library boxes are 0-based: reading OTB subtracts 1, writing OTB adds 1.

mod targets;
mod tracks;

pub use targets::{TargetSpec, parse_targets};
pub use tracks::{format_box, parse_box_line, read_otb_boxes, read_tracks, write_tracks};

use crate::error::{Error, Result};
use crate::frame::list_frames;
use crate::geometry::BBox;
use std::path::{Path, PathBuf};

/// A sequence on disk: its frames (paths, decoded on demand) and its ground truth.
#[derive(Debug, Clone)]
pub struct Sequence {
    pub name: String,
    pub dir: PathBuf,
    pub frames: Vec<PathBuf>,
    /// One entry per annotated frame; `None` = target absent. Empty when there is no file.
    pub groundtruth: Vec<Option<BBox>>,
}

/// The annotation formats, spelled `otb`, `got10k`, `bobot`, `vot` ([`FromStr`](std::str::FromStr)
/// and [`Display`](std::fmt::Display) agree; the command line offers the same names).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Otb,
    Got10k,
    Bobot,
    Vot,
}

impl Format {
    /// Every format, in the order the command line lists them.
    pub const ALL: [Format; 4] = [Format::Otb, Format::Got10k, Format::Bobot, Format::Vot];

    /// The name `FromStr` reads and `Display` writes.
    pub fn name(self) -> &'static str {
        match self {
            Format::Otb => "otb",
            Format::Got10k => "got10k",
            Format::Bobot => "bobot",
            Format::Vot => "vot",
        }
    }
}

impl std::fmt::Display for Format {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Format {
    type Err = String;
    /// `otb`, `got10k`, `bobot` or `vot`.
    fn from_str(s: &str) -> std::result::Result<Format, String> {
        Format::ALL
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| format!("unknown format {s:?}: expected otb, got10k, bobot or vot"))
    }
}

/// The format of a sequence folder, from its files; `None` when it is none of them.
pub fn detect(dir: &Path) -> Option<Format> {
    if dir.join("groundtruth_rect.txt").is_file()
        || dir.join("img").is_dir() && bobot_file(dir).is_none()
    {
        return Some(Format::Otb);
    }
    if super::vot::is_vot(dir) {
        return Some(Format::Vot);
    }
    if dir.join("groundtruth.txt").is_file() {
        return Some(Format::Got10k);
    }
    bobot_file(dir).map(|_| Format::Bobot)
}

/// A BoBoT annotation file in `dir`: a `.txt` whose first line is not numbers.
fn bobot_file(dir: &Path) -> Option<PathBuf> {
    let mut txt: Vec<PathBuf> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "txt"))
        .collect();
    txt.sort();
    txt.into_iter().find(|p| {
        std::fs::read_to_string(p)
            .ok()
            .and_then(|t| {
                t.lines().next().map(|l| {
                    l.split_whitespace()
                        .next()
                        .is_some_and(|w| w.parse::<f64>().is_err())
                })
            })
            .unwrap_or(false)
    })
}

/// A warning when a sequence's ground truth has fewer lines than it has frames: its scores
/// then cover only the first frames, which a mean over "the sequence" would hide.
pub fn groundtruth_shortfall(seq: &Sequence) -> Option<String> {
    let (g, f) = (seq.groundtruth.len(), seq.frames.len());
    (g > 0 && g < f).then(|| {
        format!(
            "{}: the ground truth has {g} lines for {f} frames: the scores cover the first {g} frames only",
            seq.dir.display()
        )
    })
}

/// Open a sequence folder in the given (or detected) format.
pub fn open_sequence(dir: &Path, format: Option<Format>) -> Result<Sequence> {
    if !dir.is_dir() {
        return open_otb(dir);
    }
    match format.or_else(|| detect(dir)) {
        Some(Format::Got10k) => open_got10k(dir),
        Some(Format::Bobot) => open_bobot(dir),
        Some(Format::Vot) => super::vot::open_vot(dir),
        _ => open_otb(dir),
    }
}

/// GOT-10k: `groundtruth.txt` (0-based `x,y,w,h`) and optional `absence.label`.
pub fn open_got10k(dir: &Path) -> Result<Sequence> {
    let frames = list_frames(dir)?;
    let gt_path = dir.join("groundtruth.txt");
    let mut gt: Vec<Option<BBox>> = read_otb_boxes(&gt_path)?
        .into_iter()
        .map(|b| b.map(|b| BBox::new(b.x + 1.0, b.y + 1.0, b.w, b.h)))
        .collect();
    let absence = dir.join("absence.label");
    if absence.is_file() {
        let text = std::fs::read_to_string(&absence).map_err(|e| Error::io(&absence, e))?;
        for (i, line) in text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
        {
            match line.trim() {
                "0" => {}
                "1" => {
                    if let Some(g) = gt.get_mut(i) {
                        *g = None;
                    }
                }
                other => {
                    return Err(Error::Annotation {
                        path: absence.clone(),
                        line: i + 1,
                        reason: format!("expected 0 or 1, found {other:?}"),
                    });
                }
            }
        }
    }
    Ok(Sequence {
        name: dir_name(dir),
        dir: dir.to_path_buf(),
        frames,
        groundtruth: gt,
    })
}

/// BoBoT: a name line, then `frame x y w h` as fractions of the image size.
pub fn open_bobot(dir: &Path) -> Result<Sequence> {
    let img = dir.join("img");
    let frames = if img.is_dir() {
        list_frames(&img)?
    } else {
        list_frames(dir)?
    };
    let path = bobot_file(dir).ok_or_else(|| Error::Sequence {
        path: dir.to_path_buf(),
        reason: "no BoBoT annotation (.txt with the video name on its first line)".into(),
    })?;
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    let first = crate::frame::Frame::load(&frames[0])?;
    let (fw, fh) = (first.width as f32, first.height as f32);
    let mut gt = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        let bad = |reason: String| Error::Annotation {
            path: path.clone(),
            line: i + 1,
            reason,
        };
        let v: Vec<f32> = t
            .split_whitespace()
            .map(|f| {
                f.parse::<f32>()
                    .map_err(|_| bad(format!("{f:?} is not a number")))
            })
            .collect::<Result<_>>()?;
        if v.len() != 5 {
            return Err(bad(format!(
                "expected `frame x y w h`, found {} field(s)",
                v.len()
            )));
        }
        if v[1..]
            .iter()
            .any(|x| !x.is_finite() || *x < 0.0 || *x > 1.0)
        {
            return Err(bad(
                "box values must be fractions of the image size in 0..1".into(),
            ));
        }
        gt.push(if v[3] == 0.0 || v[4] == 0.0 {
            None
        } else {
            Some(BBox::new(v[1] * fw, v[2] * fh, v[3] * fw, v[4] * fh))
        });
    }
    Ok(Sequence {
        name: dir_name(dir),
        dir: dir.to_path_buf(),
        frames,
        groundtruth: gt,
    })
}

fn dir_name(dir: &Path) -> String {
    dir.file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "sequence".into())
}

/// Open an OTB sequence folder: `img/` with the frames (or the frames in the folder
/// itself), and `groundtruth_rect.txt` when present.
pub fn open_otb(dir: &Path) -> Result<Sequence> {
    if !dir.exists() {
        return Err(Error::Sequence {
            path: dir.to_path_buf(),
            reason: "no such folder".into(),
        });
    }
    if !dir.is_dir() {
        return Err(Error::Sequence {
            path: dir.to_path_buf(),
            reason: "not a folder (expected an OTB sequence folder with img/)".into(),
        });
    }
    // the frames folder of a sequence given instead of the sequence
    if let Some(parent) = dir.parent().filter(|p| {
        dir.file_name().is_some_and(|n| n == "img") && p.join("groundtruth_rect.txt").is_file()
    }) {
        return Err(Error::Sequence {
            path: dir.to_path_buf(),
            reason: format!(
                "this is the img/ folder of a sequence: give the sequence folder, {}",
                parent.display()
            ),
        });
    }
    let img = dir.join("img");
    let frames = if img.is_dir() {
        list_frames(&img)?
    } else {
        list_frames(dir)?
    };
    let gt_path = dir.join("groundtruth_rect.txt");
    let groundtruth = if gt_path.is_file() {
        read_otb_boxes(&gt_path)?
    } else {
        Vec::new()
    };
    let name = dir
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "sequence".into());
    Ok(Sequence {
        name,
        dir: dir.to_path_buf(),
        frames,
        groundtruth,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_names_round_trip() {
        for f in Format::ALL {
            assert_eq!(f.to_string().parse::<Format>(), Ok(f));
        }
        assert!(
            "mot"
                .parse::<Format>()
                .unwrap_err()
                .contains("otb, got10k, bobot or vot")
        );
    }

    fn write_frames(dir: &Path, n: usize, ext: &str) {
        for i in 0..n {
            crate::Frame::from_rgb(20, 10, vec![100; 600])
                .unwrap()
                .save(&dir.join(format!("{:08}.{ext}", i + 1)))
                .unwrap();
        }
    }

    #[test]
    fn got10k_with_absence_and_detection() {
        let d = tempfile::tempdir().unwrap();
        write_frames(d.path(), 3, "png");
        std::fs::write(
            d.path().join("groundtruth.txt"),
            "1,2,5,6\n2,3,5,6\n3,4,5,6\n",
        )
        .unwrap();
        std::fs::write(d.path().join("absence.label"), "0\n1\n0\n").unwrap();
        assert_eq!(detect(d.path()), Some(Format::Got10k));
        let s = open_sequence(d.path(), None).unwrap();
        assert_eq!(
            s.groundtruth,
            vec![
                Some(BBox::new(1.0, 2.0, 5.0, 6.0)),
                None,
                Some(BBox::new(3.0, 4.0, 5.0, 6.0))
            ]
        );
        std::fs::write(d.path().join("absence.label"), "0\n2\n").unwrap();
        let e = open_sequence(d.path(), None).unwrap_err().to_string();
        assert!(e.contains("absence.label:2"), "{e}");
    }

    #[test]
    fn bobot_fractions_absent_and_errors() {
        let d = tempfile::tempdir().unwrap();
        write_frames(d.path(), 2, "jpg");
        std::fs::write(
            d.path().join("A.txt"),
            "Sequence A\n0 0.5 0.2 0.25 0.5\n1 0 0 0 0\n",
        )
        .unwrap();
        assert_eq!(detect(d.path()), Some(Format::Bobot));
        let s = open_sequence(d.path(), None).unwrap();
        assert_eq!(
            s.groundtruth,
            vec![Some(BBox::new(10.0, 2.0, 5.0, 5.0)), None]
        );
        std::fs::write(d.path().join("A.txt"), "Sequence A\n0 0.5 0.2 0.25\n").unwrap();
        let e = open_sequence(d.path(), None).unwrap_err().to_string();
        assert!(e.contains("A.txt:2") && e.contains("frame x y w h"), "{e}");
        std::fs::write(d.path().join("A.txt"), "Sequence A\n0 0.5 0.2 1.5 0.1\n").unwrap();
        assert!(
            open_sequence(d.path(), Some(Format::Bobot))
                .unwrap_err()
                .to_string()
                .contains("fractions")
        );
    }
}
