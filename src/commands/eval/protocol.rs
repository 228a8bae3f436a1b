//! OTB's evaluation protocols (Wu, Lim, Yang, "Online Object Tracking: A Benchmark", CVPR
//! 2013) as `eval --protocol` makes its runs: every (variant, seed, sequence) becomes one run
//! per [`RunSpec`] — a protocol, the run's index in it, the frame it starts on and the box it
//! starts from. docs/protocols.md has the definitions and what was chosen where OTB's toolkit
//! leaves a choice.
//!
//! - OPE: one run from frame 0 and its ground-truth box.
//! - TRE: [`TRE_RUNS`] runs starting at `s_i = floor(i·(L − 20)/19)`, `i = 0…19` (the last
//!   keeps at least [`TRE_MIN_FRAMES`] frames, OTB's minimum segment), each from that frame's
//!   ground truth to the end of the sequence; a start frame without a visible ground-truth
//!   box moves to the next frame that has one (the previous one if none follows).
//! - SRE: [`SRE`]'s 12 perturbations of frame 0's box, as OTB's `shiftInitBB.m` makes them.

use crate::cli::Protocol;
use llnf_track::geometry::BBox;

/// Runs of TRE per sequence.
pub(super) const TRE_RUNS: usize = 20;
/// OTB's minimum TRE segment length: the last start frame keeps at least these frames.
pub(super) const TRE_MIN_FRAMES: usize = 20;

/// One run of a protocol over one sequence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RunSpec {
    pub protocol: Protocol,
    /// The run's index in its protocol (TRE 0…19, SRE 0…11, OPE 0).
    pub index: usize,
    /// The frame (0-based) the run starts on; it tracks from there to the end.
    pub start: usize,
    /// The box the tracker starts from on `start`.
    pub init: BBox,
}

impl RunSpec {
    /// The run's name in file names and JSON: `ope`, `tre07`, `sre03`.
    pub(super) fn label(&self) -> String {
        match self.protocol {
            Protocol::Ope => "ope".into(),
            p => format!("{}{:02}", p.key(), self.index),
        }
    }
    /// What is appended to a run's file stem: nothing for OPE (its names are unchanged),
    /// `.tre07`, `.sre03` for the others.
    pub(super) fn suffix(&self) -> String {
        match self.protocol {
            Protocol::Ope => String::new(),
            _ => format!(".{}", self.label()),
        }
    }
}

/// TRE's start frames for a sequence of `len` frames: `floor(i·(len − 20)/19)` for
/// `i = 0…19` (all 0 when `len ≤ 20`), each moved to the next frame with a visible
/// ground-truth box in `gt` (to the previous one when no later frame has one). Starts may
/// coincide (short sequences, long occlusions): every one is run, as OTB's toolkit does,
/// so that a sequence always has 20 segments.
pub(super) fn tre_starts(gt: &[Option<BBox>], len: usize) -> Vec<usize> {
    let visible = |i: usize| gt.get(i).copied().flatten().is_some_and(|b| b.is_valid());
    let span = len.saturating_sub(TRE_MIN_FRAMES);
    (0..TRE_RUNS)
        .map(|i| {
            let s = i * span / (TRE_RUNS - 1);
            (s..len)
                .find(|&j| visible(j))
                .or_else(|| (0..s.min(len)).rev().find(|&j| visible(j)))
                .unwrap_or(0)
        })
        .collect()
}

/// The 12 SRE perturbations in OTB's order (`shiftTypeSet`), by name.
pub(super) const SRE: [&str; 12] = [
    "left",
    "right",
    "up",
    "down",
    "top-left",
    "top-right",
    "bottom-left",
    "bottom-right",
    "scale-0.8",
    "scale-0.9",
    "scale-1.1",
    "scale-1.2",
];

/// SRE perturbation `k` (an index into [`SRE`]) of the first box `b`, computed as OTB's
/// `shiftInitBB.m` does in its 1-based pixel coordinates (`x1 = b.x + 1`):
///
/// - left/right/up/down: `x1 ∓ ceil(0.1·w)` or `y1 ∓ ceil(0.1·h)`, the size kept;
/// - corners: that corner moved out by `round(0.1·w)`, `round(0.1·h)` with the opposite
///   corner fixed (the box grows), e.g. top-left: `x1' = round(x1 − 0.1·w)`,
///   `w' = (x1 + w − 1) − x1' + 1`;
/// - scales `r`: `round([cx − r·w/2, cy − r·h/2, r·w, r·h])` with `cx = x1 + w/2`,
///   `cy = y1 + h/2`.
///
/// OTB then clips the box to the frame by moving a left/top edge back to pixel 1 with the
/// size kept; here the box is left as computed and the tracker clips it to the frame as it
/// clips every first box (the first line of the run's file is that clipped box).
pub(super) fn sre_box(b: BBox, k: usize) -> BBox {
    let (x, y, w, h) = (b.x as f64 + 1.0, b.y as f64 + 1.0, b.w as f64, b.h as f64);
    let (br_x, br_y) = (x + w - 1.0, y + h - 1.0);
    let corner = |x1: f64, y1: f64, bx: f64, by: f64| [x1, y1, bx - x1 + 1.0, by - y1 + 1.0];
    let scale = |r: f64| {
        let (cx, cy) = (x + w / 2.0, y + h / 2.0);
        let (sw, sh) = (r * w, r * h);
        [cx - sw / 2.0, cy - sh / 2.0, sw, sh].map(f64::round)
    };
    let r = match k {
        0 => [x - (0.1 * w).ceil(), y, w, h],
        1 => [x + (0.1 * w).ceil(), y, w, h],
        2 => [x, y - (0.1 * h).ceil(), w, h],
        3 => [x, y + (0.1 * h).ceil(), w, h],
        4 => corner((x - 0.1 * w).round(), (y - 0.1 * h).round(), br_x, br_y),
        5 => corner(x, (y - 0.1 * h).round(), (br_x + 0.1 * w).round(), br_y),
        6 => corner((x - 0.1 * w).round(), y, br_x, (br_y + 0.1 * h).round()),
        7 => corner(x, y, (br_x + 0.1 * w).round(), (br_y + 0.1 * h).round()),
        8 => scale(0.8),
        9 => scale(0.9),
        10 => scale(1.1),
        _ => scale(1.2),
    };
    BBox::new(
        (r[0] - 1.0) as f32,
        (r[1] - 1.0) as f32,
        r[2] as f32,
        r[3] as f32,
    )
}

/// Every run of `protocols` (in that order) over a sequence of `len` frames with ground
/// truth `gt` (frame 0's box visible: checked when the sequence is loaded).
pub(super) fn runs(protocols: &[Protocol], gt: &[Option<BBox>], len: usize) -> Vec<RunSpec> {
    let first = gt
        .first()
        .copied()
        .flatten()
        .unwrap_or(BBox::new(0.0, 0.0, 0.0, 0.0));
    let mut out = Vec::new();
    for &protocol in protocols {
        match protocol {
            Protocol::Ope => out.push(RunSpec {
                protocol,
                index: 0,
                start: 0,
                init: first,
            }),
            Protocol::Tre => {
                for (index, start) in tre_starts(gt, len).into_iter().enumerate() {
                    out.push(RunSpec {
                        protocol,
                        index,
                        start,
                        init: gt[start].unwrap_or(first),
                    });
                }
            }
            Protocol::Sre => {
                for index in 0..SRE.len() {
                    out.push(RunSpec {
                        protocol,
                        index,
                        start: 0,
                        init: sre_box(first, index),
                    });
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b(x: f32, y: f32, w: f32, h: f32) -> BBox {
        BBox::new(x, y, w, h)
    }

    /// Hand-computed: L = 120 (Crossing): s_i = floor(i·100/19).
    #[test]
    fn tre_starts_are_evenly_spaced_and_keep_20_frames() {
        let gt = vec![Some(b(1.0, 1.0, 5.0, 5.0)); 120];
        let s = tre_starts(&gt, 120);
        assert_eq!(
            s,
            [
                0, 5, 10, 15, 21, 26, 31, 36, 42, 47, 52, 57, 63, 68, 73, 78, 84, 89, 94, 100
            ]
        );
        assert_eq!(120 - s[19], TRE_MIN_FRAMES);
        // short: all from 0; 39 frames: 0..19 one apart
        assert_eq!(tre_starts(&gt[..15], 15), vec![0; 20]);
        assert_eq!(tre_starts(&gt[..39], 39), (0..20).collect::<Vec<_>>());
    }

    #[test]
    fn tre_start_without_ground_truth_moves_to_the_next_visible_frame() {
        let mut gt = vec![Some(b(1.0, 1.0, 5.0, 5.0)); 120];
        // frames 5..=7 occluded (s_1 = 5 → 8), the last 22 frames too (s_19 = 100 → 97)
        for g in &mut gt[5..8] {
            *g = None;
        }
        for g in &mut gt[98..] {
            *g = None;
        }
        gt[97] = Some(b(2.0, 2.0, 5.0, 5.0));
        let s = tre_starts(&gt, 120);
        assert_eq!(s[1], 8);
        assert_eq!(s[19], 97);
        // a run starts from its own frame's box
        let r = runs(&[Protocol::Tre], &gt, 120);
        assert_eq!(r.len(), 20);
        assert_eq!((r[19].start, r[19].init), (97, b(2.0, 2.0, 5.0, 5.0)));
        assert_eq!(r[7].label(), "tre07");
        assert_eq!(r[7].suffix(), ".tre07");
    }

    /// Crossing's first box, 205,151,17,50 (OTB 1-based), by hand after shiftInitBB.m.
    #[test]
    fn sre_boxes_as_otb_makes_them() {
        let g = b(204.0, 150.0, 17.0, 50.0);
        let otb = |k| {
            let r = sre_box(g, k);
            [r.x + 1.0, r.y + 1.0, r.w, r.h]
        };
        // ceil(1.7) = 2, ceil(5) = 5
        assert_eq!(otb(0), [203.0, 151.0, 17.0, 50.0]);
        assert_eq!(otb(1), [207.0, 151.0, 17.0, 50.0]);
        assert_eq!(otb(2), [205.0, 146.0, 17.0, 50.0]);
        assert_eq!(otb(3), [205.0, 156.0, 17.0, 50.0]);
        // br = (221, 200); round(205 − 1.7) = 203, round(151 − 5) = 146
        assert_eq!(otb(4), [203.0, 146.0, 19.0, 55.0]);
        // round(221 + 1.7) = 223
        assert_eq!(otb(5), [205.0, 146.0, 19.0, 55.0]);
        assert_eq!(otb(6), [203.0, 151.0, 19.0, 55.0]);
        assert_eq!(otb(7), [205.0, 151.0, 19.0, 55.0]);
        // centre (213.5, 176); 0.8: w 13.6, h 40 → round(206.7, 156, 13.6, 40)
        assert_eq!(otb(8), [207.0, 156.0, 14.0, 40.0]);
        // 0.9: 15.3 × 45 → round(205.85, 153.5, 15.3, 45)
        assert_eq!(otb(9), [206.0, 154.0, 15.0, 45.0]);
        // 1.1: 18.7 × 55 → round(204.15, 148.5, 18.7, 55)
        assert_eq!(otb(10), [204.0, 149.0, 19.0, 55.0]);
        // 1.2: 20.4 × 60 → round(203.3, 146, 20.4, 60)
        assert_eq!(otb(11), [203.0, 146.0, 20.0, 60.0]);
        let r = runs(&[Protocol::Ope, Protocol::Sre], &[Some(g)], 1);
        assert_eq!(r.len(), 13);
        assert_eq!(
            (r[0].label(), r[0].suffix()),
            ("ope".to_string(), String::new())
        );
        assert!(r[1..].iter().all(|s| s.start == 0));
        assert_eq!(r[4].label(), "sre03");
        assert_eq!(r[12].init, sre_box(g, 11));
    }
}
