//! TraX images, as the three kinds the hello offers (`trax.image=path;memory;buffer;`):
//!
//! - path: `file:///abs/path/00000001.jpg` (what the VOT toolkit sends), a JPEG or PNG file;
//! - memory: `image:W;H;FORMAT;<base64>` with FORMAT `rgb` (3 bytes a pixel) or `gray8`
//!   (1 byte), rows top to bottom, exactly `W·H·bytes` after decoding;
//! - buffer: `data:<mime>;<base64>`, an encoded JPEG or PNG file.
//!
//! Every error names what is wrong with the argument (its start, shortened).

use super::message::truncate;
use crate::frame::Frame;
use std::path::PathBuf;

/// A parsed image argument, before decoding.
#[derive(Debug, Clone, PartialEq)]
pub enum ImageRef {
    Path(PathBuf),
    Memory {
        width: u32,
        height: u32,
        gray: bool,
        data: String,
    },
    Buffer {
        mime: String,
        data: String,
    },
}

impl ImageRef {
    /// Recognise the kind of an image argument (nothing is read or decoded yet).
    pub fn parse(arg: &str) -> Result<ImageRef, String> {
        if let Some(p) = arg.strip_prefix("file://") {
            if p.is_empty() {
                return Err("image \"file://\": no path".into());
            }
            return Ok(ImageRef::Path(PathBuf::from(p)));
        }
        if let Some(rest) = arg.strip_prefix("image:") {
            let mut f = rest.splitn(4, ';');
            let (w, h, fmt, data) = (f.next(), f.next(), f.next(), f.next());
            let (Some(w), Some(h), Some(fmt), Some(data)) = (w, h, fmt, data) else {
                return Err(format!(
                    "image {:?}: expected image:W;H;rgb|gray8;<base64>",
                    truncate(arg)
                ));
            };
            let dim = |s: &str| -> Result<u32, String> {
                s.trim()
                    .parse::<u32>()
                    .ok()
                    .filter(|v| (1..=1 << 15).contains(v))
                    .ok_or_else(|| {
                        format!(
                            "image {:?}: size {s:?} is not a whole number in 1..=32768",
                            truncate(arg)
                        )
                    })
            };
            let gray = match fmt {
                "rgb" => false,
                "gray8" => true,
                other => {
                    return Err(format!(
                        "image {:?}: format {:?} is not supported (rgb or gray8)",
                        truncate(arg),
                        truncate(other)
                    ));
                }
            };
            return Ok(ImageRef::Memory {
                width: dim(w)?,
                height: dim(h)?,
                gray,
                data: data.to_string(),
            });
        }
        if let Some(rest) = arg.strip_prefix("data:") {
            let Some((mime, data)) = rest.split_once(';') else {
                return Err(format!(
                    "image {:?}: expected data:<mime>;<base64>",
                    truncate(arg)
                ));
            };
            return Ok(ImageRef::Buffer {
                mime: mime.to_string(),
                data: data.to_string(),
            });
        }
        Err(format!(
            "image {:?}: expected a file:// path, an image: memory image or a data: buffer",
            truncate(arg)
        ))
    }

    /// Decode the image into a frame.
    pub fn load(&self) -> Result<Frame, String> {
        match self {
            ImageRef::Path(p) => Frame::load(p).map_err(|e| e.to_string()),
            ImageRef::Memory {
                width,
                height,
                gray,
                data,
            } => {
                let bytes = base64_decode(data).map_err(|e| format!("memory image: {e}"))?;
                let px = *width as usize * *height as usize;
                let want = if *gray { px } else { 3 * px };
                if bytes.len() != want {
                    return Err(format!(
                        "memory image {width}x{height} {}: {} bytes after decoding, expected {want}",
                        if *gray { "gray8" } else { "rgb" },
                        bytes.len()
                    ));
                }
                let rgb = if *gray {
                    bytes.iter().flat_map(|&g| [g, g, g]).collect()
                } else {
                    bytes
                };
                Frame::from_rgb(*width, *height, rgb).map_err(|e| e.to_string())
            }
            ImageRef::Buffer { mime, data } => {
                let bytes = base64_decode(data).map_err(|e| format!("buffer image: {e}"))?;
                let img = image::load_from_memory(&bytes)
                    .map_err(|e| format!("buffer image ({mime}): {e}"))?;
                let rgb = img.into_rgb8();
                let (w, h) = rgb.dimensions();
                Frame::from_rgb(w, h, rgb.into_raw()).map_err(|e| e.to_string())
            }
        }
    }
}

/// Decode standard base64 (`A–Z a–z 0–9 + /`, `=` padding optional; whitespace skipped).
pub fn base64_decode(s: &str) -> Result<Vec<u8>, String> {
    fn value(c: u8) -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    }
    let mut out = Vec::with_capacity(s.len() * 3 / 4);
    let (mut acc, mut bits) = (0u32, 0u32);
    let mut padded = false;
    for (i, c) in s.bytes().enumerate() {
        if c.is_ascii_whitespace() {
            continue;
        }
        if c == b'=' {
            padded = true;
            continue;
        }
        if padded {
            return Err(format!("base64: data after the padding at byte {i}"));
        }
        let v =
            value(c).ok_or_else(|| format!("base64: byte {i} ({:?}) is not base64", c as char))?;
        acc = (acc << 6) | v;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    if bits >= 6 {
        return Err("base64: truncated (a lone final character)".into());
    }
    Ok(out)
}

/// Encode standard base64 with padding (for clients and tests).
pub fn base64_encode(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n = ((c[0] as u32) << 16)
            | ((*c.get(1).unwrap_or(&0) as u32) << 8)
            | (*c.get(2).unwrap_or(&0) as u32);
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k)) as usize & 63] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_trips_and_rejects_garbage() {
        for n in 0..10 {
            let v: Vec<u8> = (0..n).map(|i| (i * 37 + 5) as u8).collect();
            assert_eq!(base64_decode(&base64_encode(&v)).unwrap(), v);
        }
        assert_eq!(base64_encode(b"Man"), "TWFu");
        assert_eq!(base64_encode(b"Ma"), "TWE=");
        assert!(base64_decode("TW!u").unwrap_err().contains("byte 2"));
        assert!(
            base64_decode("TWE=x")
                .unwrap_err()
                .contains("after the padding")
        );
    }

    #[test]
    fn memory_and_buffer_images_decode_to_the_same_frame() {
        let rgb: Vec<u8> = (0..2 * 3 * 3).map(|i| (i * 11) as u8).collect();
        let f = Frame::from_rgb(3, 2, rgb.clone()).unwrap();
        let mem = ImageRef::parse(&format!("image:3;2;rgb;{}", base64_encode(&rgb))).unwrap();
        assert_eq!(mem.load().unwrap(), f);
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("f.png");
        f.save(&p).unwrap();
        let png = std::fs::read(&p).unwrap();
        let buf = ImageRef::parse(&format!("data:image/png;{}", base64_encode(&png))).unwrap();
        assert_eq!(buf.load().unwrap(), f);
        let path = ImageRef::parse(&format!("file://{}", p.display())).unwrap();
        assert_eq!(path.load().unwrap(), f);
        let gray = ImageRef::parse(&format!("image:2;1;gray8;{}", base64_encode(&[7, 9]))).unwrap();
        assert_eq!(gray.load().unwrap().rgb, vec![7, 7, 7, 9, 9, 9]);
    }

    #[test]
    fn bad_images_say_why() {
        for (arg, why) in [
            ("/no/scheme.jpg", "expected a file:// path"),
            ("file://", "no path"),
            ("image:3;2;bgr;AAAA", "format \"bgr\""),
            ("image:0;2;rgb;AAAA", "1..=32768"),
            ("image:3;2", "expected image:W;H"),
            ("data:image/png", "expected data:"),
        ] {
            let e = ImageRef::parse(arg).unwrap_err();
            assert!(e.contains(why), "{arg}: {e}");
        }
        let short = ImageRef::parse("image:3;2;rgb;AAAA").unwrap();
        assert!(
            short
                .load()
                .unwrap_err()
                .contains("3 bytes after decoding, expected 18")
        );
        let junk = ImageRef::parse("data:image/jpeg;AAAA").unwrap();
        assert!(
            junk.load()
                .unwrap_err()
                .contains("buffer image (image/jpeg)")
        );
        let missing = ImageRef::parse("file:///no/such/frame.jpg").unwrap();
        assert!(missing.load().unwrap_err().contains("/no/such/frame.jpg"));
    }
}
