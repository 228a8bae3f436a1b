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

use crate::error::{Error, Result};
use crate::frame::list_frames;
use crate::geometry::BBox;
use crate::tracker::Track;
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

/// Parse one OTB box line (1-based). `Ok(None)` for an absent target.
pub fn parse_box_line(line: &str) -> std::result::Result<Option<BBox>, String> {
    let fields: Vec<&str> = line
        .split([',', '\t', ' ', ';', '\r', '\n'])
        .filter(|s| !s.is_empty())
        .collect();
    if fields.len() == 1 && fields[0].eq_ignore_ascii_case("nan") {
        return Ok(None);
    }
    if fields.len() != 4 {
        return Err(format!(
            "expected 4 numbers x,y,w,h, found {} field(s) in {line:?}",
            fields.len()
        ));
    }
    let mut v = [0f32; 4];
    for (k, f) in fields.iter().enumerate() {
        v[k] = f
            .parse::<f32>()
            .map_err(|_| format!("{f:?} is not a number"))?;
    }
    if v.iter().any(|x| x.is_nan()) || v == [0.0; 4] {
        return Ok(None);
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(format!("non-finite value in {line:?}"));
    }
    if v[2] < 0.0 || v[3] < 0.0 {
        return Err(format!("negative width or height in {line:?}"));
    }
    if v[2] == 0.0 || v[3] == 0.0 {
        return Ok(None);
    }
    Ok(Some(BBox::new(v[0] - 1.0, v[1] - 1.0, v[2], v[3])))
}

/// Read an OTB annotation file. Blank lines are skipped.
pub fn read_otb_boxes(path: &Path) -> Result<Vec<Option<BBox>>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        out.push(parse_box_line(t).map_err(|reason| Error::Annotation {
            path: path.to_path_buf(),
            line: i + 1,
            reason,
        })?);
    }
    Ok(out)
}

/// One box as an OTB line (1-based, rounded to 2 decimals).
pub fn format_box(b: &BBox) -> String {
    let r = |v: f32| (v * 100.0).round() / 100.0;
    format!("{},{},{},{}", r(b.x + 1.0), r(b.y + 1.0), r(b.w), r(b.h))
}

/// Write a run's tracks: one OTB box line per frame to `boxes`, and `frame,found,score` (a
/// header, then one line per frame, 1-based) to `scores` when given.
pub fn write_tracks(
    boxes: &mut dyn std::io::Write,
    scores: Option<&mut dyn std::io::Write>,
    tracks: &[Track],
) -> std::io::Result<()> {
    for t in tracks {
        writeln!(boxes, "{}", format_box(&t.bbox))?;
    }
    if let Some(s) = scores {
        writeln!(s, "frame,found,score")?;
        for (i, t) in tracks.iter().enumerate() {
            writeln!(s, "{},{},{:.4}", i + 1, t.found as u8, t.score)?;
        }
    }
    Ok(())
}

/// Read tracks written by [`write_tracks`]: the boxes, and found/score from the scores file
/// when there is one (without it every frame counts as found, score 0). A malformed line, or
/// a scores file with more frames than the boxes, is an error naming the file and line.
pub fn read_tracks(boxes: &Path, scores: Option<&Path>) -> Result<Vec<Track>> {
    let b = read_otb_boxes(boxes)?;
    let mut tracks: Vec<Track> = b
        .iter()
        .map(|b| Track {
            bbox: b.unwrap_or(BBox::new(0.0, 0.0, 0.0, 0.0)),
            found: true,
            score: 0.0,
        })
        .collect();
    let Some(sp) = scores else {
        return Ok(tracks);
    };
    let text = std::fs::read_to_string(sp).map_err(|e| Error::io(sp, e))?;
    for (i, line) in text.lines().enumerate().skip(1) {
        let bad = |reason: String| Error::Annotation {
            path: sp.to_path_buf(),
            line: i + 1,
            reason,
        };
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let [_, found, score] = f[..] else {
            return Err(bad("expected frame,found,score".into()));
        };
        let t = tracks.get_mut(i - 1).ok_or_else(|| {
            bad(format!(
                "more frames than the {} boxes of {}",
                b.len(),
                boxes.display()
            ))
        })?;
        t.found = match found {
            "1" => true,
            "0" => false,
            _ => return Err(bad(format!("found must be 0 or 1, not {found:?}"))),
        };
        t.score = score
            .parse()
            .map_err(|_| bad(format!("score {score:?} is not a number")))?;
    }
    Ok(tracks)
}

/// The annotation formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Otb,
    Got10k,
    Bobot,
    Vot,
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
    #[test]
    fn tracks_round_trip_and_malformed_scores_name_the_line() {
        let d = tempfile::tempdir().unwrap();
        let tracks = vec![
            Track {
                bbox: BBox::new(1.0, 2.0, 3.0, 4.0),
                found: true,
                score: 0.5,
            },
            Track {
                bbox: BBox::new(5.0, 6.0, 7.0, 8.0),
                found: false,
                score: 0.125,
            },
        ];
        let (bp, sp) = (d.path().join("r.txt"), d.path().join("r.scores.csv"));
        let (mut b, mut s) = (Vec::new(), Vec::new());
        write_tracks(&mut b, Some(&mut s), &tracks).unwrap();
        std::fs::write(&bp, &b).unwrap();
        std::fs::write(&sp, &s).unwrap();
        assert_eq!(read_tracks(&bp, Some(&sp)).unwrap(), tracks);
        std::fs::write(&sp, "frame,found,score\n1,1,0.5\n2,yes,0.1\n").unwrap();
        let e = read_tracks(&bp, Some(&sp)).unwrap_err().to_string();
        assert!(
            e.ends_with("r.scores.csv:3: found must be 0 or 1, not \"yes\""),
            "{e}"
        );
        std::fs::write(&sp, "frame,found,score\n1,1,0.5\n2,0,0.1\n3,1,0.2\n").unwrap();
        let e = read_tracks(&bp, Some(&sp)).unwrap_err().to_string();
        assert!(e.contains(":4: more frames than the 2 boxes"), "{e}");
    }

    use super::*;

    #[test]
    fn box_lines_separators_absent_and_errors() {
        assert_eq!(
            parse_box_line("205,151,17,50").unwrap(),
            Some(BBox::new(204.0, 150.0, 17.0, 50.0))
        );
        assert_eq!(
            parse_box_line("205\t151\t17\t50").unwrap(),
            Some(BBox::new(204.0, 150.0, 17.0, 50.0))
        );
        assert_eq!(
            parse_box_line("205 151  17 50").unwrap(),
            Some(BBox::new(204.0, 150.0, 17.0, 50.0))
        );
        // a line copied from a CRLF file (Crossing's ground truth is one)
        assert_eq!(
            parse_box_line("205,151,17,50\r").unwrap(),
            Some(BBox::new(204.0, 150.0, 17.0, 50.0))
        );
        assert_eq!(parse_box_line("NaN,NaN,NaN,NaN").unwrap(), None);
        assert_eq!(parse_box_line("0,0,0,0").unwrap(), None);
        assert_eq!(parse_box_line("nan").unwrap(), None);
        assert!(parse_box_line("1,2,3").unwrap_err().contains("4 numbers"));
        assert!(
            parse_box_line("1,2,x,4")
                .unwrap_err()
                .contains("not a number")
        );
        assert!(parse_box_line("1,2,-3,4").unwrap_err().contains("negative"));
        assert_eq!(
            format_box(&BBox::new(204.0, 150.0, 17.0, 50.0)),
            "205,151,17,50"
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

    #[test]
    fn malformed_line_names_file_and_line() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("groundtruth_rect.txt");
        std::fs::write(&p, "1,2,3,4\n\n5,6,seven,8\n").unwrap();
        let e = read_otb_boxes(&p).unwrap_err().to_string();
        assert!(e.contains("groundtruth_rect.txt:3:"), "{e}");
    }
}
