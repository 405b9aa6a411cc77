//! Image textures: a material parameter that varies over a surface, looked
//! up at a hit point's texture coordinates as Mitsuba 3's `bitmap` texture
//! does.
//!
//! Conventions (checked against Mitsuba 3.9's `bitmap` by
//! `eval_diffuse_reflectance` at random points, `tools/check_bitmap_mitsuba.py`):
//! `uv = (0, 0)` is the top-left corner of the image and `(1, 1)` its
//! bottom-right; texel `(i, j)` (column, row from the top) has its centre
//! at `((i + ½)/W, (j + ½)/H)`; bilinear filtering weighs the four texels
//! around `(u W − ½, v H − ½)`; the wrap mode maps texel indices outside
//! the image back into it (`repeat`, `mirror`, `clamp`). 8-bit PNG and JPEG
//! files are sRGB-encoded and decoded to linear values on loading (IEC
//! 61966-2-1), as Mitsuba does unless `raw` is true; OpenEXR files hold
//! linear values.

use std::fs;
use std::io::{BufReader, Cursor};
use std::path::Path;

use glam::{Vec2, Vec3};

use crate::error::{Result, SceneError};
use crate::image::Image;

/// How texel indices outside the image map back into it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WrapMode {
    /// Tiles the image (Mitsuba's default).
    #[default]
    Repeat,
    /// Tiles the image mirrored every other time.
    Mirror,
    /// Repeats the edge texels.
    Clamp,
}

impl WrapMode {
    /// Mitsuba's name of a mode (`repeat`, `mirror`, `clamp`).
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "repeat" => Some(Self::Repeat),
            "mirror" => Some(Self::Mirror),
            "clamp" => Some(Self::Clamp),
            _ => None,
        }
    }

    /// The index in `0..n` that index `k` maps to.
    #[inline]
    fn index(self, k: i64, n: u32) -> usize {
        let n = i64::from(n);
        let i = match self {
            Self::Repeat => k.rem_euclid(n),
            Self::Clamp => k.clamp(0, n - 1),
            Self::Mirror => {
                let m = k.rem_euclid(2 * n);
                if m < n { m } else { 2 * n - 1 - m }
            }
        };
        i as usize
    }
}

/// How a texture is filtered between texels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TextureFilter {
    /// Bilinear interpolation of the four nearest texels (Mitsuba's default).
    #[default]
    Bilinear,
    /// The texel the point falls in.
    Nearest,
}

/// An RGB image texture with linear texel values.
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    width: u32,
    height: u32,
    texels: Vec<Vec3>,
    wrap: WrapMode,
    filter: TextureFilter,
    /// The affine map applied to `uv` before the lookup (Mitsuba's
    /// `to_uv`): `uv' = [m00 m01 m02; m10 m11 m12] · (u, v, 1)`.
    to_uv: [[f32; 3]; 2],
}

/// The identity `to_uv`.
const IDENTITY_UV: [[f32; 3]; 2] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

/// The sRGB transfer function's inverse (IEC 61966-2-1): an encoded value
/// in `[0, 1]` to linear.
#[must_use]
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

impl Texture {
    /// A texture of `width × height` linear texels, row by row from the top.
    ///
    /// # Errors
    /// [`SceneError::InvalidParameter`] when the size is zero, does not
    /// match `texels`, or a texel is not finite.
    pub fn new(width: u32, height: u32, texels: Vec<Vec3>, wrap: WrapMode, filter: TextureFilter) -> Result<Self> {
        if width == 0 || height == 0 || texels.len() != width as usize * height as usize {
            return Err(crate::error::invalid(
                "texture.size",
                format!("{width}x{height} with {} texels", texels.len()),
                "must be at least 1x1 and hold width x height texels",
            ));
        }
        if let Some(k) = texels.iter().position(|t| !t.is_finite()) {
            return Err(crate::error::invalid(
                format!("texture.texels[{k}]"),
                format!("{:?}", texels[k].to_array()),
                "must be finite",
            ));
        }
        Ok(Self { width, height, texels, wrap, filter, to_uv: IDENTITY_UV })
    }

    /// Reads a PNG (8 or 16 bits, grey or RGB, alpha ignored), JPEG or
    /// OpenEXR file, chosen by its extension. PNG and JPEG values are
    /// sRGB-decoded unless `raw`; EXR values are taken as they are.
    ///
    /// # Errors
    /// [`SceneError::Io`] for a missing file, [`SceneError::Image`] naming
    /// the file for an unknown extension, a decoder error or non-finite
    /// texels.
    pub fn load(path: &Path, raw: bool, wrap: WrapMode, filter: TextureFilter) -> Result<Self> {
        let image_error = |reason: String| SceneError::Image { path: path.to_owned(), reason };
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let (width, height, texels) = match ext.as_deref() {
            Some("png") => read_png(path, raw)?,
            Some("jpg" | "jpeg") => read_jpeg(path, raw)?,
            Some("exr") => {
                if !path.exists() {
                    return Err(SceneError::Io {
                        path: path.to_owned(),
                        source: std::io::Error::from(std::io::ErrorKind::NotFound),
                    });
                }
                let img = Image::read_exr(path)?;
                (img.width(), img.height(), img.pixels().to_vec())
            }
            _ => return Err(image_error("unknown texture format: use .png, .jpg/.jpeg or .exr".into())),
        };
        Self::new(width, height, texels, wrap, filter).map_err(|e| image_error(e.to_string()))
    }

    /// The texture with `uv` mapped by the affine `to_uv` before each lookup
    /// (rows of the 2×3 matrix; Mitsuba's `bitmap` parameter `to_uv`).
    #[must_use]
    pub fn with_to_uv(self, to_uv: [[f32; 3]; 2]) -> Self {
        Self { to_uv, ..self }
    }

    /// Width in texels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The texels, row by row from the top.
    #[must_use]
    pub fn texels(&self) -> &[Vec3] {
        &self.texels
    }

    /// The mean texel value.
    #[must_use]
    pub fn mean(&self) -> Vec3 {
        self.texels.iter().copied().sum::<Vec3>() / self.texels.len() as f32
    }

    #[inline]
    fn texel(&self, i: i64, j: i64) -> Vec3 {
        let x = self.wrap.index(i, self.width);
        let y = self.wrap.index(j, self.height);
        self.texels[y * self.width as usize + x]
    }

    /// The value at texture coordinates `uv` (see the module docs).
    #[inline]
    #[must_use]
    pub fn eval(&self, uv: Vec2) -> Vec3 {
        let [a, b] = self.to_uv;
        let uv = Vec2::new(a[0] * uv.x + a[1] * uv.y + a[2], b[0] * uv.x + b[1] * uv.y + b[2]);
        let (w, h) = (self.width as f32, self.height as f32);
        match self.filter {
            TextureFilter::Nearest => self.texel((uv.x * w).floor() as i64, (uv.y * h).floor() as i64),
            TextureFilter::Bilinear => {
                let (x, y) = (uv.x * w - 0.5, uv.y * h - 0.5);
                let (x0, y0) = (x.floor(), y.floor());
                let (fx, fy) = (x - x0, y - y0);
                let (i, j) = (x0 as i64, y0 as i64);
                let top = self.texel(i, j) * (1.0 - fx) + self.texel(i + 1, j) * fx;
                let bottom = self.texel(i, j + 1) * (1.0 - fx) + self.texel(i + 1, j + 1) * fx;
                top * (1.0 - fy) + bottom * fy
            }
        }
    }
}

/// Grey, grey + alpha, RGB or RGBA samples (8 or 16 bits each, as numbers
/// in `[0, 1]`) to linear RGB texels.
fn to_texels(values: &[f32], channels: usize, raw: bool) -> Vec<Vec3> {
    let decode = |c: f32| if raw { c } else { srgb_to_linear(c) };
    values
        .chunks_exact(channels)
        .map(|px| match channels {
            1 | 2 => Vec3::splat(decode(px[0])),
            _ => Vec3::new(decode(px[0]), decode(px[1]), decode(px[2])),
        })
        .collect()
}

fn read_png(path: &Path, raw: bool) -> Result<(u32, u32, Vec<Vec3>)> {
    let image_error = |reason: String| SceneError::Image { path: path.to_owned(), reason };
    let file = fs::File::open(path).map_err(|source| SceneError::Io { path: path.to_owned(), source })?;
    let mut decoder = png::Decoder::new(BufReader::new(file));
    // Palettes and sub-byte greys become 8-bit samples.
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info().map_err(|e| image_error(e.to_string()))?;
    let (w, h) = (reader.info().width, reader.info().height);
    crate::image::check_pixels(path, u64::from(w), u64::from(h))?;
    let size = reader.output_buffer_size().ok_or_else(|| image_error("image too large".into()))?;
    let mut buf = vec![0; size];
    let info = reader.next_frame(&mut buf).map_err(|e| image_error(e.to_string()))?;
    let bytes = &buf[..info.buffer_size()];
    let channels = info.color_type.samples();
    let values: Vec<f32> = match info.bit_depth {
        png::BitDepth::Sixteen => {
            bytes.chunks_exact(2).map(|b| f32::from(u16::from_be_bytes([b[0], b[1]])) / 65535.0).collect()
        }
        _ => bytes.iter().map(|&b| f32::from(b) / 255.0).collect(),
    };
    Ok((info.width, info.height, to_texels(&values, channels, raw)))
}

fn read_jpeg(path: &Path, raw: bool) -> Result<(u32, u32, Vec<Vec3>)> {
    use zune_jpeg::zune_core::colorspace::ColorSpace;
    use zune_jpeg::zune_core::options::DecoderOptions;
    let bytes = fs::read(path).map_err(|source| SceneError::Io { path: path.to_owned(), source })?;
    let options = DecoderOptions::default().jpeg_set_out_colorspace(ColorSpace::RGB);
    let mut decoder = zune_jpeg::JpegDecoder::new_with_options(Cursor::new(bytes.as_slice()), options);
    let jpeg_error =
        |e: zune_jpeg::errors::DecodeErrors| SceneError::Image { path: path.to_owned(), reason: e.to_string() };
    decoder.decode_headers().map_err(jpeg_error)?;
    if let Some(info) = decoder.info() {
        crate::image::check_pixels(path, u64::from(info.width), u64::from(info.height))?;
    }
    let pixels = decoder.decode().map_err(jpeg_error)?;
    let info =
        decoder.info().ok_or_else(|| SceneError::Image { path: path.to_owned(), reason: "no JPEG header".into() })?;
    let values: Vec<f32> = pixels.iter().map(|&b| f32::from(b) / 255.0).collect();
    Ok((u32::from(info.width), u32::from(info.height), to_texels(&values, 3, raw)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker() -> Texture {
        // 2x2: black, white / red, green (rows from the top).
        let t = vec![Vec3::ZERO, Vec3::ONE, Vec3::X, Vec3::Y];
        Texture::new(2, 2, t, WrapMode::Repeat, TextureFilter::Bilinear).unwrap()
    }

    #[test]
    fn texel_centres_return_their_texel_and_between_them_the_mean() {
        let t = checker();
        assert_eq!(t.eval(Vec2::new(0.25, 0.25)), Vec3::ZERO);
        assert_eq!(t.eval(Vec2::new(0.75, 0.25)), Vec3::ONE);
        assert_eq!(t.eval(Vec2::new(0.25, 0.75)), Vec3::X);
        assert_eq!(t.eval(Vec2::new(0.5, 0.5)), (Vec3::ONE + Vec3::X + Vec3::Y) / 4.0);
        // Repeat: the corner (0, 0) mixes the four texels around the wrap.
        assert_eq!(t.eval(Vec2::ZERO), t.eval(Vec2::new(0.5, 0.5)));
        assert_eq!(t.eval(Vec2::new(1.25, -0.75)), Vec3::ZERO);
    }

    #[test]
    fn wrap_modes_map_indices_as_mitsuba() {
        let idx = |m: WrapMode| (-4..8).map(|k| m.index(k, 3)).collect::<Vec<_>>();
        assert_eq!(idx(WrapMode::Repeat), [2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1]);
        assert_eq!(idx(WrapMode::Clamp), [0, 0, 0, 0, 0, 1, 2, 2, 2, 2, 2, 2]);
        assert_eq!(idx(WrapMode::Mirror), [2, 2, 1, 0, 0, 1, 2, 2, 1, 0, 0, 1]);
    }

    #[test]
    fn nearest_and_to_uv() {
        let t = Texture { filter: TextureFilter::Nearest, ..checker() };
        assert_eq!(t.eval(Vec2::new(0.49, 0.51)), Vec3::X);
        // uv' = (2u, v + 0.5): (0.3, 0.1) → (0.6, 0.6), the bottom-right texel.
        let t = t.with_to_uv([[2.0, 0.0, 0.0], [0.0, 1.0, 0.5]]);
        assert_eq!(t.eval(Vec2::new(0.3, 0.1)), Vec3::Y);
    }

    #[test]
    fn srgb_decoding_matches_the_standard() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_to_linear(0.5) - 0.214_041).abs() < 1e-6);
        assert!((srgb_to_linear(0.04) - 0.04 / 12.92).abs() < 1e-9);
    }

    #[test]
    fn bad_sizes_and_values_are_errors() {
        assert!(Texture::new(2, 2, vec![Vec3::ZERO; 3], WrapMode::Repeat, TextureFilter::Bilinear).is_err());
        let nan = vec![Vec3::ZERO, Vec3::NAN];
        let e = Texture::new(2, 1, nan, WrapMode::Repeat, TextureFilter::Bilinear).unwrap_err();
        assert!(e.to_string().contains("texels[1]"), "{e}");
    }
}
