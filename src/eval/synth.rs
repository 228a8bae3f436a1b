//! A seeded generator of OTB sequences with exact ground truth: the embedded default data
//! of the README's main command and the tests' data.
//!
//! Every scenario is a 320×240 video over a textured background (a world texture larger
//! than the frame, so the camera can pan) with a target of two-colour structure:
//!
//! | name | what it tests |
//! |---|---|
//! | `smooth` | smooth curved motion |
//! | `occlusion` | passes fully behind an occluder (absent frames in the ground truth) |
//! | `distractor` | a similar-coloured second object crosses near the target |
//! | `scale` | the target grows to 2.2× and shrinks back |
//! | `fast` | 20–40 px per frame, bouncing off the borders |
//! | `illumination` | the light dims to 55 % and warms |
//! | `pan` | the camera pans, the target moves little on screen |
//! | `noise` | strong sensor noise and JPEG artefacts |

use crate::Rng;
use crate::error::Result;
use crate::eval::formats::format_box;
use crate::frame::Frame;
use crate::geometry::BBox;
use crate::rng::normal;
use rand::{Rng as _, SeedableRng};
use std::path::Path;

/// Every scenario's name.
pub const SCENARIOS: [&str; 8] = [
    "smooth",
    "occlusion",
    "distractor",
    "scale",
    "fast",
    "illumination",
    "pan",
    "noise",
];

/// Frame size of the synthetic set.
pub const WIDTH: u32 = 320;
pub const HEIGHT: u32 = 240;

/// A generated sequence.
pub struct SynthSequence {
    pub name: String,
    pub frames: Vec<Frame>,
    pub groundtruth: Vec<Option<BBox>>,
}

const WORLD_W: usize = 640;
const WORLD_H: usize = 400;

struct World {
    tex: Vec<[f32; 3]>,
}

impl World {
    fn new(rng: &mut Rng) -> World {
        // a few coloured sinusoids plus blocky noise: texture at several scales
        let waves: Vec<([f32; 3], f32, f32, f32)> = (0..6)
            .map(|_| {
                let c = [
                    rng.random_range(-50.0..50.0),
                    rng.random_range(-50.0..50.0),
                    rng.random_range(-50.0..50.0),
                ];
                (
                    c,
                    rng.random_range(0.01..0.08),
                    rng.random_range(0.01..0.08),
                    rng.random_range(0.0..std::f32::consts::TAU),
                )
            })
            .collect();
        let base = [
            rng.random_range(80.0..150.0),
            rng.random_range(80.0..150.0),
            rng.random_range(80.0..150.0),
        ];
        let blocks: Vec<[f32; 3]> = (0..(WORLD_W / 8 + 1) * (WORLD_H / 8 + 1))
            .map(|_| [normal(rng) * 12.0, normal(rng) * 12.0, normal(rng) * 12.0])
            .collect();
        let mut tex = Vec::with_capacity(WORLD_W * WORLD_H);
        for y in 0..WORLD_H {
            for x in 0..WORLD_W {
                let mut c = base;
                for (amp, fx, fy, ph) in &waves {
                    let s = (fx * x as f32 + fy * y as f32 + ph).sin();
                    for k in 0..3 {
                        c[k] += amp[k] * s;
                    }
                }
                let b = blocks[(y / 8) * (WORLD_W / 8 + 1) + x / 8];
                tex.push([c[0] + b[0], c[1] + b[1], c[2] + b[2]]);
            }
        }
        World { tex }
    }

    fn at(&self, x: i64, y: i64) -> [f32; 3] {
        let x = x.rem_euclid(WORLD_W as i64) as usize;
        let y = y.rem_euclid(WORLD_H as i64) as usize;
        self.tex[y * WORLD_W + x]
    }
}

/// A target's appearance: two colours (top/bottom) and a stripe.
#[derive(Clone, Copy)]
struct Look {
    top: [f32; 3],
    bottom: [f32; 3],
    stripe: [f32; 3],
}

impl Look {
    fn at(&self, u: f32, v: f32) -> [f32; 3] {
        // u, v in [0, 1) inside the box; elliptical silhouette is left to the box corners
        if (0.42..0.52).contains(&v) {
            self.stripe
        } else if v < 0.45 {
            self.top
        } else {
            let _ = u;
            self.bottom
        }
    }
}

fn paint(buf: &mut [f32], b: &BBox, look: &Look) {
    let (w, h) = (WIDTH as i64, HEIGHT as i64);
    let x0 = b.x.round() as i64;
    let y0 = b.y.round() as i64;
    let x1 = (b.x + b.w).round() as i64;
    let y1 = (b.y + b.h).round() as i64;
    for y in y0.max(0)..y1.min(h) {
        for x in x0.max(0)..x1.min(w) {
            let u = (x as f32 + 0.5 - b.x) / b.w;
            let v = (y as f32 + 0.5 - b.y) / b.h;
            // rounded silhouette: cut the corners
            let (du, dv) = (u - 0.5, v - 0.5);
            if du * du / 0.3 + dv * dv / 0.3 > 1.0 {
                continue;
            }
            let c = look.at(u, v);
            let i = 3 * (y * w + x) as usize;
            buf[i..i + 3].copy_from_slice(&c);
        }
    }
}

/// Where a scenario puts things in frame `t` of `n`.
struct Layout {
    centre: (f32, f32),
    size: (f32, f32),
    pan: (i64, i64),
    occluder: Option<BBox>,
    distractor: Option<BBox>,
}

/// The bouncing target of the `fast` scenario: position and velocity, stepped per frame.
struct Bounce {
    pos: (f32, f32),
    vel: (f32, f32),
}

impl Bounce {
    fn step(&mut self, (bw, bh): (f32, f32)) -> (f32, f32) {
        let (fx, fy) = (&mut self.pos.0, &mut self.pos.1);
        *fx += self.vel.0;
        *fy += self.vel.1;
        if *fx < bw || *fx > WIDTH as f32 - bw {
            self.vel.0 = -self.vel.0;
            *fx = fx.clamp(bw, WIDTH as f32 - bw);
        }
        if *fy < bh || *fy > HEIGHT as f32 - bh {
            self.vel.1 = -self.vel.1;
            *fy = fy.clamp(bh, HEIGHT as f32 - bh);
        }
        self.pos
    }
}

/// Scenario `name`'s layout of frame `t` of `n` (the target `base` size unless it scales).
fn layout(name: &str, t: usize, n: usize, base: (f32, f32), bounce: &mut Bounce) -> Layout {
    let tf = t as f32;
    let mut l = Layout {
        centre: (0.0, 0.0),
        size: base,
        pan: (0, 0),
        occluder: None,
        distractor: None,
    };
    l.centre = match name {
        "smooth" | "illumination" | "noise" => (
            160.0 + 100.0 * (tf / 14.0).sin(),
            120.0 + 60.0 * (tf / 9.0).sin(),
        ),
        "occlusion" => {
            l.occluder = Some(BBox::new(150.0, 0.0, 56.0, HEIGHT as f32));
            (40.0 + 3.2 * tf, 110.0 + 10.0 * (tf / 8.0).sin())
        }
        "distractor" => {
            l.distractor = Some(BBox::from_center(
                300.0 - 3.0 * tf,
                130.0 + 15.0 * (tf / 10.0).sin(),
                base.0,
                base.1,
            ));
            (90.0 + 0.8 * tf, 120.0 + 20.0 * (tf / 12.0).sin())
        }
        "scale" => {
            let s = 1.0 + 1.2 * (std::f32::consts::PI * tf / (n as f32 - 1.0)).sin();
            l.size = (24.0 * s, 32.0 * s);
            (160.0 + 30.0 * (tf / 20.0).sin(), 120.0)
        }
        "fast" => bounce.step(base),
        "pan" => {
            l.pan = ((4.0 * tf) as i64, (1.5 * tf) as i64);
            (
                140.0 + 20.0 * (tf / 15.0).sin(),
                120.0 + 10.0 * (tf / 11.0).cos(),
            )
        }
        _ => unreachable!("checked by generate"),
    };
    l
}

/// The noiseless picture of a layout (background, distractor, target, occluder) as RGB
/// floats, and whether the target is visible (not fully behind the occluder).
fn picture(world: &World, l: &Layout, b: &BBox, look: &Look, other: &Look) -> (Vec<f32>, bool) {
    let mut buf = vec![0f32; (WIDTH * HEIGHT * 3) as usize];
    for y in 0..HEIGHT as i64 {
        for x in 0..WIDTH as i64 {
            let c = world.at(x + l.pan.0, y + l.pan.1);
            let i = 3 * (y * WIDTH as i64 + x) as usize;
            buf[i..i + 3].copy_from_slice(&c);
        }
    }
    if let Some(d) = l.distractor {
        paint(&mut buf, &d, other);
    }
    paint(&mut buf, b, look);
    let mut visible = true;
    if let Some(o) = l.occluder {
        for y in 0..HEIGHT as i64 {
            for x in o.x as i64..(o.x + o.w) as i64 {
                let i = 3 * (y * WIDTH as i64 + x) as usize;
                let stripe = if (y / 6) % 2 == 0 { 70.0 } else { 95.0 };
                buf[i..i + 3].copy_from_slice(&[stripe, stripe * 0.9, stripe * 0.8]);
            }
        }
        // fully hidden: absent in the ground truth
        visible = !(b.x >= o.x && b.x + b.w <= o.x + o.w);
    }
    (buf, visible)
}

/// Generate one scenario. Unknown names give `None`.
pub fn generate(name: &str, seed: u64) -> Option<SynthSequence> {
    if !SCENARIOS.contains(&name) {
        return None;
    }
    let salt = SCENARIOS.iter().position(|s| *s == name).unwrap_or(0) as u64;
    let mut rng = Rng::seed_from_u64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ salt);
    let world = World::new(&mut rng);
    let hue = rng.random_range(0.0..1.0f32);
    let col = |h: f32, s: f32, v: f32| -> [f32; 3] {
        let (r, g, b) = hsv_to_rgb(h.rem_euclid(1.0), s, v);
        [r * 255.0, g * 255.0, b * 255.0]
    };
    let look = Look {
        top: col(hue, 0.85, 0.9),
        bottom: col(hue + 0.5, 0.7, 0.45),
        stripe: col(hue + 0.15, 0.2, 0.95),
    };
    let distractor_look = Look {
        top: col(hue + 0.02, 0.8, 0.85),
        bottom: col(hue + 0.52, 0.7, 0.5),
        stripe: col(hue + 0.15, 0.2, 0.9),
    };
    let n = 80usize;
    let base = (30.0f32, 40.0f32);
    let mut frames = Vec::with_capacity(n);
    let mut gt = Vec::with_capacity(n);
    let mut bounce = Bounce {
        pos: (60.0, 50.0),
        vel: (27.0, 19.0),
    };
    for t in 0..n {
        let l = layout(name, t, n, base, &mut bounce);
        let (gain, warm) = if name == "illumination" {
            let tf = t as f32;
            // (the same operation order as the reference sequences were made with)
            (
                1.0 - 0.45 * tf / (n as f32 - 1.0),
                30.0 * tf / (n as f32 - 1.0),
            )
        } else {
            (1.0f32, 0.0f32)
        };
        let b = BBox::from_center(l.centre.0, l.centre.1, l.size.0, l.size.1);
        let (buf, visible) = picture(&world, &l, &b, &look, &distractor_look);
        let noise = if name == "noise" { 22.0 } else { 3.0 };
        let rgb: Vec<u8> = buf
            .chunks(3)
            .flat_map(|c| {
                let px = [c[0] * gain + warm, c[1] * gain, c[2] * gain - warm];
                px.map(|v| (v + noise * normal(&mut rng)).round().clamp(0.0, 255.0) as u8)
            })
            .collect();
        let mut frame = Frame {
            width: WIDTH,
            height: HEIGHT,
            rgb,
        };
        if name == "noise" {
            frame = jpeg_roundtrip(&frame, 35);
        }
        frames.push(frame);
        gt.push(if visible {
            Some(b.clip_to(WIDTH, HEIGHT))
        } else {
            None
        });
    }
    Some(SynthSequence {
        name: name.to_string(),
        frames,
        groundtruth: gt,
    })
}

fn jpeg_roundtrip(f: &Frame, quality: u8) -> Frame {
    let mut bytes = Vec::new();
    let enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, quality);
    let ok = image::ImageEncoder::write_image(
        enc,
        &f.rgb,
        f.width,
        f.height,
        image::ExtendedColorType::Rgb8,
    )
    .is_ok();
    if !ok {
        return f.clone();
    }
    match image::load_from_memory(&bytes) {
        Ok(img) => Frame {
            width: f.width,
            height: f.height,
            rgb: img.into_rgb8().into_raw(),
        },
        Err(_) => f.clone(),
    }
}

fn hsv_to_rgb(h: f32, s: f32, v: f32) -> (f32, f32, f32) {
    let i = (h * 6.0).floor();
    let f = h * 6.0 - i;
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - f * s), v * (1.0 - (1.0 - f) * s));
    match (i as i32).rem_euclid(6) {
        0 => (v, t, p),
        1 => (q, v, p),
        2 => (p, v, t),
        3 => (p, q, v),
        4 => (t, p, v),
        _ => (v, p, q),
    }
}

impl SynthSequence {
    /// Write as an OTB folder `dir/<name>/img/0001.png … + groundtruth_rect.txt`.
    pub fn write_otb(&self, dir: &Path) -> Result<()> {
        let seq = dir.join(&self.name);
        let img = seq.join("img");
        std::fs::create_dir_all(&img).map_err(|e| crate::Error::io(&img, e))?;
        for (i, f) in self.frames.iter().enumerate() {
            f.save(&img.join(format!("{:04}.png", i + 1)))?;
        }
        let lines: String = self
            .groundtruth
            .iter()
            .map(|g| match g {
                Some(b) => format_box(b) + "\n",
                None => "NaN,NaN,NaN,NaN\n".to_string(),
            })
            .collect();
        let p = seq.join("groundtruth_rect.txt");
        std::fs::write(&p, lines).map_err(|e| crate::Error::io(&p, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_and_annotated() {
        let a = generate("occlusion", 1).unwrap();
        let b = generate("occlusion", 1).unwrap();
        assert!(a.frames[10] == b.frames[10]);
        assert_eq!(a.frames.len(), a.groundtruth.len());
        let absent = a.groundtruth.iter().filter(|g| g.is_none()).count();
        assert!((3..30).contains(&absent), "{absent} absent frames");
        assert!(generate("nope", 0).is_none());
        let c = generate("occlusion", 2).unwrap();
        assert!(a.frames[0] != c.frames[0]);
        // fast motion really is fast
        let f = generate("fast", 0).unwrap();
        let d = f.groundtruth[5]
            .unwrap()
            .center_distance(&f.groundtruth[6].unwrap());
        assert!((20.0..=40.0).contains(&d), "{d}");
    }
}
