//! TraX regions: a rectangle `x,y,w,h` or a polygon `x1,y1,x2,y2,…` (at least 3 points),
//! 0-based pixel coordinates. The tracker follows boxes, so a polygon is tracked as its
//! axis-aligned bounding box (min/max of its x and of its y). Masks (`mask:…`) are not
//! accepted (the hello does not offer them).

use crate::geometry::{BBox, polygon_bbox};

/// A region as the client sent it.
#[derive(Debug, Clone, PartialEq)]
pub enum Region {
    Rectangle(BBox),
    Polygon(Vec<(f32, f32)>),
}

impl Region {
    /// Parse a region argument. Every number must be finite; a rectangle's width and height
    /// positive.
    pub fn parse(s: &str) -> Result<Region, String> {
        let t = s.trim();
        if t.starts_with("mask:") {
            return Err("mask regions are not supported (rectangle or polygon)".into());
        }
        let v: Vec<f32> = t
            .split(',')
            .map(|f| {
                let f = f.trim();
                f.parse::<f32>().map_err(|_| {
                    format!(
                        "region {:?}: {:?} is not a number",
                        super::message::truncate(t),
                        super::message::truncate(f)
                    )
                })
            })
            .collect::<Result<_, _>>()?;
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(format!(
                "region {:?}: {x} is not a finite number",
                super::message::truncate(t)
            ));
        }
        match v.len() {
            4 => {
                if v[2] <= 0.0 || v[3] <= 0.0 {
                    return Err(format!(
                        "rectangle {t:?}: width and height must be positive"
                    ));
                }
                Ok(Region::Rectangle(BBox::new(v[0], v[1], v[2], v[3])))
            }
            n if n >= 6 && n % 2 == 0 => Ok(Region::Polygon(
                v.chunks_exact(2).map(|p| (p[0], p[1])).collect(),
            )),
            n => Err(format!(
                "region {:?}: {n} number(s); expected x,y,w,h (4) or a polygon x1,y1,… (an even count, at least 6)",
                super::message::truncate(t)
            )),
        }
    }

    /// The axis-aligned box of the region: the rectangle itself, or for a polygon the
    /// min/max of its points' x and y.
    pub fn bbox(&self) -> BBox {
        match self {
            Region::Rectangle(b) => *b,
            Region::Polygon(p) => polygon_bbox(p),
        }
    }
}

/// A box as a TraX rectangle argument: each number in the shortest form that reads back
/// as the same `f32`, so a client gets exactly the tracker's box.
pub fn format_rectangle(b: &BBox) -> String {
    format!("{},{},{},{}", b.x, b.y, b.w, b.h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangles_polygons_and_errors() {
        assert_eq!(
            Region::parse("10.0000,20.0000,30.0000,40.0000").unwrap(),
            Region::Rectangle(BBox::new(10.0, 20.0, 30.0, 40.0))
        );
        let p = Region::parse("1,2, 5,1, 6,7, 2,8").unwrap();
        assert_eq!(p.bbox(), BBox::new(1.0, 1.0, 5.0, 7.0));
        for (bad, why) in [
            ("nan,nan,nan,nan", "finite"),
            ("1,2,inf,4", "finite"),
            ("1,2,3", "3 number(s)"),
            ("1,2,3,4,5,6,7", "7 number(s)"),
            ("1,2,0,4", "positive"),
            ("1,2,x,4", "not a number"),
            ("", "not a number"),
            ("mask:10,10,2,2,1,3", "mask"),
        ] {
            let e = Region::parse(bad).unwrap_err();
            assert!(e.contains(why), "{bad:?}: {e}");
        }
    }

    #[test]
    fn rectangles_read_back_exactly() {
        let b = BBox::new(204.123_46, 150.1, 17.000_002, 1e-3);
        assert_eq!(Region::parse(&format_rectangle(&b)).unwrap().bbox(), b);
    }
}
