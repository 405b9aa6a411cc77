//! Model files and binary sample files: format 2, and the reader of
//! format 1.
//!
//! The byte layout is specified in `docs/model-format.md` at the
//! repository root, completely enough to write an independent reader; this
//! module is its implementation. In short, all integers little-endian:
//!
//! | offset | size | field |
//! |-------:|-----:|-------|
//! | 0  | 8 | magic: [`MODEL_MAGIC`] or [`SAMPLES_MAGIC`] |
//! | 8  | 4 | format version (`u32`), [`VERSION`] |
//! | 12 | 4 | flags (`u32`), zero |
//! | 16 | 8 | `L`, the length of the sections in bytes (`u64`) |
//! | 24 | `L` | sections |
//! | 24 + `L` | 4 | CRC-32 (IEEE, as `zlib.crc32`) of bytes `0 .. 24 + L` |
//!
//! A section is a 4-byte ASCII tag, a `u64` body length and the body. A
//! reader skips a section whose tag it does not know if the tag starts with
//! a lower-case letter (optional), and refuses the file if it starts with an
//! upper-case letter (required): see [`is_required`].
//!
//! Reading never panics and never allocates from a length it has not
//! checked against the bytes that are there; every problem is a
//! [`crate::CoreError::Format`] whose [`FormatProblem`] names the section,
//! the field and its byte offset in the file. Files are written atomically
//! ([`write_atomically`]: a failed write leaves the old file in place).

mod bytes;
mod model;
mod samples;
mod shared;
mod v1;

pub use crate::atomic::{write_atomically, write_atomically_via};
pub use crate::error::FormatProblem;

pub(crate) use model::{decode_scene, encode_scene};
pub(crate) use samples::{decode_dataset, encode_dataset};
pub(crate) use v1::{decode_dataset_v1, decode_scene_v1};

use bytes::{Reader, Writer};

use crate::crc32::crc32;
use crate::{CoreError, Result};

/// The largest model file [`crate::SceneRrf::load`] reads (1 GiB).
pub const MAX_MODEL_BYTES: u64 = 1 << 30;
/// The largest binary sample file [`crate::data::Dataset::load_bin`] reads (16 GiB).
pub const MAX_SAMPLE_BYTES: u64 = 16 << 30;

/// The first 8 bytes of a model file.
pub const MODEL_MAGIC: [u8; 8] = *b"RRFMODEL";
/// The first 8 bytes of a binary sample file.
pub const SAMPLES_MAGIC: [u8; 8] = *b"RRFSAMPL";
/// The format version this build writes (it reads 1 and 2).
pub const VERSION: u32 = 2;
/// Size of the file header: magic, version, flags, sections length.
pub const HEADER_BYTES: usize = 24;
/// Size of a section header: tag and body length.
pub const SECTION_HEADER_BYTES: usize = 12;
/// Size of the checksum that ends the file.
pub const CHECKSUM_BYTES: usize = 4;

/// Section `LAYT` (required, both kinds): `n_p` and the material parameters'
/// names and meanings.
pub const TAG_LAYOUT: [u8; 4] = *b"LAYT";
/// Section `onam` (optional, both kinds): object names.
pub const TAG_OBJECT_NAMES: [u8; 4] = *b"onam";
/// Section `OBJT` (required, models): one object's kd-tree and leaves.
pub const TAG_OBJECT: [u8; 4] = *b"OBJT";
/// Section `lsta` (optional, models): one object's per-leaf training
/// statistics ([`crate::model::LeafStats`]).
pub const TAG_LEAF_STATS: [u8; 4] = *b"lsta";
/// Section `OENC` (required where present, models): the output encoding
/// of one object's leaves, written only for objects with a leaf that is not
/// [`crate::model::OutputEncoding::Linear`] (a reader that does not know it
/// must refuse the file rather than evaluate those leaves linearly).
pub const TAG_OUTPUT_ENCODING: [u8; 4] = *b"OENC";
/// Section `VANC` (required where present, models): the view anchor of one
/// object ([`crate::Rrf::with_view_anchor`]), written only for an object
/// that has one (a reader that does not know it must refuse the file rather
/// than feed that object's networks the caller's view direction).
pub const TAG_VIEW_ANCHOR: [u8; 4] = *b"VANC";
/// Section `DATA` (required, samples): inputs and targets.
pub const TAG_SAMPLES: [u8; 4] = *b"DATA";
/// Section `OBJS` (required, samples with an object column): object ids.
pub const TAG_SAMPLE_OBJECTS: [u8; 4] = *b"OBJS";
/// Section `vari` (optional, samples): the targets' variance.
pub const TAG_VARIANCE: [u8; 4] = *b"vari";

/// Whether a reader that does not know a section with this tag must refuse
/// the file: tags starting with an upper-case ASCII letter are required,
/// those starting with a lower-case one optional (skipped).
#[must_use]
pub fn is_required(tag: &[u8; 4]) -> bool {
    tag[0].is_ascii_uppercase()
}

/// Whether `tag` is a valid section tag: four ASCII letters or digits, the
/// first a letter.
#[must_use]
pub fn is_valid_tag(tag: &[u8; 4]) -> bool {
    tag[0].is_ascii_alphabetic() && tag.iter().all(u8::is_ascii_alphanumeric)
}

/// The activation of a network layer, as its code in the file.
///
/// This version evaluates networks whose hidden layers are [`Activation::Tanh`]
/// and whose output layer is [`Activation::Identity`]; a file with another
/// arrangement, or a code not listed here, is refused with an error naming
/// the layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Activation {
    /// `f(x) = x` (code 0): the linear output layer.
    Identity,
    /// `f(x) = tanh(x)` (code 1): hidden layers.
    Tanh,
}

impl Activation {
    /// The code stored in the file.
    #[must_use]
    pub fn code(self) -> u32 {
        match self {
            Activation::Identity => 0,
            Activation::Tanh => 1,
        }
    }

    /// The activation of a code, `None` for a code this version does not
    /// know.
    #[must_use]
    pub fn from_code(code: u32) -> Option<Self> {
        match code {
            0 => Some(Activation::Identity),
            1 => Some(Activation::Tanh),
            _ => None,
        }
    }
}

/// What kind of file a container holds.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Kind {
    pub magic: &'static [u8; 8],
    pub name: &'static str,
}

/// Model files.
pub(crate) const MODEL: Kind = Kind { magic: &MODEL_MAGIC, name: "an RRF model file" };

/// Binary sample files.
pub(crate) const SAMPLES: Kind = Kind { magic: &SAMPLES_MAGIC, name: "an RRF binary sample file" };

fn fail(origin: &str, problem: FormatProblem) -> CoreError {
    CoreError::Format { origin: origin.to_owned(), problem }
}

/// [`FormatProblem::Payload`] for a model or dataset that its validating
/// constructors refuse after decoding.
pub(crate) fn payload(origin: &str, e: CoreError) -> CoreError {
    fail(origin, FormatProblem::Payload { reason: e.to_string() })
}

fn u32_at(bytes: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]])
}

fn u64_at(bytes: &[u8], at: usize) -> u64 {
    let mut b = [0; 8];
    b.copy_from_slice(&bytes[at..at + 8]);
    u64::from_le_bytes(b)
}

/// Checks the magic bytes and returns the format version (not yet checked
/// to be one this build reads).
pub(crate) fn version(kind: Kind, bytes: &[u8], origin: &str) -> Result<u32> {
    let magic_len = bytes.len().min(8);
    if bytes.is_empty() || bytes[..magic_len] != kind.magic[..magic_len] {
        return Err(fail(
            origin,
            FormatProblem::WrongMagic { expected: kind.name, magic: std::str::from_utf8(kind.magic).unwrap_or("?") },
        ));
    }
    if bytes.len() < 12 {
        return Err(fail(origin, FormatProblem::TooShort { found: bytes.len() as u64, minimum: 12 }));
    }
    Ok(u32_at(bytes, 8))
}

/// A writer holding the header of a format-2 file of `kind`; sections are
/// appended with [`Writer::begin_section`], and [`finish`] completes it.
pub(crate) fn begin(kind: Kind) -> Writer {
    let mut w = Writer::default();
    w.bytes(kind.magic);
    w.u32(VERSION);
    w.u32(0);
    w.u64(0);
    w
}

/// Patches the sections' length into the header and appends the checksum.
pub(crate) fn finish(mut w: Writer) -> Vec<u8> {
    let sections = (w.len() - HEADER_BYTES) as u64;
    w.patch_u64(16, sections);
    let crc = crc32(w.as_bytes());
    w.u32(crc);
    w.into_bytes()
}

/// One section of a format-2 file.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Section<'a> {
    pub tag: [u8; 4],
    /// File offset of the tag.
    pub offset: u64,
    pub body: &'a [u8],
}

impl<'a> Section<'a> {
    /// A reader of the body; `label` names the section in errors.
    pub(crate) fn reader(&self, origin: &'a str, label: String) -> Reader<'a> {
        Reader::new(origin, label, self.body, self.offset + SECTION_HEADER_BYTES as u64)
    }
}

/// A tag as text for messages (escaped where not printable ASCII).
pub(crate) fn tag_text(tag: &[u8]) -> String {
    tag.iter().flat_map(|&b| std::ascii::escape_default(b)).map(char::from).collect()
}

/// Checks a format-2 file's header and checksum and splits it into its
/// sections, in file order. A section whose tag is not in `known` is
/// dropped if optional and refused if required.
pub(crate) fn sections<'a>(kind: Kind, bytes: &'a [u8], origin: &str, known: &[[u8; 4]]) -> Result<Vec<Section<'a>>> {
    version(kind, bytes, origin)?;
    let minimum = (HEADER_BYTES + CHECKSUM_BYTES) as u64;
    if (bytes.len() as u64) < minimum {
        return Err(fail(origin, FormatProblem::TooShort { found: bytes.len() as u64, minimum }));
    }
    let version = u32_at(bytes, 8);
    if version != VERSION {
        return Err(fail(origin, FormatProblem::UnsupportedVersion { found: version, supported: VERSION }));
    }
    let length = u64_at(bytes, 16);
    let expected = length.saturating_add(minimum);
    if expected != bytes.len() as u64 {
        return Err(fail(origin, FormatProblem::Length { expected, found: bytes.len() as u64 }));
    }
    let end = bytes.len() - CHECKSUM_BYTES;
    let (stored, computed) = (u32_at(bytes, end), crc32(&bytes[..end]));
    if stored != computed {
        return Err(fail(origin, FormatProblem::Checksum { stored, computed }));
    }
    if u32_at(bytes, 12) != 0 {
        return Err(fail(origin, FormatProblem::Reserved));
    }
    let mut out = Vec::new();
    let mut at = HEADER_BYTES;
    while at < end {
        let header_fail = |reason: String| fail(origin, FormatProblem::SectionHeader { offset: at as u64, reason });
        if end - at < SECTION_HEADER_BYTES {
            return Err(header_fail(format!(
                "a section header takes {SECTION_HEADER_BYTES} bytes, only {} are left before the checksum",
                end - at
            )));
        }
        let tag = [bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]];
        if !is_valid_tag(&tag) {
            return Err(header_fail(format!(
                "'{}' is not a section tag (four ASCII letters or digits, the first a letter)",
                tag_text(&tag)
            )));
        }
        let len = u64_at(bytes, at + 4);
        let left = (end - at - SECTION_HEADER_BYTES) as u64;
        if len > left {
            return Err(header_fail(format!(
                "section '{}' claims {len} bytes, only {left} are left before the checksum",
                tag_text(&tag)
            )));
        }
        let body_start = at + SECTION_HEADER_BYTES;
        // len <= left, so it fits a usize.
        let body = &bytes[body_start..body_start + len as usize];
        if known.contains(&tag) {
            out.push(Section { tag, offset: at as u64, body });
        } else if is_required(&tag) {
            return Err(fail(origin, FormatProblem::UnknownRequiredSection { tag: tag_text(&tag), offset: at as u64 }));
        }
        at = body_start + len as usize;
    }
    Ok(out)
}

/// The section with `tag`, refusing a second one; `None` when absent.
pub(crate) fn at_most_one<'s, 'a>(
    sections: &'s [Section<'a>],
    tag: [u8; 4],
    origin: &str,
) -> Result<Option<&'s Section<'a>>> {
    let mut found = sections.iter().filter(|s| s.tag == tag);
    let first = found.next();
    if let Some(second) = found.next() {
        return Err(fail(origin, FormatProblem::DuplicateSection { tag: tag_text(&tag), offset: second.offset }));
    }
    Ok(first)
}

/// The section with `tag`, which must be there exactly once.
pub(crate) fn exactly_one<'s, 'a>(
    sections: &'s [Section<'a>],
    tag: [u8; 4],
    name: &'static str,
    origin: &str,
) -> Result<&'s Section<'a>> {
    at_most_one(sections, tag, origin)?.ok_or_else(|| fail(origin, FormatProblem::MissingSection { tag: name }))
}

/// Reads a whole file of at most `limit` bytes.
pub(crate) fn read_file(path: &std::path::Path, limit: u64) -> Result<Vec<u8>> {
    use std::io::Read;
    let io_err = |source| CoreError::Io { path: path.to_owned(), source };
    let file = std::fs::File::open(path).map_err(io_err)?;
    let mut bytes = Vec::new();
    file.take(limit + 1).read_to_end(&mut bytes).map_err(io_err)?;
    if bytes.len() as u64 > limit {
        let found = std::fs::metadata(path).map_or(limit + 1, |m| m.len());
        return Err(fail(&path.display().to_string(), FormatProblem::TooLarge { found, limit }));
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(sections: &[(&[u8; 4], &[u8])]) -> Vec<u8> {
        let mut w = begin(MODEL);
        for (tag, body) in sections {
            let at = w.begin_section(tag);
            w.bytes(body);
            w.end_section(at);
        }
        finish(w)
    }

    fn problem(r: Result<Vec<Section<'_>>>) -> FormatProblem {
        match r {
            Err(CoreError::Format { problem, .. }) => problem,
            other => panic!("expected a format error, got {other:?}"),
        }
    }

    #[test]
    fn tags_and_their_rules() {
        assert!(is_required(b"LAYT") && !is_required(b"onam"));
        assert!(is_valid_tag(b"OBJT") && is_valid_tag(b"x123"));
        assert!(!is_valid_tag(b"1abc") && !is_valid_tag(b"ab c") && !is_valid_tag(b"ab\xffc"));
        assert_eq!(tag_text(b"a\x00\xff"), "a\\x00\\xff");
        for a in [Activation::Identity, Activation::Tanh] {
            assert_eq!(Activation::from_code(a.code()), Some(a));
        }
        assert_eq!(Activation::from_code(2), None);
    }

    #[test]
    fn sections_split_skip_and_refuse() {
        let b = file(&[(b"LAYT", b"abc"), (b"xtra", b"skip me"), (b"OBJT", b"")]);
        assert_eq!(b.len(), HEADER_BYTES + 3 * SECTION_HEADER_BYTES + 10 + CHECKSUM_BYTES);
        let s = sections(MODEL, &b, "m", &[*b"LAYT", *b"OBJT"]).unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!((s[0].tag, s[0].offset, s[0].body), (*b"LAYT", 24, &b"abc"[..]));
        assert_eq!((s[1].tag, s[1].offset, s[1].body.len()), (*b"OBJT", 24 + 15 + 19, 0));
        assert_eq!(
            problem(sections(MODEL, &b, "m", &[*b"LAYT"])),
            FormatProblem::UnknownRequiredSection { tag: "OBJT".into(), offset: 58 }
        );
        let two = file(&[(b"LAYT", b""), (b"LAYT", b"")]);
        let s = sections(MODEL, &two, "m", &[*b"LAYT"]).unwrap();
        assert!(matches!(
            at_most_one(&s, *b"LAYT", "m"),
            Err(CoreError::Format { problem: FormatProblem::DuplicateSection { offset: 36, .. }, .. })
        ));
        assert!(exactly_one(&s[..0], *b"LAYT", "LAYT", "m").is_err());
        let bad_tag = file(&[(b"LA T", b"")]);
        assert!(matches!(
            problem(sections(MODEL, &bad_tag, "m", &[])),
            FormatProblem::SectionHeader { offset: 24, .. }
        ));
    }

    #[test]
    fn header_and_checksum_are_checked() {
        let good = file(&[(b"LAYT", b"abc")]);
        assert_eq!(version(MODEL, &good, "m").unwrap(), 2);
        assert!(matches!(
            version(SAMPLES, &good, "m"),
            Err(CoreError::Format { problem: FormatProblem::WrongMagic { .. }, .. })
        ));
        assert!(matches!(
            version(MODEL, &good[..9], "m"),
            Err(CoreError::Format { problem: FormatProblem::TooShort { .. }, .. })
        ));
        assert!(version(MODEL, &[], "m").is_err());
        let mut b = good.clone();
        b[8] = 3;
        assert_eq!(
            problem(sections(MODEL, &b, "m", &[])),
            FormatProblem::UnsupportedVersion { found: 3, supported: 2 }
        );
        let mut b = good.clone();
        b[13] = 1;
        assert!(matches!(problem(sections(MODEL, &b, "m", &[])), FormatProblem::Checksum { .. }));
        let mut b = good.clone();
        b.push(0);
        assert!(matches!(problem(sections(MODEL, &b, "m", &[])), FormatProblem::Length { .. }));
        let mut b = good.clone();
        b[16..24].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(matches!(problem(sections(MODEL, &b, "m", &[])), FormatProblem::Length { expected: u64::MAX, .. }));
        // A section length past the end, with a valid checksum.
        let mut b = good[..good.len() - 4].to_vec();
        b[28..36].copy_from_slice(&4u64.to_le_bytes());
        let crc = crc32(&b);
        b.extend_from_slice(&crc.to_le_bytes());
        assert!(matches!(problem(sections(MODEL, &b, "m", &[])), FormatProblem::SectionHeader { offset: 24, .. }));
        // Flags that are not zero, with a valid checksum.
        let mut b = good[..good.len() - 4].to_vec();
        b[12] = 1;
        let crc = crc32(&b);
        b.extend_from_slice(&crc.to_le_bytes());
        assert_eq!(problem(sections(MODEL, &b, "m", &[])), FormatProblem::Reserved);
    }
}
