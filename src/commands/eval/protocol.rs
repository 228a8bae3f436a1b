//! OTB's evaluation protocols (Wu, Lim, Yang, "Online Object Tracking: A Benchmark", CVPR
//! 2013) as `eval --protocol` makes its runs: every (variant, seed, sequence) becomes one run
//! per [`RunSpec`] — a protocol, the run's index in it, the frame it starts on and the box it
//! starts from. docs/protocols.md has the definitions and what was chosen where OTB's toolkit
//! leaves a choice.
//!
//! - OPE: one run from frame 0 and its ground-truth box.
//! - TRE: [`TRE_RUNS`] runs as OTB's `splitSeqTRE.m` chooses their start frames: over the
//!   frames whose ground-truth box OTB accepts, the last one that leaves at least
//!   [`TRE_MIN_FRAMES`] frames ends the range and 20 starts are spread over it (see
//!   [`tre_starts`]); each run tracks from its frame's ground truth to the end.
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

/// Whether OTB's `splitSeqTRE.m` lets a TRE segment start on a frame with ground truth `b`:
/// a finite box whose four numbers, in OTB's 1-based pixels, are all positive (`x + 1 > 0`,
/// `y + 1 > 0` here, where boxes are 0-based; `w > 0`, `h > 0`).
pub(super) fn tre_candidate(b: Option<BBox>) -> bool {
    b.is_some_and(|b| b.is_valid() && b.x + 1.0 > 0.0 && b.y + 1.0 > 0.0)
}

/// TRE's start frames for a sequence of `len` frames with ground truth `gt`, as OTB's
/// `splitSeqTRE.m` (segNum = 20, minNum = 20) chooses them:
///
/// 1. the candidates `c_1 < c_2 < …` are the frames whose box [`tre_candidate`] accepts;
/// 2. `E` is the largest `e` with `len − c_e ≥ 20` (0-based `c_e`: the segment from there
///    keeps at least 20 frames);
/// 3. OTB's starts are `c` at the 1-based positions `floor(1 : E/19 : E)` and then `E`;
///    `floor(1 + k·E/19) = 1 + floor(k·E/19)`, so here, 0-based, run `k < 19` starts on
///    `c[floor(k·E/19)]` and run 19 on `c[E − 1]`.
///
/// For `E ≥ 19` the colon range has 19 terms and this is OTB's list exactly. For `E < 19`
/// (a sequence with fewer than 38 frames of accepted boxes) the range has fewer terms, so
/// OTB runs fewer than 20 segments; here run `k` past the range's end falls on
/// `floor(k·E/19) = E − 1`, the last start repeated, so that a sequence always has 20
/// segments. When no candidate leaves 20 frames (`len < 20`; OTB's toolkit stops with an
/// error there) every run starts on the first candidate. A first box that OTB does not
/// accept (one reaching a pixel or more past the left or top edge) moves run 0 to the next
/// frame it accepts, as in OTB. The files of OTB's `initOmit/` folder, which name frames of
/// OTB's own sequences, are not read.
pub(super) fn tre_starts(gt: &[Option<BBox>], len: usize) -> Vec<usize> {
    let cands: Vec<usize> = (0..len)
        .filter(|&i| tre_candidate(gt.get(i).copied().flatten()))
        .collect();
    if cands.is_empty() {
        return vec![0; TRE_RUNS];
    }
    let e = cands
        .iter()
        .rposition(|&c| len - c >= TRE_MIN_FRAMES)
        .map_or(1, |p| p + 1);
    (0..TRE_RUNS)
        .map(|k| {
            if k + 1 == TRE_RUNS {
                cands[e - 1]
            } else {
                cands[k * e / (TRE_RUNS - 1)]
            }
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

    /// OTB's starts, 0-based, for two lengths whose every frame has a box: L = 45 (E = 26:
    /// floor(1 + k·26/19) − 1) and L = 120 (Crossing; E = 101: floor(1 + k·101/19) − 1); the
    /// last leaves exactly 20 frames.
    #[test]
    fn tre_starts_are_otbs_split_seq_tre() {
        let gt = vec![Some(b(1.0, 1.0, 5.0, 5.0)); 120];
        assert_eq!(
            tre_starts(&gt[..45], 45),
            [
                0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 15, 16, 17, 19, 20, 21, 23, 24, 25
            ]
        );
        let s = tre_starts(&gt, 120);
        assert_eq!(
            s,
            [
                0, 5, 10, 15, 21, 26, 31, 37, 42, 47, 53, 58, 63, 69, 74, 79, 85, 90, 95, 100
            ]
        );
        assert_eq!(120 - s[19], TRE_MIN_FRAMES);
        // L = 30: E = 11, OTB's range has 18 terms and then 11; runs 18 and 19 both start
        // on the last start, 10
        assert_eq!(
            tre_starts(&gt[..30], 30),
            [0, 0, 1, 1, 2, 2, 3, 4, 4, 5, 5, 6, 6, 7, 8, 8, 9, 9, 10, 10]
        );
        // shorter than 20 frames: every run from the first frame
        assert_eq!(tre_starts(&gt[..15], 15), vec![0; 20]);
    }

    /// Frames without a box OTB accepts are dropped before the starts are spread: L = 60,
    /// no box on frames 5…8 and 38…44, frame 1's box at x = −1 (OTB's x = 0, refused) and
    /// frame 2's at x = −0.5 (OTB's 0.5, kept). Candidates 0, 2, 3, 4, 9…37, 45…59; the last
    /// with 20 frames left is 37, the 33rd (E = 33); run k starts on candidate
    /// floor(k·33/19), run 19 on the 33rd.
    #[test]
    fn tre_starts_skip_frames_without_an_accepted_box() {
        let mut gt = vec![Some(b(1.0, 1.0, 5.0, 5.0)); 60];
        for i in (5..9).chain(38..45) {
            gt[i] = None;
        }
        gt[1] = Some(b(-1.0, 3.0, 5.0, 5.0));
        gt[2] = Some(b(-0.5, 3.0, 5.0, 5.0));
        gt[37] = Some(b(2.0, 2.0, 5.0, 5.0));
        let s = tre_starts(&gt, 60);
        assert_eq!(
            s,
            [
                0, 2, 4, 10, 11, 13, 15, 17, 18, 20, 22, 24, 25, 27, 29, 31, 32, 34, 36, 37
            ]
        );
        // a run starts from its own frame's box
        let r = runs(&[Protocol::Tre], &gt, 60);
        assert_eq!(r.len(), 20);
        assert_eq!((r[19].start, r[19].init), (37, b(2.0, 2.0, 5.0, 5.0)));
        assert_eq!((r[1].start, r[1].init), (2, b(-0.5, 3.0, 5.0, 5.0)));
        assert_eq!(r[7].label(), "tre07");
        assert_eq!(r[7].suffix(), ".tre07");
    }

    /// OTB's boxes (1-based) of a box whose 10 % is fractional in both directions, one with
    /// fractions below ½ (23 × 31: 2.3 and 3.1, where `ceil` gives 3 and 4, `round` 2 and 3)
    /// and one above (27 × 46: 2.7 and 4.6, where `floor` and `round` differ), and of the
    /// same 23 × 31 box at the frame's top-left corner, where the boxes reach outside the
    /// frame (left as computed here; the tracker clips a first box to the frame). By hand
    /// after shiftInitBB.m.
    #[test]
    fn sre_boxes_round_as_otb_at_fractional_shifts_and_the_edge() {
        let otb = |g: [f32; 4], k| {
            let r = sre_box(b(g[0] - 1.0, g[1] - 1.0, g[2], g[3]), k);
            [r.x + 1.0, r.y + 1.0, r.w, r.h]
        };
        let cases: [([f32; 4], [[f32; 4]; 12]); 3] = [
            (
                // shifts ceil(2.3) = 3, ceil(3.1) = 4; bottom-right corner (63, 91):
                // round(38.7) = 39, round(57.9) = 58, round(65.3) = 65, round(94.1) = 94;
                // centre (52.5, 76.5)
                [41.0, 61.0, 23.0, 31.0],
                [
                    [38.0, 61.0, 23.0, 31.0],
                    [44.0, 61.0, 23.0, 31.0],
                    [41.0, 57.0, 23.0, 31.0],
                    [41.0, 65.0, 23.0, 31.0],
                    [39.0, 58.0, 25.0, 34.0],
                    [41.0, 58.0, 25.0, 34.0],
                    [39.0, 61.0, 25.0, 34.0],
                    [41.0, 61.0, 25.0, 34.0],
                    // 18.4 × 24.8 from (43.3, 64.1)
                    [43.0, 64.0, 18.0, 25.0],
                    // 20.7 × 27.9 from (42.15, 62.55)
                    [42.0, 63.0, 21.0, 28.0],
                    // 25.3 × 34.1 from (39.85, 59.45)
                    [40.0, 59.0, 25.0, 34.0],
                    // 27.6 × 37.2 from (38.7, 57.9)
                    [39.0, 58.0, 28.0, 37.0],
                ],
            ),
            (
                // shifts ceil(2.7) = 3, ceil(4.6) = 5; corner (67, 106): round(38.3) = 38,
                // round(56.4) = 56, round(69.7) = 70, round(110.6) = 111; centre (54.5, 84)
                [41.0, 61.0, 27.0, 46.0],
                [
                    [38.0, 61.0, 27.0, 46.0],
                    [44.0, 61.0, 27.0, 46.0],
                    [41.0, 56.0, 27.0, 46.0],
                    [41.0, 66.0, 27.0, 46.0],
                    [38.0, 56.0, 30.0, 51.0],
                    [41.0, 56.0, 30.0, 51.0],
                    [38.0, 61.0, 30.0, 51.0],
                    [41.0, 61.0, 30.0, 51.0],
                    // 21.6 × 36.8 from (43.7, 65.6)
                    [44.0, 66.0, 22.0, 37.0],
                    // 24.3 × 41.4 from (42.35, 63.3)
                    [42.0, 63.0, 24.0, 41.0],
                    // 29.7 × 50.6 from (39.65, 58.7)
                    [40.0, 59.0, 30.0, 51.0],
                    // 32.4 × 55.2 from (38.3, 56.4)
                    [38.0, 56.0, 32.0, 55.0],
                ],
            ),
            (
                // at the corner: round(1 − 2.3) = −1, round(1 − 3.1) = −2; centre (12.5, 16.5)
                [1.0, 1.0, 23.0, 31.0],
                [
                    [-2.0, 1.0, 23.0, 31.0],
                    [4.0, 1.0, 23.0, 31.0],
                    [1.0, -3.0, 23.0, 31.0],
                    [1.0, 5.0, 23.0, 31.0],
                    [-1.0, -2.0, 25.0, 34.0],
                    [1.0, -2.0, 25.0, 34.0],
                    [-1.0, 1.0, 25.0, 34.0],
                    [1.0, 1.0, 25.0, 34.0],
                    [3.0, 4.0, 18.0, 25.0],
                    [2.0, 3.0, 21.0, 28.0],
                    // round(−0.15) = 0, round(−1.05) = −1
                    [0.0, -1.0, 25.0, 34.0],
                    [-1.0, -2.0, 28.0, 37.0],
                ],
            ),
        ];
        for (g, want) in cases {
            for (k, w) in want.iter().enumerate() {
                assert_eq!(otb(g, k), *w, "{g:?} {}", SRE[k]);
            }
        }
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
