//! The byte-level primitives of format 2: a little-endian writer with
//! sections, and a reader over one section's body that checks every length
//! before it reads or allocates, and names the section, field and file
//! offset of any problem.

use std::fmt::Display;

use crate::error::FormatProblem;
use crate::{CoreError, Result};

/// A count or length as the `u32` the format stores. Every count written
/// comes from a validated model or dataset whose sizes fit (widths are at
/// most `MAX_WIDTH`, a tree has at most `u32::MAX` nodes, texts are short),
/// so the saturation only guards the impossible case.
pub(crate) fn u32_len(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

/// Appends little-endian values to a buffer.
#[derive(Debug, Default)]
pub(crate) struct Writer {
    buf: Vec<u8>,
}

impl Writer {
    pub(crate) fn bytes(&mut self, b: &[u8]) {
        self.buf.extend_from_slice(b);
    }

    pub(crate) fn u32(&mut self, x: u32) {
        self.bytes(&x.to_le_bytes());
    }

    pub(crate) fn u64(&mut self, x: u64) {
        self.bytes(&x.to_le_bytes());
    }

    /// A count as `u32`.
    pub(crate) fn count(&mut self, n: usize) {
        self.u32(u32_len(n));
    }

    /// An f32 as its IEEE 754 bits (so `-0.0` stays `-0.0`).
    pub(crate) fn f32(&mut self, x: f32) {
        self.u32(x.to_bits());
    }

    /// An f64 as its IEEE 754 bits.
    pub(crate) fn f64(&mut self, x: f64) {
        self.u64(x.to_bits());
    }

    pub(crate) fn f32s(&mut self, xs: &[f32]) {
        self.buf.reserve(4 * xs.len());
        for &x in xs {
            self.f32(x);
        }
    }

    /// A text: its UTF-8 length in bytes as `u32`, then the bytes.
    pub(crate) fn text(&mut self, s: &str) {
        self.count(s.len());
        self.bytes(s.as_bytes());
    }

    /// Starts a section: writes its tag and a length to be patched by
    /// [`Writer::end_section`], which takes the returned position.
    pub(crate) fn begin_section(&mut self, tag: &[u8; 4]) -> usize {
        self.bytes(tag);
        let at = self.buf.len();
        self.u64(0);
        at
    }

    /// Ends the section begun at `at`: patches its length.
    pub(crate) fn end_section(&mut self, at: usize) {
        let len = (self.buf.len() - at - 8) as u64;
        self.buf[at..at + 8].copy_from_slice(&len.to_le_bytes());
    }

    pub(crate) fn len(&self) -> usize {
        self.buf.len()
    }

    pub(crate) fn patch_u64(&mut self, at: usize, x: u64) {
        self.buf[at..at + 8].copy_from_slice(&x.to_le_bytes());
    }

    pub(crate) fn into_bytes(self) -> Vec<u8> {
        self.buf
    }

    pub(crate) fn as_bytes(&self) -> &[u8] {
        &self.buf
    }
}

/// Reads one section's body. Every read checks the bytes left first, so a
/// truncated or lying body is an error, and arrays are allocated only once
/// their bytes are known to be there.
#[derive(Debug)]
pub(crate) struct Reader<'a> {
    origin: &'a str,
    /// How errors name the section, e.g. `OBJT #1 (object 5)`.
    pub(crate) section: String,
    /// Prefix of field names in errors, e.g. `leaf 1, layer 0, `.
    pub(crate) context: String,
    body: &'a [u8],
    pos: usize,
    /// File offset of `body[0]`.
    base: u64,
}

impl<'a> Reader<'a> {
    pub(crate) fn new(origin: &'a str, section: String, body: &'a [u8], base: u64) -> Self {
        Self { origin, section, context: String::new(), body, pos: 0, base }
    }

    /// The file offset of the next byte.
    pub(crate) fn offset(&self) -> u64 {
        self.base + self.pos as u64
    }

    fn remaining(&self) -> usize {
        self.body.len() - self.pos
    }

    fn field(&self, field: &str) -> String {
        format!("{}{field}", self.context)
    }

    pub(crate) fn fail(&self, problem: FormatProblem) -> CoreError {
        CoreError::Format { origin: self.origin.to_owned(), problem }
    }

    /// [`FormatProblem::Invalid`] for `field` at file offset `at`.
    pub(crate) fn invalid(&self, field: &str, at: u64, reason: impl Display) -> CoreError {
        self.fail(FormatProblem::Invalid {
            section: self.section.clone(),
            field: self.field(field),
            offset: at,
            reason: reason.to_string(),
        })
    }

    fn truncated(&self, field: &str, needed: u64) -> CoreError {
        self.fail(FormatProblem::Truncated {
            section: self.section.clone(),
            field: self.field(field),
            offset: self.offset(),
            needed,
            available: self.remaining() as u64,
        })
    }

    fn take(&mut self, n: usize, field: &str) -> Result<&'a [u8]> {
        if n > self.remaining() {
            return Err(self.truncated(field, n as u64));
        }
        let out = &self.body[self.pos..self.pos + n];
        self.pos += n;
        Ok(out)
    }

    fn array<const N: usize>(&mut self, field: &str) -> Result<[u8; N]> {
        let mut out = [0; N];
        out.copy_from_slice(self.take(N, field)?);
        Ok(out)
    }

    pub(crate) fn u32(&mut self, field: &str) -> Result<u32> {
        self.array(field).map(u32::from_le_bytes)
    }

    pub(crate) fn u64(&mut self, field: &str) -> Result<u64> {
        self.array(field).map(u64::from_le_bytes)
    }

    /// An f64 from its IEEE 754 bits (any bits: the caller validates).
    pub(crate) fn f64(&mut self, field: &str) -> Result<f64> {
        self.u64(field).map(f64::from_bits)
    }

    /// The bytes of `count` items of `size` bytes each, checked against the
    /// bytes left before anything is allocated.
    fn items(&mut self, count: u64, size: u64, field: &str) -> Result<&'a [u8]> {
        let needed = count.saturating_mul(size);
        if needed > self.remaining() as u64 {
            return Err(self.truncated(field, needed));
        }
        // needed <= remaining, so it fits a usize.
        self.take(needed as usize, field)
    }

    pub(crate) fn f32s(&mut self, count: u64, field: &str) -> Result<Vec<f32>> {
        let bytes = self.items(count, 4, field)?;
        Ok(bytes.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect())
    }

    pub(crate) fn u32s(&mut self, count: u64, field: &str) -> Result<Vec<u32>> {
        let bytes = self.items(count, 4, field)?;
        Ok(bytes.chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect())
    }

    /// A text of at most `max` bytes of UTF-8.
    pub(crate) fn text(&mut self, max: usize, field: &str) -> Result<String> {
        let at = self.offset();
        let len = self.u32(field)?;
        if len as usize > max {
            return Err(self.invalid(field, at, format!("a text of {len} bytes, more than the {max} allowed")));
        }
        let bytes = self.take(len as usize, field)?;
        String::from_utf8(bytes.to_vec()).map_err(|_| self.invalid(field, at + 4, "the text is not valid UTF-8"))
    }

    /// Fails unless the whole body was read.
    pub(crate) fn finish(&self) -> Result<()> {
        if self.remaining() == 0 {
            Ok(())
        } else {
            Err(self.fail(FormatProblem::TrailingBytes {
                section: self.section.clone(),
                offset: self.offset(),
                count: self.remaining() as u64,
            }))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_little_endian_and_reads_back() {
        let mut w = Writer::default();
        let at = w.begin_section(b"TEST");
        w.u32(0x0403_0201);
        w.f32(-0.0);
        w.text("é");
        w.f64(-2.0);
        w.end_section(at);
        let b = w.into_bytes();
        assert_eq!(&b[..4], b"TEST");
        assert_eq!(&b[4..12], &22u64.to_le_bytes());
        assert_eq!(&b[12..16], &[1, 2, 3, 4]);
        assert_eq!(&b[16..20], &[0, 0, 0, 0x80]);
        assert_eq!(&b[20..26], &[2, 0, 0, 0, 0xC3, 0xA9]);
        assert_eq!(&b[26..], &[0, 0, 0, 0, 0, 0, 0, 0xC0]);
        let mut r = Reader::new("m", "TEST".into(), &b[12..], 12);
        assert_eq!(r.u32("x").unwrap(), 0x0403_0201);
        assert_eq!(r.u32("y").unwrap(), (-0.0f32).to_bits());
        assert_eq!(r.text(2, "z").unwrap(), "é");
        assert_eq!(r.f64("w").unwrap(), -2.0);
        r.finish().unwrap();
    }

    #[test]
    fn lying_lengths_are_errors_before_allocation() {
        let body = [0xFF, 0xFF, 0xFF, 0xFF, 1, 2];
        let mut r = Reader::new("m", "T".into(), &body, 100);
        r.context = "leaf 3, ".into();
        let e = r.f32s(u64::MAX, "weights").unwrap_err();
        let CoreError::Format { problem: FormatProblem::Truncated { field, offset, needed, available, .. }, .. } = e
        else {
            panic!("{e}")
        };
        assert_eq!((field.as_str(), offset, needed, available), ("leaf 3, weights", 100, u64::MAX, 6));
        assert!(r.text(1000, "name").is_err());
        let mut r = Reader::new("m", "T".into(), &body, 0);
        assert!(matches!(r.text(10, "name"), Err(CoreError::Format { problem: FormatProblem::Invalid { .. }, .. })));
        let bad_utf8 = [1, 0, 0, 0, 0xFF];
        assert!(Reader::new("m", "T".into(), &bad_utf8, 0).text(10, "name").is_err());
        let r = Reader::new("m", "T".into(), &body, 0);
        assert!(matches!(
            r.finish(),
            Err(CoreError::Format { problem: FormatProblem::TrailingBytes { count: 6, .. }, .. })
        ));
    }
}
