//! Dataset formats. OTB: `SEQ/img/0001.jpg …` and `SEQ/groundtruth_rect.txt`, one
//! `x,y,w,h` per frame (top-left corner, **1-based** pixels; separators commas, tabs or
//! spaces; a line of `NaN` or `0,0,0,0` marks a frame without a visible target).
//! Inside the library boxes are 0-based: reading subtracts 1, writing adds 1.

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

/// Parse one OTB box line (1-based). `Ok(None)` for an absent target.
pub fn parse_box_line(line: &str) -> std::result::Result<Option<BBox>, String> {
    let fields: Vec<&str> = line
        .split([',', '\t', ' ', ';'])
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

    #[test]
    fn malformed_line_names_file_and_line() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("groundtruth_rect.txt");
        std::fs::write(&p, "1,2,3,4\n\n5,6,seven,8\n").unwrap();
        let e = read_otb_boxes(&p).unwrap_err().to_string();
        assert!(e.contains("groundtruth_rect.txt:3:"), "{e}");
    }
}
