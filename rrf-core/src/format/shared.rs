//! The sections both kinds of file share: `LAYT` (the attribute layout and
//! the material parameters' names and meanings) and `onam` (object names).

use super::bytes::Writer;
use super::{Section, TAG_LAYOUT, TAG_OBJECT_NAMES};
use crate::meta::{self, MAX_MEANING_BYTES, MAX_NAME_BYTES, MaterialParam};
use crate::{Layout, Result};

/// `LAYT`: `u32 n_p`, then per parameter its name and meaning as texts.
pub(crate) fn write_layout(w: &mut Writer, layout: Layout, params: &[MaterialParam]) {
    let at = w.begin_section(&TAG_LAYOUT);
    w.count(layout.n_p());
    for p in params {
        w.text(&p.name);
        w.text(&p.meaning);
    }
    w.end_section(at);
}

/// Reads `LAYT`.
pub(crate) fn read_layout(section: &Section<'_>, origin: &str) -> Result<(Layout, Vec<MaterialParam>)> {
    let mut r = section.reader(origin, "LAYT".into());
    let at = r.offset();
    let n_p = r.u32("n_p")?;
    let layout = Layout::new(n_p as usize).map_err(|e| r.invalid("n_p", at, e))?;
    let mut params = Vec::with_capacity(layout.n_p());
    for k in 0..layout.n_p() {
        r.context = format!("material parameter {k}, ");
        let name = r.text(MAX_NAME_BYTES, "name")?;
        let meaning = r.text(MAX_MEANING_BYTES, "meaning")?;
        params.push(MaterialParam { name, meaning });
    }
    r.context.clear();
    meta::check_params(layout, &params).map_err(|e| r.invalid("material parameters", at + 4, e))?;
    r.finish()?;
    Ok((layout, params))
}

/// `onam`, when there are names: `u32 count`, then per name `u32 id` and
/// the name as text, ids increasing.
pub(crate) fn write_names<'n>(w: &mut Writer, names: impl ExactSizeIterator<Item = (u32, &'n str)>) {
    if names.len() == 0 {
        return;
    }
    let at = w.begin_section(&TAG_OBJECT_NAMES);
    w.count(names.len());
    for (id, name) in names {
        w.u32(id);
        w.text(name);
    }
    w.end_section(at);
}

/// Reads `onam`.
pub(crate) fn read_names(section: &Section<'_>, origin: &str) -> Result<Vec<(u32, String)>> {
    let mut r = section.reader(origin, "onam".into());
    let count = r.u32("count")?;
    let mut names: Vec<(u32, String)> = Vec::new();
    for i in 0..count {
        r.context = format!("name {i}, ");
        let at = r.offset();
        let id = r.u32("object id")?;
        if let Some(&(last, _)) = names.last()
            && id <= last
        {
            return Err(r.invalid("object id", at, format!("ids must increase, {id} follows {last}")));
        }
        let name = r.text(MAX_NAME_BYTES, "name")?;
        meta::check_text("object name", &name, MAX_NAME_BYTES, false).map_err(|e| r.invalid("name", at + 4, e))?;
        names.push((id, name));
    }
    r.context.clear();
    r.finish()?;
    Ok(names)
}
