//! Tone-mapped 8-bit PNG output.

use std::io;
use std::path::Path;

use super::{Error, Picture};

impl Picture {
    /// Tone-mapped 8-bit sRGB image: value × `exposure`, clipped to [0, 1], sRGB-encoded.
    pub fn to_srgb(&self, exposure: f64) -> image::RgbImage {
        let mut img = image::RgbImage::new(self.width as u32, self.height as u32);
        for (i, p) in img.pixels_mut().enumerate() {
            let c = self.data[i];
            *p = image::Rgb([
                srgb8(c[0] as f64 * exposure),
                srgb8(c[1] as f64 * exposure),
                srgb8(c[2] as f64 * exposure),
            ]);
        }
        img
    }

    /// Writes a tone-mapped PNG (see [`Picture::to_srgb`]); `exposure` None = [`Picture::auto_exposure`].
    /// Returns the exposure used.
    pub fn write_png(&self, path: &Path, exposure: Option<f64>) -> Result<f64, Error> {
        let e = exposure.unwrap_or_else(|| self.auto_exposure());
        save_png(path, &self.to_srgb(e))?;
        Ok(e)
    }
}

fn srgb8(v: f64) -> u8 {
    let v = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = if v <= 0.0031308 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

pub(crate) fn save_png(path: &Path, img: &image::RgbImage) -> Result<(), Error> {
    let mut buf = Vec::new();
    img.write_to(&mut io::Cursor::new(&mut buf), image::ImageFormat::Png)
        .map_err(|e| Error::Io {
            path: path.to_path_buf(),
            source: io::Error::other(e.to_string()),
        })?;
    crate::fsutil::write_bytes_atomic(path, &buf).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}
