//! Targets files (`track --targets FILE`): one target per line, `id,frame,x,y,w,h`, the
//! frame 1-based and the box in OTB 1-based pixels; read into 0-based [`TargetSpec`]s.

use crate::geometry::BBox;

/// One target: its id, the frame it starts on (0-based) and its box there (0-based pixels).
/// `line` is where it came from (the line of a targets file), for error messages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetSpec {
    pub id: u32,
    pub start: usize,
    pub bbox: BBox,
    pub line: usize,
}

/// Parse a targets file: one target per line, `id,frame,x,y,w,h` (frame 1-based, the box
/// in OTB 1-based pixels; commas, tabs or spaces between the fields), `#` starts a comment,
/// blank lines are skipped. An error names the line (1-based) and what was wrong with it.
pub fn parse_targets(text: &str) -> std::result::Result<Vec<TargetSpec>, (usize, String)> {
    let mut out: Vec<TargetSpec> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let body = raw.split('#').next().unwrap_or("").trim();
        if body.is_empty() {
            continue;
        }
        let fields: Vec<&str> = body
            .split([',', '\t', ' ', ';'])
            .filter(|s| !s.is_empty())
            .collect();
        if fields.len() != 6 {
            return Err((
                line,
                format!(
                    "expected id,frame,x,y,w,h (6 fields), found {} in {body:?}",
                    fields.len()
                ),
            ));
        }
        let id: u32 = fields[0].parse().map_err(|_| {
            (
                line,
                format!("id {:?} is not a whole number in 0..=4294967295", fields[0]),
            )
        })?;
        let frame: usize = fields[1].parse().ok().filter(|&f| f >= 1).ok_or_else(|| {
            (
                line,
                format!("frame {:?} is not a frame number (1, 2, ...)", fields[1]),
            )
        })?;
        let mut v = [0f32; 4];
        for (k, f) in fields[2..].iter().enumerate() {
            v[k] = f
                .parse::<f32>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| (line, format!("{f:?} is not a finite number")))?;
        }
        if v[2] <= 0.0 || v[3] <= 0.0 {
            return Err((
                line,
                format!("the box's width and height must be positive, got {body:?}"),
            ));
        }
        if let Some(prev) = out.iter().find(|t| t.id == id) {
            return Err((
                line,
                format!("target id {id} is already used on line {}", prev.line),
            ));
        }
        out.push(TargetSpec {
            id,
            start: frame - 1,
            bbox: BBox::new(v[0] - 1.0, v[1] - 1.0, v[2], v[3]),
            line,
        });
    }
    if out.is_empty() {
        return Err((
            0,
            "no target in the file (one id,frame,x,y,w,h line each)".into(),
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_file_lines_and_their_errors() {
        let t = parse_targets("# id,frame,x,y,w,h\n3,1,11,21,30,40\n\n 7, 5, 1,1,2,2 # late\n")
            .unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!(t[0].id, 3);
        assert_eq!(t[0].start, 0);
        assert_eq!(t[0].bbox, BBox::new(10.0, 20.0, 30.0, 40.0));
        assert_eq!(t[0].line, 2);
        assert_eq!((t[1].id, t[1].start, t[1].line), (7, 4, 4));
        for (text, line, what) in [
            ("1,1,1,1,2\n", 1, "6 fields"),
            ("a,1,1,1,2,2\n", 1, "id"),
            ("1,0,1,1,2,2\n", 1, "frame"),
            ("1,1,1,1,2,2\n2,1,x,1,2,2\n", 2, "finite"),
            ("1,1,1,1,0,2\n", 1, "positive"),
            ("1,1,1,1,2,2\n1,3,1,1,2,2\n", 2, "line 1"),
            ("# nothing\n", 0, "no target"),
        ] {
            let (l, e) = parse_targets(text).unwrap_err();
            assert_eq!(l, line, "{text:?}: {e}");
            assert!(e.contains(what), "{text:?}: {e}");
        }
    }
}
