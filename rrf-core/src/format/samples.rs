//! The binary sample file's sections: `LAYT`, `onam`, `DATA`, `OBJS` and
//! `vari`.

use super::bytes::Reader;
use super::{
    SAMPLES, TAG_LAYOUT, TAG_OBJECT_NAMES, TAG_SAMPLE_OBJECTS, TAG_SAMPLES, TAG_VARIANCE, at_most_one, begin,
    exactly_one, finish, payload, sections, shared,
};
use crate::Result;
use crate::dataset::Dataset;
use crate::dataset::TARGET_NAMES;
use crate::dataset::VARIANCE_NAMES;

/// The samples as a format-2 file.
pub(crate) fn encode_dataset(data: &Dataset) -> Vec<u8> {
    let n = data.len() as u64;
    let mut w = begin(SAMPLES);
    shared::write_layout(&mut w, data.layout(), data.material_params());
    shared::write_names(&mut w, data.object_names());
    let at = w.begin_section(&TAG_SAMPLES);
    w.u64(n);
    for column in data.input_columns() {
        w.f32s(column);
    }
    for c in 0..3 {
        w.f32s(data.target(c).unwrap_or_default());
    }
    w.end_section(at);
    if let Some(objects) = data.objects() {
        let at = w.begin_section(&TAG_SAMPLE_OBJECTS);
        w.u64(n);
        for &o in objects {
            w.u32(o);
        }
        w.end_section(at);
    }
    if data.has_variance() {
        let at = w.begin_section(&TAG_VARIANCE);
        w.u64(n);
        for c in 0..3 {
            w.f32s(data.variance(c).unwrap_or_default());
        }
        w.end_section(at);
    }
    finish(w)
}

/// Reads the sample count that starts `DATA`, `OBJS` and `vari`, checking it
/// against `DATA`'s.
fn count(r: &mut Reader<'_>, expected: Option<u64>) -> Result<u64> {
    let at = r.offset();
    let n = r.u64("sample count")?;
    match expected {
        Some(e) if e != n => Err(r.invalid("sample count", at, format!("{n}, but section DATA has {e} samples"))),
        _ => Ok(n),
    }
}

/// Samples from format-2 bytes.
pub(crate) fn decode_dataset(bytes: &[u8], origin: &str) -> Result<Dataset> {
    let known = [TAG_LAYOUT, TAG_OBJECT_NAMES, TAG_SAMPLES, TAG_SAMPLE_OBJECTS, TAG_VARIANCE];
    let all = sections(SAMPLES, bytes, origin, &known)?;
    let (layout, params) = shared::read_layout(exactly_one(&all, TAG_LAYOUT, "LAYT", origin)?, origin)?;
    let names = match at_most_one(&all, TAG_OBJECT_NAMES, origin)? {
        Some(s) => shared::read_names(s, origin)?,
        None => Vec::new(),
    };

    let section = exactly_one(&all, TAG_SAMPLES, "DATA", origin)?;
    let mut r = section.reader(origin, "DATA".into());
    let n = count(&mut r, None)?;
    let data_at = r.offset();
    let mut inputs = Vec::with_capacity(layout.dim());
    for k in 0..layout.dim() {
        inputs.push(r.f32s(n, &format!("column {}", layout.column_name(k).unwrap_or_default()))?);
    }
    let mut targets: [Vec<f32>; 3] = Default::default();
    for (t, name) in targets.iter_mut().zip(TARGET_NAMES) {
        *t = r.f32s(n, &format!("column {name}"))?;
    }
    r.finish()?;

    let objects = match at_most_one(&all, TAG_SAMPLE_OBJECTS, origin)? {
        Some(s) => {
            let mut r = s.reader(origin, "OBJS".into());
            count(&mut r, Some(n))?;
            let ids = r.u32s(n, "object ids")?;
            r.finish()?;
            Some(ids)
        }
        None => None,
    };
    let data = Dataset::from_columns(layout, inputs, targets, objects).map_err(|e| r.invalid("samples", data_at, e))?;

    let data = match at_most_one(&all, TAG_VARIANCE, origin)? {
        Some(s) => {
            let mut r = s.reader(origin, "vari".into());
            count(&mut r, Some(n))?;
            let at = r.offset();
            let mut v: [Vec<f32>; 3] = Default::default();
            for (c, name) in v.iter_mut().zip(VARIANCE_NAMES) {
                *c = r.f32s(n, &format!("column {name}"))?;
            }
            r.finish()?;
            data.with_variance(v).map_err(|e| r.invalid("variance", at, e))?
        }
        None => data,
    };
    // Both were validated as they were read.
    data.with_object_names(names).and_then(|d| d.with_material_params(params)).map_err(|e| payload(origin, e))
}
