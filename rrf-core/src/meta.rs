//! Descriptive metadata that models and sample files carry: the names of
//! objects and the names and meanings of the material parameters `a`.
//!
//! None of it changes evaluation; it tells a reader what the numbers are
//! (`a0` is "albedo red", object 5 is "back wall").

use crate::{CoreError, Layout, Result};

/// The longest object or material parameter name, in UTF-8 bytes.
pub const MAX_NAME_BYTES: usize = 255;
/// The longest meaning of a material parameter, in UTF-8 bytes.
pub const MAX_MEANING_BYTES: usize = 1023;

/// The name and meaning of one material parameter `a_k`, e.g. `a0`,
/// "albedo red".
///
/// Names are non-empty, meanings may be empty; neither may contain control
/// characters (`char::is_control`: line breaks, tabs, escapes), and they are
/// at most [`MAX_NAME_BYTES`] and [`MAX_MEANING_BYTES`] long. The names of a
/// model's parameters are distinct. These rules are checked where the
/// descriptions are attached ([`crate::SceneRrf::with_material_params`],
/// [`crate::data::Dataset::with_material_params`]) and when a file is read.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct MaterialParam {
    /// Short name, e.g. `a0` or `albedo_r`.
    pub name: String,
    /// What the parameter means, e.g. "albedo red"; may be empty.
    pub meaning: String,
}

impl MaterialParam {
    /// A description from a name and a meaning.
    #[must_use]
    pub fn new(name: impl Into<String>, meaning: impl Into<String>) -> Self {
        Self { name: name.into(), meaning: meaning.into() }
    }

    /// The default description of `a_k`: name `a{k}` (its sample-file
    /// column), empty meaning.
    #[must_use]
    pub fn default_for(k: usize) -> Self {
        Self { name: format!("a{k}"), meaning: String::new() }
    }
}

/// The default descriptions of a layout's parameters.
pub(crate) fn default_params(layout: Layout) -> Vec<MaterialParam> {
    (0..layout.n_p()).map(MaterialParam::default_for).collect()
}

/// Checks a text against the rules of [`MaterialParam`]; `what` names it in
/// the error.
pub(crate) fn check_text(what: &'static str, text: &str, max: usize, allow_empty: bool) -> Result<()> {
    let fail = |reason| Err(CoreError::InvalidParameter { parameter: what, value: format!("{text:?}"), reason });
    if text.is_empty() && !allow_empty {
        return fail("must not be empty");
    }
    if text.len() > max {
        return fail(if max == MAX_NAME_BYTES {
            "is longer than 255 bytes (MAX_NAME_BYTES)"
        } else {
            "is longer than 1023 bytes (MAX_MEANING_BYTES)"
        });
    }
    if text.chars().any(char::is_control) {
        return fail("must not contain control characters");
    }
    Ok(())
}

/// Validates the parameter descriptions of a layout.
pub(crate) fn check_params(layout: Layout, params: &[MaterialParam]) -> Result<()> {
    if params.len() != layout.n_p() {
        return Err(CoreError::DimensionMismatch {
            what: "material parameter descriptions (n_p)".into(),
            expected: layout.n_p(),
            found: params.len(),
        });
    }
    for (k, p) in params.iter().enumerate() {
        check_text("material parameter name", &p.name, MAX_NAME_BYTES, false)?;
        check_text("material parameter meaning", &p.meaning, MAX_MEANING_BYTES, true)?;
        if params[..k].iter().any(|q| q.name == p.name) {
            return Err(CoreError::InvalidParameter {
                parameter: "material parameter name",
                value: format!("{:?}", p.name),
                reason: "names two material parameters",
            });
        }
    }
    Ok(())
}

/// Object names sorted by id; empty names are dropped (an object without a
/// name and one with an empty name are the same).
///
/// # Errors
/// [`CoreError::InvalidParameter`] for an id named twice or a name that
/// breaks the rules of [`MaterialParam`] names.
pub(crate) fn object_names<S: Into<String>>(names: impl IntoIterator<Item = (u32, S)>) -> Result<Vec<(u32, String)>> {
    let mut out: Vec<(u32, String)> = Vec::new();
    for (id, name) in names {
        let name = name.into();
        if name.is_empty() {
            continue;
        }
        check_text("object name", &name, MAX_NAME_BYTES, false)?;
        out.push((id, name));
    }
    out.sort_by_key(|(id, _)| *id);
    if let Some(w) = out.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(CoreError::InvalidParameter {
            parameter: "object names",
            value: w[0].0.to_string(),
            reason: "the object id is named twice",
        });
    }
    Ok(out)
}

/// The name of `id` in a list from [`object_names`].
pub(crate) fn find_name(names: &[(u32, String)], id: u32) -> Option<&str> {
    names.binary_search_by_key(&id, |(i, _)| *i).ok().map(|i| names[i].1.as_str())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texts_are_checked() {
        assert!(check_text("n", "albedo red", MAX_NAME_BYTES, false).is_ok());
        assert!(check_text("n", "mur du fond — back wall", MAX_NAME_BYTES, false).is_ok());
        assert!(check_text("n", "", MAX_NAME_BYTES, false).is_err());
        assert!(check_text("n", "", MAX_MEANING_BYTES, true).is_ok());
        assert!(check_text("n", "a\nb", MAX_NAME_BYTES, false).is_err());
        assert!(check_text("n", "a\u{85}b", MAX_NAME_BYTES, false).is_err());
        assert!(check_text("n", &"x".repeat(255), MAX_NAME_BYTES, false).is_ok());
        assert!(check_text("n", &"x".repeat(256), MAX_NAME_BYTES, false).is_err());
        assert!(check_text("n", &"é".repeat(512), MAX_MEANING_BYTES, true).is_err());
    }

    #[test]
    fn params_and_names_are_checked() {
        let l = Layout::new(2).unwrap();
        assert!(check_params(l, &default_params(l)).is_ok());
        assert_eq!(default_params(l)[1], MaterialParam::new("a1", ""));
        assert!(check_params(l, &default_params(Layout::new(3).unwrap())).is_err());
        assert!(check_params(l, &[MaterialParam::new("x", ""), MaterialParam::new("x", "y")]).is_err());
        let names = object_names([(5, "b"), (2, "a"), (7, "")]).unwrap();
        assert_eq!(names, vec![(2, "a".to_owned()), (5, "b".to_owned())]);
        assert_eq!(find_name(&names, 5), Some("b"));
        assert_eq!(find_name(&names, 7), None);
        assert!(object_names([(1, "a"), (1, "b")]).is_err());
        assert!(object_names([(1, "a\tb")]).is_err());
    }
}
