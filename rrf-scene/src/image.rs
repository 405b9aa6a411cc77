//! Linear float images: PFM, OpenEXR and tonemapped sRGB PNG files, and the
//! relative L2 error between images.

use std::fs::File;
use std::io::{self, BufRead, BufReader, BufWriter, Read, Write};
use std::path::Path;

use glam::Vec3;
use rrf_core::data::RelativeL2;

use crate::error::{Result, SceneError, invalid};

/// A linear-RGB float image, row 0 at the top.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    width: u32,
    height: u32,
    pixels: Vec<Vec3>,
}

impl Image {
    /// A black image.
    #[must_use]
    pub fn new(width: u32, height: u32) -> Self {
        Self { width, height, pixels: vec![Vec3::ZERO; width as usize * height as usize] }
    }

    /// An image from its pixels, row by row from the top.
    ///
    /// # Errors
    /// [`SceneError::InvalidParameter`] when `pixels.len() != width·height`.
    pub fn from_pixels(width: u32, height: u32, pixels: Vec<Vec3>) -> Result<Self> {
        if pixels.len() != width as usize * height as usize {
            return Err(invalid("pixels", pixels.len(), "must number width x height"));
        }
        Ok(Self { width, height, pixels })
    }

    /// Width in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The pixels, row by row from the top.
    #[must_use]
    pub fn pixels(&self) -> &[Vec3] {
        &self.pixels
    }

    /// Pixel `(i, j)`, column `i`, row `j` from the top.
    #[must_use]
    pub fn get(&self, i: u32, j: u32) -> Option<Vec3> {
        (i < self.width && j < self.height).then(|| self.pixels[(j * self.width + i) as usize])
    }

    /// Writes the image; the format follows the extension: `.pfm` and
    /// `.exr` hold the linear values, `.png` an 8-bit sRGB tonemap
    /// ([`Image::write_png`] with exposure 1). The file is replaced
    /// atomically.
    ///
    /// # Errors
    /// [`SceneError::Image`] for another extension or an encoder error,
    /// [`SceneError::Io`] for a write error.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("pfm") => self.write_pfm(path),
            Some("exr") => self.write_exr(path),
            Some("png") => self.write_png(path, 1.0),
            _ => Err(SceneError::Image {
                path: path.to_owned(),
                reason: "unknown extension: use .pfm, .exr or .png".into(),
            }),
        }
    }

    /// Writes a Portable Float Map (little-endian RGB f32, rows bottom to
    /// top as the format requires).
    ///
    /// # Errors
    /// [`SceneError::Io`].
    pub fn write_pfm(&self, path: impl AsRef<Path>) -> Result<()> {
        write_atomic(path.as_ref(), |tmp| {
            let mut w = BufWriter::new(File::create(tmp)?);
            write!(w, "PF\n{} {}\n-1.0\n", self.width, self.height)?;
            for row in self.pixels.chunks(self.width.max(1) as usize).rev() {
                for p in row {
                    for c in p.to_array() {
                        w.write_all(&c.to_le_bytes())?;
                    }
                }
            }
            w.flush()
        })
    }

    /// Reads a colour Portable Float Map of either byte order.
    ///
    /// # Errors
    /// [`SceneError::Io`], or [`SceneError::Image`] for a malformed file.
    pub fn read_pfm(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let bad = |reason: &str| SceneError::Image { path: path.to_owned(), reason: reason.to_owned() };
        let io_err = |source| SceneError::Io { path: path.to_owned(), source };
        let mut r = BufReader::new(File::open(path).map_err(io_err)?);
        let mut header = Vec::new();
        for _ in 0..3 {
            let mut line = String::new();
            r.read_line(&mut line).map_err(io_err)?;
            header.push(line.trim().to_owned());
        }
        if header[0] != "PF" {
            return Err(bad("not a colour PFM file (expected PF)"));
        }
        let dims: Vec<u32> = header[1].split_whitespace().filter_map(|s| s.parse().ok()).collect();
        let scale: f32 = header[2].parse().map_err(|_| bad("bad scale line"))?;
        let [width, height] = dims[..] else { return Err(bad("bad size line")) };
        let mut bytes = Vec::new();
        r.read_to_end(&mut bytes).map_err(io_err)?;
        let n = width as usize * height as usize;
        if bytes.len() != 12 * n {
            return Err(bad("pixel data does not match the size"));
        }
        let value = |k: usize| {
            let b = [bytes[4 * k], bytes[4 * k + 1], bytes[4 * k + 2], bytes[4 * k + 3]];
            if scale < 0.0 { f32::from_le_bytes(b) } else { f32::from_be_bytes(b) }
        };
        let mut pixels = vec![Vec3::ZERO; n];
        for (k, p) in pixels.iter_mut().enumerate() {
            let (row, col) = (k / width as usize, k % width as usize);
            let src = (height as usize - 1 - row) * width as usize + col;
            *p = Vec3::new(value(3 * src), value(3 * src + 1), value(3 * src + 2));
        }
        Ok(Self { width, height, pixels })
    }

    /// Writes an OpenEXR file (RGB, f32).
    ///
    /// # Errors
    /// [`SceneError::Image`] for an encoder error.
    pub fn write_exr(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let mut reason = None;
        write_atomic(path, |tmp| {
            let w = self.width as usize;
            exr::prelude::write_rgb_file(tmp, w, self.height as usize, |x, y| {
                let p = self.pixels[y * w + x];
                (p.x, p.y, p.z)
            })
            .map_err(|e| {
                reason = Some(e.to_string());
                io::Error::other("exr")
            })
        })
        .map_err(|e| match reason {
            Some(reason) => SceneError::Image { path: path.to_owned(), reason },
            None => e,
        })
    }

    /// Reads the first RGB(A) layer of an OpenEXR file (alpha ignored), as
    /// [`Image::write_exr`] writes it.
    ///
    /// # Errors
    /// [`SceneError::Image`] naming the file for a decoder error or a file
    /// without red, green and blue channels.
    pub fn read_exr(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let image = exr::prelude::read_first_rgba_layer_from_file(
            path,
            // A header past the limit gets no storage here, and the error below.
            |size, _| {
                let n = size.width().saturating_mul(size.height());
                (size.width(), if n as u64 <= MAX_IMAGE_PIXELS { vec![Vec3::ZERO; n] } else { Vec::new() })
            },
            |(w, px): &mut (usize, Vec<Vec3>), at, (r, g, b, _a): (f32, f32, f32, f32)| {
                if let Some(p) = px.get_mut(at.y() * *w + at.x()) {
                    *p = Vec3::new(r, g, b);
                }
            },
        )
        .map_err(|e| SceneError::Image { path: path.to_owned(), reason: e.to_string() })?;
        let size = image.layer_data.size;
        check_pixels(path, size.width() as u64, size.height() as u64)?;
        let too_large = || SceneError::Image { path: path.to_owned(), reason: "image too large".into() };
        let width = u32::try_from(size.width()).map_err(|_| too_large())?;
        let height = u32::try_from(size.height()).map_err(|_| too_large())?;
        Ok(Self { width, height, pixels: image.layer_data.channel_data.pixels.1 })
    }

    /// Writes an 8-bit sRGB PNG of `exposure · value`, clamped to `[0, 1]`
    /// and encoded with the sRGB transfer function (IEC 61966-2-1).
    ///
    /// # Errors
    /// [`SceneError::Image`] for an encoder error.
    pub fn write_png(&self, path: impl AsRef<Path>, exposure: f32) -> Result<()> {
        let path = path.as_ref();
        let data: Vec<u8> = self
            .pixels
            .iter()
            .flat_map(|p| (*p * exposure).to_array())
            .map(|c| (srgb_encode(c) * 255.0 + 0.5) as u8)
            .collect();
        // Encoded in memory and then written with `write_all`: the png
        // writer ends the file when dropped, where a failed write (a full
        // disk) would be lost and a truncated file renamed into place.
        let mut bytes = Vec::new();
        let mut enc = png::Encoder::new(&mut bytes, self.width, self.height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        enc.write_header()
            .and_then(|mut w| w.write_image_data(&data).and_then(|()| w.finish()))
            .map_err(|e| SceneError::Image { path: path.to_owned(), reason: e.to_string() })?;
        write_atomic(path, |tmp| std::fs::write(tmp, &bytes))
    }
}

/// The most pixels an image or texture reader accepts (2²⁵, 8192 × 4096):
/// a header claiming more is refused before its pixels are allocated, since
/// a few hundred bytes of PNG can claim four billion rows (found by the
/// image fuzz target).
pub const MAX_IMAGE_PIXELS: u64 = 1 << 25;

/// [`MAX_IMAGE_PIXELS`] for a `width × height` image of `path`.
pub(crate) fn check_pixels(path: &Path, width: u64, height: u64) -> Result<()> {
    if width.saturating_mul(height) > MAX_IMAGE_PIXELS {
        return Err(SceneError::Image {
            path: path.to_owned(),
            reason: format!("{width} × {height} pixels: more than the {MAX_IMAGE_PIXELS} this reader accepts"),
        });
    }
    Ok(())
}

/// The sRGB transfer function of a linear value, clamped to `[0, 1]`.
#[inline]
#[must_use]
pub fn srgb_encode(x: f32) -> f32 {
    let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
    if x <= 0.003_130_8 { 12.92 * x } else { 1.055 * x.powf(1.0 / 2.4) - 0.055 }
}

/// The relative L2 error (DESIGN §3) of `image` against `reference`, over
/// the pixels where `mask` is true (all pixels without a mask).
///
/// # Errors
/// [`SceneError::InvalidParameter`] for images of different sizes or a mask
/// of the wrong length.
pub fn relative_l2(image: &Image, reference: &Image, mask: Option<&[bool]>) -> Result<f64> {
    if (image.width, image.height) != (reference.width, reference.height) {
        return Err(invalid(
            "reference size",
            format!("{}x{}", reference.width, reference.height),
            "must equal the image size",
        ));
    }
    if let Some(m) = mask
        && m.len() != image.pixels.len()
    {
        return Err(invalid("mask length", m.len(), "must equal the number of pixels"));
    }
    let mut acc = RelativeL2::default();
    for (k, (&p, &r)) in image.pixels.iter().zip(&reference.pixels).enumerate() {
        if mask.is_none_or(|m| m[k]) {
            acc.add(p, r);
        }
    }
    Ok(acc.value())
}

/// Writes `path` atomically through rrf-core's temporary-file-and-rename
/// helper, with this crate's error type.
fn write_atomic(path: &Path, write: impl FnOnce(&Path) -> io::Result<()>) -> Result<()> {
    rrf_core::format::write_atomically_via(path, write).map_err(|e| match e {
        rrf_core::CoreError::Io { path, source } => SceneError::Io { path, source },
        other => SceneError::Core(other),
    })
}

#[cfg(test)]
mod tests {
    use std::fs;
    use std::path::PathBuf;

    use super::*;

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("rrf-scene-image-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    fn gradient() -> Image {
        let pixels = (0..12).map(|k| Vec3::new(k as f32 * 0.25, 1.0 / (k as f32 + 1.0), -0.5 + k as f32)).collect();
        Image::from_pixels(4, 3, pixels).unwrap()
    }

    #[test]
    fn pfm_round_trips_with_rows_in_order() {
        let img = gradient();
        let path = temp("g.pfm");
        img.write(&path).unwrap();
        let back = Image::read_pfm(&path).unwrap();
        assert_eq!(back, img);
        assert_eq!(back.get(1, 0), Some(Vec3::new(0.25, 0.5, 0.5)));
    }

    #[test]
    fn exr_round_trips_exactly_and_a_bad_file_is_named() {
        let img = gradient();
        let path = temp("rt.exr");
        img.write_exr(&path).unwrap();
        assert_eq!(Image::read_exr(&path).unwrap(), img);
        let bad = temp("bad.exr");
        std::fs::write(&bad, b"not an exr").unwrap();
        assert!(Image::read_exr(&bad).unwrap_err().to_string().contains("bad.exr"));
    }

    #[test]
    fn exr_and_png_are_written() {
        let img = gradient();
        for name in ["g.exr", "g.png"] {
            let path = temp(name);
            img.write(&path).unwrap();
            let bytes = fs::read(&path).unwrap();
            let magic: &[u8] = if name.ends_with("exr") { &[0x76, 0x2f, 0x31, 0x01] } else { b"\x89PNG" };
            assert_eq!(&bytes[..4], magic, "{name}");
        }
        let e = img.write(temp("g.jpg")).unwrap_err();
        assert!(e.to_string().contains("g.jpg"), "{e}");
    }

    #[test]
    fn failed_writes_keep_the_old_file() {
        let path = temp("keep.pfm");
        gradient().write(&path).unwrap();
        let before = fs::read(&path).unwrap();
        let e = write_atomic(&path, |_| Err(io::Error::other("disk full")));
        assert!(e.is_err());
        assert_eq!(fs::read(&path).unwrap(), before);
        let leftovers = fs::read_dir(path.parent().unwrap())
            .unwrap()
            .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().contains(".keep.pfm.tmp"))
            .count();
        assert_eq!(leftovers, 0);
    }

    #[test]
    fn relative_l2_and_mask() {
        let a = Image::from_pixels(2, 1, vec![Vec3::ONE, Vec3::splat(2.0)]).unwrap();
        let b = Image::from_pixels(2, 1, vec![Vec3::ONE, Vec3::splat(4.0)]).unwrap();
        let expected = (12.0f64 / 51.0).sqrt();
        assert!((relative_l2(&a, &b, None).unwrap() - expected).abs() < 1e-12);
        assert_eq!(relative_l2(&a, &b, Some(&[true, false])).unwrap(), 0.0);
        assert!(relative_l2(&a, &b, Some(&[true])).is_err());
        assert!(relative_l2(&a, &Image::new(1, 2), None).is_err());
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-6);
        assert_eq!(srgb_encode(f32::NAN), 0.0);
        assert!((srgb_encode(0.5) - 0.735_356_6).abs() < 1e-6);
    }
}
