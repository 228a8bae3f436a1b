//! The video and Y4M decoders against an independent reference: a clip of known colours
//! (four solid frames, then a square moving over a grey ground) encoded by ffmpeg, decoded
//! by ffmpeg itself to raw RGB (`-pix_fmt rgb24`, its BT.601 limited-range conversion) and by
//! our two paths (a video file through the ffmpeg child and our Y4M reader, 4:2:0; a 4:4:4
//! Y4M file through the Y4M reader alone), compared pixel for pixel. Needs ffmpeg: SKIP
//! without it, a failure under LLNF_REQUIRE_FFMPEG=1 (CI).

mod common;

use llnf_track::Frame;
use llnf_track::eval::runner::FrameSource;
use llnf_track::frame::Y4mReader;
use std::path::Path;

const W: u32 = 96;
const H: u32 = 64;
/// Frames 0–3: one colour each (a saturated red, green and blue, where BT.601 and BT.709
/// differ by 10–40 levels, and a light grey).
const SOLID: [[u8; 3]; 4] = [[200, 30, 40], [40, 180, 60], [30, 50, 200], [220, 220, 220]];
/// Frames 4–7: a 16 × 16 square of `SQUARE` at x = 16 + 16·k (k = 0…3), y = 24, on `GROUND`.
const SQUARE: [u8; 3] = [230, 200, 40];
const GROUND: [u8; 3] = [90, 90, 90];
const FRAMES: usize = 8;

/// Where frame `i`'s square is (x, y, size), none on the solid frames.
fn square(i: usize) -> Option<(u32, u32, u32)> {
    (i >= 4).then(|| (16 + 16 * (i as u32 - 4), 24, 16))
}

fn scene(i: usize) -> Frame {
    let mut rgb = Vec::with_capacity((W * H * 3) as usize);
    for y in 0..H {
        for x in 0..W {
            let c = match square(i) {
                None => SOLID[i],
                Some((sx, sy, s)) if (sx..sx + s).contains(&x) && (sy..sy + s).contains(&y) => {
                    SQUARE
                }
                Some(_) => GROUND,
            };
            rgb.extend_from_slice(&c);
        }
    }
    Frame::from_rgb(W, H, rgb).unwrap()
}

/// ffmpeg's own decoding of `clip` to 8-bit RGB, one `Vec` per frame.
fn reference(clip: &Path) -> Vec<Vec<u8>> {
    let raw = common::ffmpeg_output(&[
        "-i",
        clip.to_str().unwrap(),
        "-f",
        "rawvideo",
        "-pix_fmt",
        "rgb24",
        "-",
    ]);
    let n = (W * H * 3) as usize;
    assert_eq!(
        raw.len(),
        FRAMES * n,
        "ffmpeg's rgb24 of {}",
        clip.display()
    );
    raw.chunks(n).map(<[u8]>::to_vec).collect()
}

/// Frame by frame, every pixel within `tol` of ffmpeg's on each channel; the largest
/// difference seen.
fn compare(what: &str, ours: &[Frame], theirs: &[Vec<u8>], tol: u8) -> u8 {
    assert_eq!(ours.len(), theirs.len(), "{what}: frames");
    let mut worst = 0;
    for (i, (f, r)) in ours.iter().zip(theirs).enumerate() {
        assert_eq!((f.width, f.height), (W, H), "{what}: frame {i}");
        for y in 0..H {
            for x in 0..W {
                let k = ((y * W + x) * 3) as usize;
                let (a, b) = (f.pixel(x, y), &r[k..k + 3]);
                let d = (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap();
                assert!(
                    d <= tol,
                    "{what}: frame {i} pixel ({x}, {y}): ours {a:?}, ffmpeg's {b:?} (tolerance {tol})"
                );
                worst = worst.max(d);
            }
        }
    }
    eprintln!("{what}: largest difference from ffmpeg's rgb24 {worst}");
    worst
}

/// The frames where `SQUARE`'s colour covers a 16 × 16 box, and where that box is.
fn squares_found(frames: &[Frame]) -> Vec<Option<(u32, u32, u32, u32)>> {
    frames
        .iter()
        .map(|f| {
            let mut b: Option<(u32, u32, u32, u32)> = None;
            for y in 0..H {
                for x in 0..W {
                    let p = f.pixel(x, y);
                    if (0..3).all(|c| p[c].abs_diff(SQUARE[c]) <= 12) {
                        let (x0, y0, x1, y1) = b.unwrap_or((x, y, x, y));
                        b = Some((x0.min(x), y0.min(y), x1.max(x), y1.max(y)));
                    }
                }
            }
            b
        })
        .collect()
}

/// The decoded colours are the scene's (through BT.601 and back), the square in the frames
/// and at the places it was drawn in.
fn check_scene(what: &str, frames: &[Frame]) {
    for (i, c) in SOLID.iter().enumerate() {
        let p = frames[i].pixel(W / 2, H / 2);
        let d = (0..3).map(|k| p[k].abs_diff(c[k])).max().unwrap();
        assert!(d <= 3, "{what}: frame {i} is {p:?}, drawn {c:?}");
    }
    let found = squares_found(frames);
    for (i, f) in found.iter().enumerate() {
        let want = square(i).map(|(x, y, s)| (x, y, x + s - 1, y + s - 1));
        assert_eq!(*f, want, "{what}: frame {i}: the square's box");
    }
}

#[test]
fn decoders_match_ffmpegs_rgb24() {
    if !common::ffmpeg("decoders_match_ffmpegs_rgb24") {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    for i in 0..FRAMES {
        scene(i)
            .save(&d.path().join(format!("{:04}.png", i + 1)))
            .unwrap();
    }
    let pngs = d.path().join("%04d.png");
    let (mkv, y4m) = (d.path().join("clip.mkv"), d.path().join("clip444.y4m"));
    // FFV1 is lossless: both sides decode the same 4:2:0 planes
    common::ffmpeg_output(&[
        "-framerate",
        "25",
        "-i",
        pngs.to_str().unwrap(),
        "-c:v",
        "ffv1",
        "-pix_fmt",
        "yuv420p",
        mkv.to_str().unwrap(),
    ]);
    common::ffmpeg_output(&[
        "-framerate",
        "25",
        "-i",
        pngs.to_str().unwrap(),
        "-pix_fmt",
        "yuv444p",
        "-f",
        "yuv4mpegpipe",
        y4m.to_str().unwrap(),
    ]);

    // the video file: ffmpeg's child to a 4:2:0 Y4M pipe, our Y4M reader
    let mut src = FrameSource::video(&mkv).unwrap();
    let mut video = Vec::new();
    while let Some(dec) = src.next_frame() {
        video.push(dec.frame.unwrap());
    }
    drop(src);
    // the 4:4:4 Y4M file, our reader alone
    let file = std::io::BufReader::new(std::fs::File::open(&y4m).unwrap());
    let mut r = Y4mReader::new(file, "clip444.y4m").unwrap();
    let mut y4m_frames = Vec::new();
    while let Some(f) = r.next_frame() {
        y4m_frames.push(f.unwrap());
    }

    // every pixel within the conversions' rounding (ours in floating point, swscale's in
    // fixed point): measured 0 levels on 4:4:4 and 2 on 4:2:0 (the square lies on the
    // chroma grid, so our nearest-neighbour chroma and swscale's agree at its edges too)
    compare("Y4M 4:4:4", &y4m_frames, &reference(&y4m), 1);
    compare("video 4:2:0", &video, &reference(&mkv), 2);
    check_scene("Y4M 4:4:4", &y4m_frames);
    check_scene("video 4:2:0", &video);
}
