//! The error type of `rrf-core`.

use std::io;
use std::path::PathBuf;

use thiserror::Error;

/// Everything that can go wrong in `rrf-core`.
///
/// Evaluation ([`crate::Rrf::eval`]) never fails; these errors come from
/// constructing models, reading and writing files, and from size mismatches
/// in the batch API.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum CoreError {
    /// A sample file (CSV) is malformed; `line` and `column` are 1-based.
    /// `column` is 0 when the problem concerns the whole line.
    #[error("{origin}: line {line}{}: {problem}", column_suffix(*column))]
    Csv {
        /// The file path, or a name for in-memory input.
        origin: String,
        /// Line number, 1-based (the header is line 1).
        line: usize,
        /// Column number, 1-based; 0 when the problem is not in one column.
        column: usize,
        /// What is wrong.
        problem: CsvProblem,
    },

    /// A model or binary sample file could not be decoded.
    #[error("{origin}: {problem}")]
    Format {
        /// The file path, or a name for in-memory input.
        origin: String,
        /// What is wrong.
        problem: FormatProblem,
    },

    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: io::Error,
    },

    /// Two things that must have the same size do not.
    #[error("{what}: expected {expected}, found {found}")]
    DimensionMismatch {
        /// What was being compared, e.g. `"input columns"`.
        what: String,
        /// The size required.
        expected: usize,
        /// The size given.
        found: usize,
    },

    /// A parameter is out of its allowed range.
    #[error("{parameter} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        parameter: &'static str,
        /// Its value, as given.
        value: String,
        /// The rule it breaks.
        reason: &'static str,
    },

    /// A number that must be finite is NaN or infinite.
    #[error("{what}[{index}] = {value} is not finite")]
    NonFinite {
        /// Which array, e.g. `"layer 1 weights"` or `"column vx"`.
        what: String,
        /// Index of the value in that array.
        index: usize,
        /// The value (widened to f64 for display).
        value: f64,
    },

    /// A network, normalisation or mask is inconsistent.
    #[error("invalid model: {reason}")]
    InvalidModel {
        /// What is inconsistent, with the numbers involved.
        reason: String,
    },

    /// A column to be normalised has no usable range; the layout must drop it.
    #[error(
        "column {column}: range [{min}, {max}] is too small to scale (gain would exceed 1e14); drop the column from the layout"
    )]
    DegenerateColumn {
        /// Index of the column among those given.
        column: usize,
        /// Its smallest value.
        min: f32,
        /// Its largest value.
        max: f32,
    },

    /// A model has no network for the object a sample refers to.
    #[error("object {object} has no model")]
    UnknownObject {
        /// The object id.
        object: u32,
    },

    /// Per-leaf training statistics break a rule of
    /// [`crate::model::LeafStats`].
    #[error("leaf statistics of object {object}, leaf {leaf}: {field}: {reason}")]
    InvalidLeafStats {
        /// The object id.
        object: u32,
        /// The leaf (payload) index in the object's tree.
        leaf: usize,
        /// The field that breaks the rule, e.g. `"train_error"`.
        field: &'static str,
        /// The value and the rule it breaks.
        reason: String,
    },

    /// The kd-tree of a model is invalid.
    #[error(transparent)]
    KdTree(#[from] rrf_kdtree::KdTreeError),
}

fn column_suffix(column: usize) -> String {
    if column == 0 { String::new() } else { format!(", column {column}") }
}

/// What is wrong in a sample file, see [`CoreError::Csv`].
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum CsvProblem {
    /// The file has no header row.
    #[error("the file is empty; a header row naming the columns is required")]
    Empty,
    /// The header lacks a required column.
    #[error(
        "header has no column '{name}' (required: object?,px,py,pz,vx,vy,vz,lx,ly,lz,nx,ny,nz,a0..,r,g,b, optionally var_r,var_g,var_b)"
    )]
    MissingColumn {
        /// The missing column.
        name: String,
    },
    /// The header names a column this format does not have.
    #[error("unknown header column '{name}'")]
    UnknownColumn {
        /// The unexpected name.
        name: String,
    },
    /// The header names a column twice.
    #[error("header column '{name}' appears twice")]
    DuplicateColumn {
        /// The repeated name.
        name: String,
    },
    /// The material parameter columns are not `a0..a{n_p-1}` without gaps.
    #[error("material parameters must be a0..a{{n_p-1}} without gaps: '{present}' is present but '{missing}' is not")]
    ParameterGap {
        /// A parameter column that is present.
        present: String,
        /// The lower-numbered one that is missing.
        missing: String,
    },
    /// Some but not all of the variance columns `var_r,var_g,var_b` are
    /// present.
    #[error(
        "the variance columns come as all three of var_r,var_g,var_b or none: '{present}' is present but '{missing}' is not"
    )]
    PartialVariance {
        /// A variance column that is present.
        present: String,
        /// One that is missing.
        missing: String,
    },
    /// A variance is negative.
    #[error("column '{name}': '{text}' is negative, a variance must be >= 0")]
    NegativeVariance {
        /// The column's name.
        name: String,
        /// The field's text.
        text: String,
    },
    /// The file's n_p differs from the one the caller requires.
    #[error("the header has {found} material parameters (n_p), the layout requires {expected}")]
    LayoutMismatch {
        /// The caller's n_p.
        expected: usize,
        /// The file's n_p.
        found: usize,
    },
    /// A row has the wrong number of fields.
    #[error("expected {expected} fields as in the header, found {found}")]
    FieldCount {
        /// The header's column count.
        expected: usize,
        /// The row's field count.
        found: usize,
    },
    /// A field is not a number.
    #[error("column '{name}': expected a number, found '{text}'")]
    NotANumber {
        /// The column's name.
        name: String,
        /// The field's text.
        text: String,
    },
    /// A field is NaN or infinite.
    #[error("column '{name}': '{text}' is not a finite number")]
    NonFinite {
        /// The column's name.
        name: String,
        /// The field's text.
        text: String,
    },
    /// The object id is not a non-negative integer that fits in u32.
    #[error("column 'object': expected an integer id in 0..=4294967295, found '{text}'")]
    BadObjectId {
        /// The field's text.
        text: String,
    },
    /// The line is not UTF-8.
    #[error("the line is not valid UTF-8")]
    NotUtf8,
    /// The line is longer than the reader accepts.
    #[error("the line is longer than {limit} bytes")]
    LineTooLong {
        /// The limit in bytes.
        limit: usize,
    },
}

/// What is wrong in a model or binary sample file, see [`CoreError::Format`].
///
/// Byte offsets count from the start of the file.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum FormatProblem {
    /// The file does not start with the expected magic bytes.
    #[error("not {expected} (the file does not start with the magic bytes {magic:?})")]
    WrongMagic {
        /// What kind of file was expected.
        expected: &'static str,
        /// The magic bytes it should start with.
        magic: &'static str,
    },
    /// The file's format version is not supported by this build.
    #[error("format version {found} is not supported (this build reads versions 1 to {supported})")]
    UnsupportedVersion {
        /// The file's version.
        found: u32,
        /// The newest version this build reads.
        supported: u32,
    },
    /// The file is too short to hold its header.
    #[error("the file has {found} bytes, fewer than the {minimum} of its header: the file is truncated")]
    TooShort {
        /// The file's size.
        found: u64,
        /// The size of the header (and, in format 2, the checksum).
        minimum: u64,
    },
    /// The file is shorter or longer than its header says.
    #[error("the header announces {expected} bytes, the file has {found}: the file is truncated or has trailing data")]
    Length {
        /// Size announced by the header, header included.
        expected: u64,
        /// Actual size.
        found: u64,
    },
    /// The file is larger than the loader accepts.
    #[error("the file has {found} bytes, more than the limit of {limit}")]
    TooLarge {
        /// The file's size.
        found: u64,
        /// The limit.
        limit: u64,
    },
    /// The stored checksum does not match the content.
    #[error("checksum mismatch (stored {stored:#010x}, computed {computed:#010x}): the file is corrupted")]
    Checksum {
        /// The CRC-32 stored in the file.
        stored: u32,
        /// The CRC-32 of the content as read.
        computed: u32,
    },
    /// A reserved header field (format 1) or the flags (format 2) are not
    /// zero.
    #[error("reserved header bytes are not zero: the file is corrupted or from a newer writer")]
    Reserved,
    /// The header's layout disagrees with the payload's (format 1).
    #[error("the header says n_p = {header}, the payload says n_p = {payload}")]
    LayoutMismatch {
        /// n_p in the header.
        header: u32,
        /// n_p in the payload.
        payload: u32,
    },
    /// The content passed the checksum but does not decode to a valid value
    /// (format 1, whose payload has no named fields).
    #[error("the payload does not decode: {reason}")]
    Payload {
        /// The decoder's or validator's message.
        reason: String,
    },
    /// A section header is damaged: its tag is not four ASCII letters or
    /// digits starting with a letter, or its length runs past the last
    /// section.
    #[error("section header at byte {offset}: {reason}")]
    SectionHeader {
        /// Offset of the section header.
        offset: u64,
        /// What is wrong.
        reason: String,
    },
    /// A section this build does not know is marked required (its tag
    /// starts with an upper-case letter): the file needs a newer reader.
    #[error(
        "section '{tag}' at byte {offset} is required to read the file (its tag starts with an upper-case letter) but unknown to this build: the file needs a newer reader"
    )]
    UnknownRequiredSection {
        /// The tag.
        tag: String,
        /// Offset of the section header.
        offset: u64,
    },
    /// A section that may appear once appears again.
    #[error("section '{tag}' appears a second time, at byte {offset}")]
    DuplicateSection {
        /// The tag.
        tag: String,
        /// Offset of the second section's header.
        offset: u64,
    },
    /// A required section is missing.
    #[error("the file has no '{tag}' section")]
    MissingSection {
        /// The missing section's tag.
        tag: &'static str,
    },
    /// A field runs past the end of its section.
    #[error("section {section}, {field} at byte {offset}: needs {needed} bytes, the section has {available} left")]
    Truncated {
        /// The section, e.g. `OBJT #1 (object 5)`.
        section: String,
        /// The field, e.g. `leaf 0, layer 1 weights`.
        field: String,
        /// Offset of the field.
        offset: u64,
        /// Bytes the field needs (as claimed by the counts before it).
        needed: u64,
        /// Bytes left in the section.
        available: u64,
    },
    /// A field holds a value the format does not allow, or the values do not
    /// make a valid model or dataset.
    #[error("section {section}, {field} at byte {offset}: {reason}")]
    Invalid {
        /// The section, e.g. `OBJT #1 (object 5)`.
        section: String,
        /// The field, e.g. `leaf 0, input normalisation`.
        field: String,
        /// Offset of the field (of the first field of a group).
        offset: u64,
        /// What is wrong.
        reason: String,
    },
    /// A network layer names an activation this build cannot evaluate.
    #[error(
        "section {section}, {field} at byte {offset}: activation code {code} is not one this build can evaluate (0 = identity, 1 = tanh)"
    )]
    UnknownActivation {
        /// The section.
        section: String,
        /// The field, e.g. `leaf 0, layer 1 activation`.
        field: String,
        /// Offset of the code.
        offset: u64,
        /// The code.
        code: u32,
    },
    /// A known section is longer than its content.
    #[error("section {section}: {count} unexpected bytes at byte {offset} after its last field")]
    TrailingBytes {
        /// The section.
        section: String,
        /// Offset of the first unexpected byte.
        offset: u64,
        /// How many bytes follow the last field.
        count: u64,
    },
}

/// Shorthand for results in this crate.
pub type Result<T, E = CoreError> = std::result::Result<T, E>;

/// What a check names in its error: a fixed text, or a closure that builds
/// the text, called only when the check fails (so that the hot paths that
/// check their inputs, such as `Rrf::eval_batch`, allocate nothing).
pub(crate) trait Label {
    fn text(self) -> String;
}

impl Label for &str {
    fn text(self) -> String {
        self.to_owned()
    }
}

impl<F: FnOnce() -> String> Label for F {
    fn text(self) -> String {
        self()
    }
}

/// Checks a length: [`CoreError::DimensionMismatch`] naming `what` unless
/// `found == expected`.
#[inline]
pub(crate) fn check_len(what: impl Label, expected: usize, found: usize) -> Result<()> {
    if expected == found { Ok(()) } else { Err(CoreError::DimensionMismatch { what: what.text(), expected, found }) }
}

/// Checks that every value is finite: [`CoreError::NonFinite`] naming `what`
/// and the first bad index otherwise.
pub(crate) fn check_finite(values: &[f32], what: impl Label) -> Result<()> {
    match values.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(index) => Err(CoreError::NonFinite { what: what.text(), index, value: f64::from(values[index]) }),
    }
}
