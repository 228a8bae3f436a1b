//! Tests of the cue list: the fusion loop, the floors, the margins.

use super::*;
use crate::frame::Frame;
use crate::geometry::BBox;

/// A cue with fixed scores over the cells, floors and margins.
struct Fixed {
    weight: f32,
    scores: Vec<f32>,
    floor: f32,
}

impl Cue for Fixed {
    fn weight(&self) -> f32 {
        self.weight
    }
    fn score(&mut self, _v: &mut View, out: &mut [f32]) {
        out.copy_from_slice(&self.scores);
    }
    fn floor(&self, _gate: Gate) -> Floor {
        Floor::at_least(self.floor)
    }
    fn beats(&self, cur: f32) -> f32 {
        cur + 0.1
    }
    fn confidence(&self, x: f32) -> Option<f32> {
        Some(x)
    }
}

fn cues(list: Vec<Box<dyn Cue>>) -> Cues {
    Cues {
        scores: vec![Vec::new(); list.len()],
        list,
        fused: Vec::new(),
    }
}

/// `run` on a 4×4-cell window of 8×8 px centred at (4, 4), the box 4×4 px.
fn in_window<R>(run: impl FnOnce(&mut View) -> R) -> R {
    let frame = Frame::from_rgb(8, 8, vec![0; 8 * 8 * 3]).unwrap();
    let contrast = |_: &BBox| 0.0;
    let f = Fusion {
        frame: &frame,
        pred: BBox::new(0.0, 0.0, 4.0, 4.0),
        llnf_box: BBox::new(0.0, 0.0, 4.0, 4.0),
        contrast: &contrast,
        init_score: 1.0,
        lost: false,
        width: 8,
        height: 8,
    };
    let mut grey = GreyPlane::default();
    let geom = PatchGeom {
        cx: 4.0,
        cy: 4.0,
        src_w: 8.0,
        src_h: 8.0,
        cells_w: 4,
        cells_h: 4,
    };
    let mut v = View {
        fusion: &f,
        grey: &mut grey,
        geom,
        size: (4.0, 4.0),
    };
    run(&mut v)
}

/// The peak of a 4×4 window whose cues are `a` (weight 0.75) and `b` (0.25).
fn peak_of(c: &mut Cues) -> Peak {
    in_window(|v| c.peak(v))
}

fn two(a: Vec<f32>, b: Vec<f32>, floors: (f32, f32)) -> Cues {
    cues(vec![
        Box::new(Fixed {
            weight: 0.75,
            scores: a,
            floor: floors.0,
        }),
        Box::new(Fixed {
            weight: 0.25,
            scores: b,
            floor: floors.1,
        }),
    ])
}

/// The fused score is the weighted sum of the cues, the peak its best cell, and the
/// peak keeps each cue's own value there: the cue with the highest cell alone does not
/// decide it.
#[test]
fn the_peak_is_the_best_weighted_sum_with_each_cues_value_at_it() {
    let mut a = vec![0.0; 16];
    let mut b = vec![0.0; 16];
    // cell (1, 0): a alone high; cell (2, 1): both fairly high
    a[1] = 1.0;
    (a[6], b[6]) = (0.8, 0.9);
    b[1] = -1.0;
    let mut c = two(a, b, (0.5, 0.5));
    let p = peak_of(&mut c);
    assert_eq!(p.score, 0.75 * 0.8 + 0.25 * 0.9);
    assert_eq!((p.values[0], p.values[1]), (0.8, 0.9));
    assert_eq!(p.window, (4.0, 4.0));
    // cell 2 of 4 is two cells right of the centre (2 px a cell), cell 1 one down; the
    // neighbours are 0, so the parabola keeps the cell
    assert_eq!((p.cx, p.cy), (4.0 + 2.0 * 2.0, 6.0));
    assert_eq!(c.weakest(&p), 0.8);
    assert_eq!(c.flag(&p), 0.8);
}

/// Floors are asked of every cue: the mask names the cues below theirs, a peak is
/// clear only when none is, and another size beats the current one only on every cue.
#[test]
fn every_cue_is_held_to_its_floor_and_margin() {
    let mut a = vec![0.0; 16];
    let mut b = vec![0.0; 16];
    (a[0], b[0]) = (0.6, 0.4);
    let mut c = two(a, b, (0.5, 0.5));
    let p = peak_of(&mut c);
    assert_eq!(c.below(&p, Gate::Doubt), 0b10);
    assert!(!c.clear(&p, Gate::Far));
    let mut q = p;
    q.values[1] = 0.5;
    assert!(c.clear(&q, Gate::Far), "at the floor passes");
    assert!(
        !Floor {
            value: 0.5,
            strict: true
        }
        .passes(0.5)
    );
    // margins of 0.1 over the current size's values, and the gate's floors
    let cur = q;
    let mut other = cur;
    other.values = [0.71, 0.61, 0.0, 0.0];
    assert!(c.beats(&other, &cur, None));
    other.values[1] = 0.59;
    assert!(!c.beats(&other, &cur, None), "one cue short of its margin");
    let mut low = cur;
    low.values = [0.2, 0.2, 0.0, 0.0];
    let mut up = low;
    up.values = [0.35, 0.35, 0.0, 0.0];
    assert!(c.beats(&up, &low, None));
    assert!(
        !c.beats(&up, &low, Some(Gate::Reacquire)),
        "under the floors"
    );
}

/// A cue of weight 0 is not read, adds nothing to the fused score and takes no part in
/// the floors or the confidence.
#[test]
fn a_cue_of_weight_zero_is_not_read() {
    let mut a = vec![0.0; 16];
    a[5] = 0.9;
    let mut c = cues(vec![
        Box::new(Fixed {
            weight: 1.0,
            scores: a,
            floor: 0.5,
        }),
        Box::new(Fixed {
            weight: 0.0,
            scores: vec![f32::NAN; 16],
            floor: 0.5,
        }),
    ]);
    let p = peak_of(&mut c);
    assert_eq!((p.score, p.values[1]), (0.9, 0.0));
    assert_eq!(c.below(&p, Gate::Doubt), 0);
    assert_eq!(c.weakest(&p), 0.9);
}

/// A cue that records what [`Cue::distractor`] tells it.
struct Told {
    fixed: Fixed,
    told: std::sync::Arc<std::sync::Mutex<Vec<(f32, f32)>>>,
}

impl Cue for Told {
    fn weight(&self) -> f32 {
        self.fixed.weight()
    }
    fn score(&mut self, v: &mut View, out: &mut [f32]) {
        self.fixed.score(v, out)
    }
    fn floor(&self, gate: Gate) -> Floor {
        self.fixed.floor(gate)
    }
    fn beats(&self, cur: f32) -> f32 {
        self.fixed.beats(cur)
    }
    fn confidence(&self, x: f32) -> Option<f32> {
        self.fixed.confidence(x)
    }
    fn distractor(&mut self, far: f32, flag_far: f32) {
        self.told.lock().unwrap().push((far, flag_far));
    }
}

/// The distractor's measure: each cue's best value one mean side or more from the fused
/// peak, the flag cue's beside it; a higher value nearer the peak is not a distractor.
#[test]
fn a_cue_is_told_the_best_values_one_side_from_the_peak() {
    let (mut a, mut b) = (vec![0.0; 16], vec![0.0; 16]);
    // the peak at the window's centre (cell 0); 2 px a cell, the box 4 × 4 px: cells two
    // columns or two rows away are one side (4 px) from it, cell 5 (diagonal) is not
    (a[0], b[0]) = (0.9, 0.9);
    b[5] = 0.95;
    a[2] = 0.3;
    b[10] = 0.7;
    a[8] = 0.2;
    let told = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let mut c = cues(vec![
        Box::new(Fixed {
            weight: 0.75,
            scores: a,
            floor: 0.5,
        }),
        Box::new(Told {
            fixed: Fixed {
                weight: 0.25,
                scores: b,
                floor: 0.5,
            },
            told: told.clone(),
        }),
    ]);
    let p = in_window(|v| {
        let p = c.peak(v);
        c.distractors(v, &p);
        p
    });
    assert_eq!((p.cx, p.cy), (4.0, 4.0));
    assert_eq!(*told.lock().unwrap(), vec![(0.7, 0.3)]);
}
