//! VOT-layout sequence folders (the VOT toolkit's own): `SEQ/sequence` (`key=value` lines:
//! `channels.color=color/%08d.jpg`, `format=default`, `fps`, `width`, `height`, `length`,
//! `name`), `SEQ/color/00000001.jpg …` and `SEQ/groundtruth.txt`, one region a line in
//! **0-based** pixels:
//!
//! - a rectangle `x,y,w,h`;
//! - a polygon `x1,y1,x2,y2,…` (6 or more numbers, an even count), read as its axis-aligned
//!   box — x from the smallest to the largest of its x, y likewise — which is what the VOT
//!   toolkit's rectangle conversion (`vot.region.shapes.Rectangle.convert`) gives;
//! - a special region (one number, e.g. `0`) or `nan,nan,nan,nan`: the target is not
//!   annotated / not visible in that frame.
//!
//! Masks (`m…` lines) are not read: an error names the line.

use super::formats::Sequence;
use crate::error::{Error, Result};
use crate::frame::list_frames;
use crate::geometry::BBox;
use std::path::{Path, PathBuf};

/// Whether `dir` is a VOT sequence: a `sequence` file, `groundtruth.txt` and `color/`.
pub fn is_vot(dir: &Path) -> bool {
    dir.join("sequence").is_file()
        && dir.join("groundtruth.txt").is_file()
        && dir.join("color").is_dir()
}

/// The `key=value` entries of a `sequence` file.
fn read_metadata(path: &Path) -> Result<Vec<(String, String)>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let Some((k, v)) = t.split_once('=') else {
            return Err(Error::Annotation {
                path: path.to_path_buf(),
                line: i + 1,
                reason: format!("expected key=value, found {t:?}"),
            });
        };
        out.push((k.trim().to_string(), v.trim().to_string()));
    }
    Ok(out)
}

/// One ground-truth line: the box (0-based), `None` for an absent or unknown target.
pub fn parse_region_line(line: &str) -> std::result::Result<Option<BBox>, String> {
    let t = line.trim();
    if t.starts_with('m') {
        return Err("mask regions are not supported (rectangles or polygons)".into());
    }
    let v: Vec<f32> = t
        .split(',')
        .map(|f| {
            let f = f.trim();
            f.parse::<f32>()
                .map_err(|_| format!("{f:?} is not a number"))
        })
        .collect::<std::result::Result<_, _>>()?;
    if v.len() == 1 || v.iter().any(|x| x.is_nan()) {
        return Ok(None);
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(format!("non-finite value in {t:?}"));
    }
    let b = match v.len() {
        4 => BBox::new(v[0], v[1], v[2], v[3]),
        n if n >= 6 && n % 2 == 0 => {
            let p: Vec<(f32, f32)> = v.chunks_exact(2).map(|c| (c[0], c[1])).collect();
            crate::geometry::polygon_bbox(&p)
        }
        n => {
            return Err(format!(
                "{n} numbers: expected x,y,w,h or a polygon x1,y1,x2,y2,… (an even count, at least 6)"
            ));
        }
    };
    if b.w < 0.0 || b.h < 0.0 {
        return Err(format!("negative width or height in {t:?}"));
    }
    Ok((b.w > 0.0 && b.h > 0.0).then_some(b))
}

/// Open a VOT sequence folder.
pub fn open_vot(dir: &Path) -> Result<Sequence> {
    let meta_path = dir.join("sequence");
    let meta = read_metadata(&meta_path)?;
    let get = |k: &str| {
        meta.iter()
            .find(|(key, _)| key == k)
            .map(|(_, v)| v.as_str())
    };
    // the frames' folder: that of channels.color (default color/)
    let color: PathBuf = match get("channels.color") {
        Some(pattern) => match Path::new(pattern).parent() {
            Some(p) if !p.as_os_str().is_empty() => dir.join(p),
            _ => dir.to_path_buf(),
        },
        None => dir.join("color"),
    };
    let mut frames = list_frames(&color)?;
    if let Some(len) = get("length") {
        let n: usize = len.parse().map_err(|_| Error::Sequence {
            path: meta_path.clone(),
            reason: format!("length={len:?} is not a whole number"),
        })?;
        if frames.len() < n {
            return Err(Error::Sequence {
                path: color.clone(),
                reason: format!(
                    "{} frame(s), but {} says length={n}",
                    frames.len(),
                    meta_path.display()
                ),
            });
        }
        frames.truncate(n);
    }
    let gt_path = dir.join("groundtruth.txt");
    let text = std::fs::read_to_string(&gt_path).map_err(|e| Error::io(&gt_path, e))?;
    let mut groundtruth = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        groundtruth.push(parse_region_line(line).map_err(|reason| Error::Annotation {
            path: gt_path.clone(),
            line: i + 1,
            reason,
        })?);
    }
    let name = get("name")
        .map(str::to_string)
        .or_else(|| dir.file_name().map(|s| s.to_string_lossy().into_owned()))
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
    fn region_lines() {
        assert_eq!(
            parse_region_line("204,150,17,50").unwrap(),
            Some(BBox::new(204.0, 150.0, 17.0, 50.0))
        );
        // a rotated polygon: min/max of x and of y
        assert_eq!(
            parse_region_line("10,0,20,10,10,20,0,10").unwrap(),
            Some(BBox::new(0.0, 0.0, 20.0, 20.0))
        );
        assert_eq!(parse_region_line("0").unwrap(), None);
        assert_eq!(parse_region_line("nan,nan,nan,nan").unwrap(), None);
        assert_eq!(parse_region_line("1,2,0,0").unwrap(), None);
        assert!(
            parse_region_line("1,2,3")
                .unwrap_err()
                .contains("3 numbers")
        );
        assert!(parse_region_line("m1,2,3,4").unwrap_err().contains("mask"));
        assert!(
            parse_region_line("1,x,3,4")
                .unwrap_err()
                .contains("not a number")
        );
        assert!(
            parse_region_line("1,2,-3,4")
                .unwrap_err()
                .contains("negative")
        );
    }

    #[test]
    fn vot_folder_is_detected_and_read() {
        let d = tempfile::tempdir().unwrap();
        let seq = d.path().join("bag");
        std::fs::create_dir_all(seq.join("color")).unwrap();
        for i in 1..=3 {
            crate::Frame::from_rgb(20, 10, vec![90; 600])
                .unwrap()
                .save(&seq.join(format!("color/{i:08}.jpg")))
                .unwrap();
        }
        std::fs::write(
            seq.join("sequence"),
            "channels.color=color/%08d.jpg\nformat=default\nfps=30\nlength=2\nname=bag\n",
        )
        .unwrap();
        std::fs::write(seq.join("groundtruth.txt"), "1,2,5,6\n1,1,6,1,6,7,1,7\n").unwrap();
        assert!(is_vot(&seq));
        assert_eq!(
            super::super::formats::detect(&seq),
            Some(super::super::formats::Format::Vot)
        );
        let s = super::super::formats::open_sequence(&seq, None).unwrap();
        assert_eq!(s.name, "bag");
        assert_eq!(s.frames.len(), 2);
        assert_eq!(
            s.groundtruth,
            vec![
                Some(BBox::new(1.0, 2.0, 5.0, 6.0)),
                Some(BBox::new(1.0, 1.0, 5.0, 6.0))
            ]
        );
        std::fs::write(seq.join("groundtruth.txt"), "1,2,5,6\n1,2\n").unwrap();
        let e = open_vot(&seq).unwrap_err().to_string();
        assert!(e.contains("groundtruth.txt:2:"), "{e}");
        std::fs::write(seq.join("sequence"), "length=9\n").unwrap();
        let e = open_vot(&seq).unwrap_err().to_string();
        assert!(e.contains("length=9"), "{e}");
    }
}
