//! The framed binary container shared by model files and binary sample
//! files: a fixed header, then a bincode payload.
//!
//! # Byte layout (all integers little-endian)
//! | offset | size | field |
//! |-------:|-----:|-------|
//! | 0  | 8 | magic: `RRFMODEL` (model) or `RRFSAMPL` (samples) |
//! | 8  | 4 | format version (`u32`), currently 1 |
//! | 12 | 4 | `n_p` of the attribute layout (`u32`) |
//! | 16 | 8 | payload length in bytes (`u64`) |
//! | 24 | 4 | CRC-32 (IEEE, as `zlib.crc32`) of the payload (`u32`) |
//! | 28 | 4 | reserved, zero |
//! | 32 | … | payload: bincode 2 (serde), little-endian, fixed-width integers |
//!
//! In the payload, bincode's fixed-int encoding writes a struct as its fields
//! in declaration order, a `Vec` as a `u64` length then its elements, an
//! `f32` as its 4 IEEE bytes, an enum as a `u32` variant index then its
//! fields, and an `Option` as one byte (0/1) then the value.
//!
//! Every field of the header is checked, the checksum before the payload is
//! decoded, so a flipped bit anywhere is reported as corruption. Decoding a
//! payload that passes the checksum cannot allocate without bound either:
//! it reads from a slice of known length, and serde caps the memory it
//! reserves ahead for a sequence at 1 MiB whatever length a field claims.

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::crc32::crc32;
use crate::{CoreError, FormatProblem, Result};

/// Size of the header in bytes.
pub const HEADER_BYTES: usize = 32;

/// What kind of file a container holds.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Kind {
    pub magic: &'static [u8; 8],
    pub name: &'static str,
    pub version: u32,
}

/// Model files.
pub(crate) const MODEL: Kind = Kind { magic: b"RRFMODEL", name: "an RRF model file", version: 1 };

/// Binary sample files.
pub(crate) const SAMPLES: Kind = Kind { magic: b"RRFSAMPL", name: "an RRF binary sample file", version: 1 };

fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_little_endian().with_fixed_int_encoding()
}

/// Encodes `value` behind a header.
pub(crate) fn encode<T: Serialize>(kind: Kind, n_p: u32, value: &T) -> Result<Vec<u8>> {
    let payload = bincode::serde::encode_to_vec(value, config()).map_err(|e| CoreError::Format {
        origin: "<encoder>".into(),
        problem: FormatProblem::Payload { reason: e.to_string() },
    })?;
    let mut out = Vec::with_capacity(HEADER_BYTES + payload.len());
    out.extend_from_slice(kind.magic);
    out.extend_from_slice(&kind.version.to_le_bytes());
    out.extend_from_slice(&n_p.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&crc32(&payload).to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes());
    out.extend_from_slice(&payload);
    Ok(out)
}

fn u32_at(bytes: &[u8], at: usize) -> u32 {
    let mut b = [0; 4];
    b.copy_from_slice(&bytes[at..at + 4]);
    u32::from_le_bytes(b)
}

/// Checks the header and decodes the payload; returns the header's `n_p`
/// and the value.
pub(crate) fn decode<T: DeserializeOwned>(kind: Kind, bytes: &[u8], origin: &str) -> Result<(u32, T)> {
    let fail = |problem| CoreError::Format { origin: origin.to_owned(), problem };
    let magic_len = bytes.len().min(8);
    if bytes[..magic_len] != kind.magic[..magic_len] || bytes.is_empty() {
        return Err(fail(FormatProblem::WrongMagic {
            expected: kind.name,
            magic: std::str::from_utf8(kind.magic).unwrap_or("?"),
        }));
    }
    if bytes.len() < HEADER_BYTES {
        return Err(fail(FormatProblem::Length { expected: HEADER_BYTES as u64, found: bytes.len() as u64 }));
    }
    let version = u32_at(bytes, 8);
    if version != kind.version {
        return Err(fail(FormatProblem::UnsupportedVersion { found: version, supported: kind.version }));
    }
    let n_p = u32_at(bytes, 12);
    let mut len = [0; 8];
    len.copy_from_slice(&bytes[16..24]);
    let expected = u64::from_le_bytes(len).saturating_add(HEADER_BYTES as u64);
    if expected != bytes.len() as u64 {
        return Err(fail(FormatProblem::Length { expected, found: bytes.len() as u64 }));
    }
    if u32_at(bytes, 28) != 0 {
        return Err(fail(FormatProblem::Reserved));
    }
    let payload = &bytes[HEADER_BYTES..];
    let (stored, computed) = (u32_at(bytes, 24), crc32(payload));
    if stored != computed {
        return Err(fail(FormatProblem::Checksum { stored, computed }));
    }
    let (value, used) = bincode::serde::decode_from_slice(payload, config())
        .map_err(|e| fail(FormatProblem::Payload { reason: e.to_string() }))?;
    if used != payload.len() {
        return Err(fail(FormatProblem::Payload {
            reason: format!("{} bytes follow the encoded value", payload.len() - used),
        }));
    }
    Ok((n_p, value))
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
        return Err(CoreError::Format {
            origin: path.display().to_string(),
            problem: FormatProblem::TooLarge { found, limit },
        });
    }
    Ok(bytes)
}
