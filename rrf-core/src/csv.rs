//! The sample file: CSV with a header row (DESIGN §4).
//!
//! Columns `px,py,pz,vx,vy,vz,lx,ly,lz,nx,ny,nz,a0,…,a{n_p−1},r,g,b`, with an
//! optional `object` column (a non-negative integer id) and optional
//! variance columns `var_r,var_g,var_b` (all three or none; each value
//! finite and `>= 0`). Columns are matched by name, so their order is free;
//! the writer uses the order above with `object` first and the variance
//! last. Fields are plain numbers (no quoting); surrounding spaces
//! and blank lines are ignored, and `\r\n` line ends are accepted.
//!
//! The format is written by hand rather than with the `csv` crate because it
//! has no quoting or escaping to handle, and `rrf-core` keeps its
//! dependencies to the few a renderer must link (DESIGN §2).

use std::fs::File;
use std::io::{self, BufRead, BufReader, BufWriter, Read, Write};
use std::path::Path;

use crate::dataset::Dataset;
use crate::dataset::{TARGET_NAMES, VARIANCE_NAMES};
use crate::error::CsvProblem;
use crate::layout::GEOMETRY_NAMES;
use crate::{CoreError, Layout, Result, atomic};

/// The longest line the reader accepts, in bytes.
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// What a header column holds.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Role {
    Object,
    Geometry(usize),
    Param(usize),
    Target(usize),
    Variance(usize),
}

fn role_of(name: &str) -> Option<Role> {
    if name == "object" {
        return Some(Role::Object);
    }
    if let Some(i) = GEOMETRY_NAMES.iter().position(|&g| g == name) {
        return Some(Role::Geometry(i));
    }
    if let Some(c) = TARGET_NAMES.iter().position(|&t| t == name) {
        return Some(Role::Target(c));
    }
    if let Some(c) = VARIANCE_NAMES.iter().position(|&t| t == name) {
        return Some(Role::Variance(c));
    }
    let k: usize = name.strip_prefix('a')?.parse().ok()?;
    (name == format!("a{k}") && k < crate::MAX_PARAMS).then_some(Role::Param(k))
}

struct Reader<'a> {
    origin: &'a str,
    line: usize,
}

impl Reader<'_> {
    fn err(&self, column: usize, problem: CsvProblem) -> CoreError {
        CoreError::Csv { origin: self.origin.to_owned(), line: self.line, column, problem }
    }

    /// Reads the next line into `buf` (without its line end); `false` at the
    /// end of the input.
    fn next_line<R: BufRead>(&mut self, input: &mut R, buf: &mut Vec<u8>) -> Result<bool> {
        buf.clear();
        let n = Read::take(input, MAX_LINE_BYTES as u64 + 2)
            .read_until(b'\n', buf)
            .map_err(|source| CoreError::Io { path: self.origin.into(), source })?;
        if n == 0 {
            return Ok(false);
        }
        self.line += 1;
        if buf.last() == Some(&b'\n') {
            buf.pop();
        }
        if buf.last() == Some(&b'\r') {
            buf.pop();
        }
        if buf.len() > MAX_LINE_BYTES {
            return Err(self.err(0, CsvProblem::LineTooLong { limit: MAX_LINE_BYTES }));
        }
        Ok(true)
    }
}

/// Parses the header into a role per column and the layout it implies.
fn parse_header(r: &Reader<'_>, text: &str, expected: Option<Layout>) -> Result<(Vec<Role>, Layout)> {
    let mut roles = Vec::new();
    for (i, name) in text.split(',').map(str::trim).enumerate() {
        let column = i + 1;
        let role = role_of(name).ok_or_else(|| r.err(column, CsvProblem::UnknownColumn { name: name.to_owned() }))?;
        if roles.contains(&role) {
            return Err(r.err(column, CsvProblem::DuplicateColumn { name: name.to_owned() }));
        }
        roles.push(role);
    }
    for (name, role) in GEOMETRY_NAMES
        .iter()
        .enumerate()
        .map(|(i, &g)| (g, Role::Geometry(i)))
        .chain(TARGET_NAMES.iter().enumerate().map(|(c, &t)| (t, Role::Target(c))))
    {
        if !roles.contains(&role) {
            return Err(r.err(0, CsvProblem::MissingColumn { name: name.to_owned() }));
        }
    }
    let variance: Vec<usize> = (0..3).filter(|&c| roles.contains(&Role::Variance(c))).collect();
    if !variance.is_empty() && variance.len() != 3 {
        let missing = (0..3).find(|c| !variance.contains(c)).unwrap_or(0);
        let column = roles.iter().position(|&r| r == Role::Variance(variance[0])).map_or(0, |c| c + 1);
        return Err(r.err(
            column,
            CsvProblem::PartialVariance {
                present: VARIANCE_NAMES[variance[0]].to_owned(),
                missing: VARIANCE_NAMES[missing].to_owned(),
            },
        ));
    }
    let params: Vec<(usize, usize)> = roles
        .iter()
        .enumerate()
        .filter_map(|(col, role)| match role {
            Role::Param(k) => Some((*k, col + 1)),
            _ => None,
        })
        .collect();
    let n_p = params.iter().map(|&(k, _)| k + 1).max().unwrap_or(0);
    if params.len() != n_p {
        let (present, column) = params.iter().copied().max().unwrap_or((0, 0));
        let missing = (0..n_p).find(|k| !params.iter().any(|&(p, _)| p == *k)).unwrap_or(0);
        return Err(
            r.err(column, CsvProblem::ParameterGap { present: format!("a{present}"), missing: format!("a{missing}") })
        );
    }
    if let Some(e) = expected
        && e.n_p() != n_p
    {
        return Err(r.err(0, CsvProblem::LayoutMismatch { expected: e.n_p(), found: n_p }));
    }
    Ok((roles, Layout::new(n_p)?))
}

fn role_name(role: Role) -> String {
    match role {
        Role::Object => "object".into(),
        Role::Geometry(i) => GEOMETRY_NAMES[i].into(),
        Role::Param(k) => format!("a{k}"),
        Role::Target(c) => TARGET_NAMES[c].into(),
        Role::Variance(c) => VARIANCE_NAMES[c].into(),
    }
}

impl Dataset {
    /// Reads a sample file.
    ///
    /// # Errors
    /// [`CoreError::Io`] when the file cannot be read, [`CoreError::Csv`]
    /// naming the line and column of the first problem.
    pub fn read_csv(path: impl AsRef<Path>) -> Result<Self> {
        Self::read_csv_impl(path.as_ref(), None)
    }

    /// Reads a sample file whose header must have the material parameters of
    /// `layout`.
    ///
    /// # Errors
    /// As [`Dataset::read_csv`], and [`CsvProblem::LayoutMismatch`] when the
    /// file's n_p differs.
    pub fn read_csv_with_layout(path: impl AsRef<Path>, layout: Layout) -> Result<Self> {
        Self::read_csv_impl(path.as_ref(), Some(layout))
    }

    fn read_csv_impl(path: &Path, expected: Option<Layout>) -> Result<Self> {
        let file = File::open(path).map_err(|source| CoreError::Io { path: path.into(), source })?;
        Self::from_csv_reader(BufReader::new(file), &path.display().to_string(), expected)
    }

    /// Reads samples in the sample-file format from any reader; `origin`
    /// names the input in errors.
    ///
    /// # Errors
    /// As [`Dataset::read_csv_with_layout`] (with `expected = None`, any n_p).
    pub fn from_csv_reader(mut input: impl BufRead, origin: &str, expected: Option<Layout>) -> Result<Self> {
        let mut r = Reader { origin, line: 0 };
        let mut buf = Vec::new();
        let header = loop {
            if !r.next_line(&mut input, &mut buf)? {
                return Err(r.err(0, CsvProblem::Empty));
            }
            let text = std::str::from_utf8(&buf).map_err(|_| r.err(0, CsvProblem::NotUtf8))?;
            let text = text.trim_start_matches('\u{feff}').trim();
            if !text.is_empty() {
                break text.to_owned();
            }
        };
        let (roles, layout) = parse_header(&r, &header, expected)?;
        let has_objects = roles.contains(&Role::Object);
        let mut inputs = vec![Vec::new(); layout.dim()];
        let mut targets = [Vec::new(), Vec::new(), Vec::new()];
        let mut objects = has_objects.then(Vec::new);
        let mut variance = roles.contains(&Role::Variance(0)).then(|| [Vec::new(), Vec::new(), Vec::new()]);
        while r.next_line(&mut input, &mut buf)? {
            let text = std::str::from_utf8(&buf).map_err(|_| r.err(0, CsvProblem::NotUtf8))?;
            if text.trim().is_empty() {
                continue;
            }
            let found = text.split(',').count();
            if found != roles.len() {
                return Err(r.err(found.min(roles.len()) + 1, CsvProblem::FieldCount { expected: roles.len(), found }));
            }
            for (i, (field, &role)) in text.split(',').map(str::trim).zip(&roles).enumerate() {
                let column = i + 1;
                let number = || -> Result<f32> {
                    let name = || role_name(role);
                    let x: f32 = field
                        .parse()
                        .map_err(|_| r.err(column, CsvProblem::NotANumber { name: name(), text: field.to_owned() }))?;
                    if x.is_finite() {
                        Ok(x)
                    } else {
                        Err(r.err(column, CsvProblem::NonFinite { name: name(), text: field.to_owned() }))
                    }
                };
                match role {
                    Role::Object => {
                        let id = field
                            .parse::<u32>()
                            .map_err(|_| r.err(column, CsvProblem::BadObjectId { text: field.to_owned() }))?;
                        if let Some(o) = &mut objects {
                            o.push(id);
                        }
                    }
                    Role::Geometry(k) => inputs[k].push(number()?),
                    Role::Param(k) => inputs[Layout::PARAMS + k].push(number()?),
                    Role::Target(c) => targets[c].push(number()?),
                    Role::Variance(c) => {
                        let x = number()?;
                        if x < 0.0 {
                            return Err(r.err(
                                column,
                                CsvProblem::NegativeVariance { name: role_name(role), text: field.to_owned() },
                            ));
                        }
                        if let Some(v) = &mut variance {
                            v[c].push(x);
                        }
                    }
                }
            }
        }
        let data = Dataset::from_columns(layout, inputs, targets, objects)?;
        match variance {
            Some(v) => data.with_variance(v),
            None => Ok(data),
        }
    }

    /// Writes the sample file, atomically: the data go to a temporary file
    /// in the same directory that is renamed over `path` only once complete,
    /// so a failed write never leaves a partial file behind.
    ///
    /// # Errors
    /// [`CoreError::Io`] naming the path.
    pub fn write_csv(&self, path: impl AsRef<Path>) -> Result<()> {
        atomic::write_atomically(path.as_ref(), |file| {
            let mut w = BufWriter::new(file);
            self.write_csv_to(&mut w)?;
            w.flush()
        })
    }

    /// Writes the samples in the sample-file format. Numbers are written in
    /// the shortest form that reads back to the same f32.
    ///
    /// # Errors
    /// The writer's I/O errors.
    pub fn write_csv_to(&self, mut w: impl Write) -> io::Result<()> {
        let layout = self.layout();
        let mut header: Vec<String> = Vec::new();
        if self.objects().is_some() {
            header.push("object".into());
        }
        header.extend((0..layout.dim()).filter_map(|k| layout.column_name(k)));
        header.extend(TARGET_NAMES.iter().map(|&t| t.to_owned()));
        if self.has_variance() {
            header.extend(VARIANCE_NAMES.iter().map(|&t| t.to_owned()));
        }
        writeln!(w, "{}", header.join(","))?;
        let columns = self.input_columns();
        for i in 0..self.len() {
            let mut first = true;
            let mut sep = |w: &mut dyn Write| -> io::Result<()> {
                if !std::mem::take(&mut first) {
                    w.write_all(b",")?;
                }
                Ok(())
            };
            if let Some(o) = self.objects() {
                sep(&mut w)?;
                write!(w, "{}", o[i])?;
            }
            for c in &columns {
                sep(&mut w)?;
                write!(w, "{:?}", c[i])?;
            }
            for c in 0..3 {
                sep(&mut w)?;
                write!(w, "{:?}", self.target(c).map_or(0.0, |t| t[i]))?;
            }
            for c in 0..3 {
                if let Some(v) = self.variance(c) {
                    sep(&mut w)?;
                    write!(w, "{:?}", v[i])?;
                }
            }
            w.write_all(b"\n")?;
        }
        Ok(())
    }
}
