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
            return Err(Error::Config(format!(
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
        let rgb = img.to_rgb8();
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
