//! Box and track files: OTB box lines (1-based `x,y,w,h`), and a run's tracks written as
//! boxes plus `frame,found,score`.

use crate::error::{Error, Result};
use crate::geometry::BBox;
use crate::tracker::Track;
use std::path::Path;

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

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn malformed_line_names_file_and_line() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("groundtruth_rect.txt");
        std::fs::write(&p, "1,2,3,4\n\n5,6,seven,8\n").unwrap();
        let e = read_otb_boxes(&p).unwrap_err().to_string();
        assert!(e.contains("groundtruth_rect.txt:3:"), "{e}");
    }
}
