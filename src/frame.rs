//! Frames and where they come from: an OTB image folder (`img/*.jpg|png`, sorted by name),
//! decoded one at a time (frames are streamed, never all held).

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// One RGB frame, 8 bits per channel, rows top to bottom, packed `r g b r g b …`.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
}

impl Frame {
    /// A frame from packed RGB bytes; `rgb.len()` must be `3 · width · height`.
    pub fn from_rgb(width: u32, height: u32, rgb: Vec<u8>) -> Result<Frame> {
        if width == 0 || height == 0 || rgb.len() != 3 * width as usize * height as usize {
            return Err(Error::Input(format!(
                "frame buffer of {} bytes does not match {width}x{height} RGB",
                rgb.len()
            )));
        }
        Ok(Frame { width, height, rgb })
    }

    /// The RGB triple at `(x, y)`; the caller keeps `x < width`, `y < height`.
    #[inline]
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = 3 * (y as usize * self.width as usize + x as usize);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Decode an image file (JPEG or PNG; grayscale and RGBA are converted to RGB).
    pub fn load(path: &Path) -> Result<Frame> {
        let img = image::open(path).map_err(|e| Error::Frame {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        let rgb = img.into_rgb8();
        let (w, h) = rgb.dimensions();
        if w == 0 || h == 0 {
            return Err(Error::Frame {
                path: path.to_path_buf(),
                reason: "image has no pixels".into(),
            });
        }
        Ok(Frame {
            width: w,
            height: h,
            rgb: rgb.into_raw(),
        })
    }

    /// Encode to a PNG or JPEG file (by extension).
    pub fn save(&self, path: &Path) -> Result<()> {
        image::save_buffer(
            path,
            &self.rgb,
            self.width,
            self.height,
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| Error::Frame {
            path: path.to_path_buf(),
            reason: format!("cannot write: {e}"),
        })
    }
}

/// The frame files of a folder: `.jpg`, `.jpeg`, `.png` (any case), sorted by file name.
pub fn list_frames(dir: &Path) -> Result<Vec<PathBuf>> {
    let rd = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut files: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.is_file()
                && p.extension()
                    .and_then(|e| e.to_str())
                    .map(|e| matches!(e.to_ascii_lowercase().as_str(), "jpg" | "jpeg" | "png"))
                    .unwrap_or(false)
        })
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(Error::Sequence {
            path: dir.to_path_buf(),
            reason: "no frames (.jpg/.png) in this folder".into(),
        });
    }
    Ok(files)
}

/// A YUV4MPEG2 (Y4M) stream: what `ffmpeg -f yuv4mpegpipe` writes, so any video works
/// without a video library. 8-bit 4:2:0 (any siting), 4:2:2, 4:4:4 and mono; BT.601
/// limited range (ffmpeg's default for Y4M), chroma upsampled by nearest neighbour.
pub struct Y4mReader<R: std::io::BufRead> {
    input: R,
    pub width: u32,
    pub height: u32,
    chroma: Chroma,
    buf: Vec<u8>,
    frames_read: usize,
    name: String,
}

/// The largest Y4M frame read: 16384 pixels a side, 64 megapixels (8K × 8K), refused before
/// anything is allocated.
pub const MAX_SIDE: u32 = 16_384;
pub const MAX_PIXELS: u64 = 64_000_000;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Chroma {
    C420,
    C422,
    C444,
    Mono,
}

impl<R: std::io::BufRead> Y4mReader<R> {
    /// Read the stream header. `name` is used in error messages (a path, or "stdin").
    pub fn new(mut input: R, name: &str) -> Result<Self> {
        let err = |reason: String| Error::Frame {
            path: PathBuf::from(name),
            reason,
        };
        let mut line = Vec::new();
        input
            .read_until(b'\n', &mut line)
            .map_err(|e| err(e.to_string()))?;
        let header = String::from_utf8_lossy(&line);
        let mut it = header.trim_end().split(' ');
        if it.next() != Some("YUV4MPEG2") {
            return Err(err("not a Y4M stream (no YUV4MPEG2 header)".into()));
        }
        let (mut w, mut h, mut chroma) = (0u32, 0u32, Chroma::C420);
        for tok in it {
            // the tag is the first character, whatever its width in bytes
            let Some(k) = tok.chars().next() else {
                continue;
            };
            let v = &tok[k.len_utf8()..];
            match k {
                'W' => w = v.parse().map_err(|_| err(format!("bad width {v:?}")))?,
                'H' => h = v.parse().map_err(|_| err(format!("bad height {v:?}")))?,
                'C' => {
                    chroma = match v {
                        // 8-bit 4:2:0 and its chroma sitings
                        "420" | "420jpeg" | "420paldv" | "420mpeg2" => Chroma::C420,
                        "422" => Chroma::C422,
                        "444" => Chroma::C444,
                        "mono" => Chroma::Mono,
                        other if other.contains('p') => {
                            return Err(err(format!(
                                "colour space C{other}: more than 8 bits per sample is not supported; convert with ffmpeg -pix_fmt yuv420p"
                            )));
                        }
                        other => {
                            return Err(err(format!(
                                "colour space C{other} not supported (8-bit 420, 422, 444, mono)"
                            )));
                        }
                    }
                }
                _ => {}
            }
        }
        if w == 0 || h == 0 {
            return Err(err("header has no W/H".into()));
        }
        if w > MAX_SIDE || h > MAX_SIDE || w as u64 * h as u64 > MAX_PIXELS {
            return Err(err(format!(
                "frame size {w}x{h} is beyond what is read ({MAX_SIDE} pixels a side, {} megapixels)",
                MAX_PIXELS / 1_000_000
            )));
        }
        Ok(Y4mReader {
            input,
            width: w,
            height: h,
            chroma,
            buf: Vec::new(),
            frames_read: 0,
            name: name.to_string(),
        })
    }

    fn plane_sizes(&self) -> (usize, usize, usize) {
        let (w, h) = (self.width as usize, self.height as usize);
        match self.chroma {
            Chroma::C420 => (w * h, w.div_ceil(2), h.div_ceil(2)),
            Chroma::C422 => (w * h, w.div_ceil(2), h),
            Chroma::C444 => (w * h, w, h),
            Chroma::Mono => (w * h, 0, 0),
        }
    }

    /// The next frame as RGB, `None` at the end of the stream.
    pub fn next_frame(&mut self) -> Option<Result<Frame>> {
        self.frames_read += 1;
        let err = |s: &Self, reason: String| Error::Frame {
            path: PathBuf::from(format!("{} frame {}", s.name, s.frames_read)),
            reason,
        };
        let mut line = Vec::new();
        match self.input.read_until(b'\n', &mut line) {
            Ok(0) => return None,
            Ok(_) if line.starts_with(b"FRAME") => {}
            Ok(_) => return Some(Err(err(self, "expected a FRAME marker".into()))),
            Err(e) => return Some(Err(err(self, e.to_string()))),
        }
        let (ny, cw, ch) = self.plane_sizes();
        self.buf.resize(ny + 2 * cw * ch, 0);
        if let Err(e) = self.input.read_exact(&mut self.buf) {
            return Some(Err(err(self, format!("truncated frame: {e}"))));
        }
        let (w, h) = (self.width as usize, self.height as usize);
        let mut rgb = vec![0u8; 3 * w * h];
        let (sx, sy) = (
            if cw == 0 { 1 } else { w.div_ceil(cw.max(1)) },
            if ch == 0 { 1 } else { h.div_ceil(ch.max(1)) },
        );
        for y in 0..h {
            for x in 0..w {
                let yy = self.buf[y * w + x] as f32;
                let (u, v) = if cw == 0 {
                    (128.0, 128.0)
                } else {
                    let ci = (y / sy) * cw + x / sx;
                    (self.buf[ny + ci] as f32, self.buf[ny + cw * ch + ci] as f32)
                };
                let c = 1.164 * (yy - 16.0);
                let (d, e) = (u - 128.0, v - 128.0);
                let px = [c + 1.596 * e, c - 0.392 * d - 0.813 * e, c + 2.017 * d];
                for k in 0..3 {
                    rgb[3 * (y * w + x) + k] = px[k].round().clamp(0.0, 255.0) as u8;
                }
            }
        }
        Some(Ok(Frame {
            width: self.width,
            height: self.height,
            rgb,
        }))
    }
}

#[cfg(test)]
mod y4m_tests {
    use super::*;

    /// A Y4M stream written here: 4:2:0 and 4:4:4, a grey and a red frame.
    fn stream(chroma: &str, w: usize, h: usize) -> Vec<u8> {
        let mut s = format!("YUV4MPEG2 W{w} H{h} F25:1 Ip A1:1 C{chroma}\n").into_bytes();
        let (cw, ch) = if chroma == "444" {
            (w, h)
        } else {
            (w.div_ceil(2), h.div_ceil(2))
        };
        for (y, u, v) in [(126u8, 128u8, 128u8), (81, 90, 240)] {
            s.extend(b"FRAME\n");
            s.extend(std::iter::repeat_n(y, w * h));
            s.extend(std::iter::repeat_n(u, cw * ch));
            s.extend(std::iter::repeat_n(v, cw * ch));
        }
        s
    }

    #[test]
    fn reads_420_and_444() {
        for c in ["420jpeg", "444"] {
            let data = stream(c, 5, 3);
            let mut r = Y4mReader::new(std::io::Cursor::new(data), "test.y4m").unwrap();
            assert_eq!((r.width, r.height), (5, 3));
            let grey = r.next_frame().unwrap().unwrap();
            let p = grey.pixel(4, 2);
            assert!(p.iter().all(|&v| (v as i32 - 128).abs() <= 1), "{p:?}");
            let red = r.next_frame().unwrap().unwrap();
            let q = red.pixel(0, 0);
            assert!(q[0] > 230 && q[1] < 30 && q[2] < 30, "{q:?}");
            assert!(r.next_frame().is_none());
        }
    }

    #[test]
    fn bad_header_and_truncated_frame() {
        assert!(Y4mReader::new(std::io::Cursor::new(b"P6 5 3\n".to_vec()), "x.y4m").is_err());
        let mut data = stream("420", 4, 4);
        data.truncate(data.len() - 3);
        let mut r = Y4mReader::new(std::io::Cursor::new(data), "x.y4m").unwrap();
        assert!(r.next_frame().unwrap().is_ok());
        let e = r.next_frame().unwrap().unwrap_err().to_string();
        assert!(
            e.contains("x.y4m frame 2") && e.contains("truncated"),
            "{e}"
        );
    }
}
