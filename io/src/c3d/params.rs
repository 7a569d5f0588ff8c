//! The C3D parameter section: groups of typed, dimensioned parameters.

use super::Ctx;
use super::codec::trim_str;
use super::codec::{BLOCK, Processor};
use crate::Result;
use std::collections::BTreeMap;

/// The decoded values of one parameter.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// Type −1: character data; `dims[0]` is the string length, the other dimensions count
    /// strings. Trailing spaces and NULs are trimmed.
    Chars(Vec<String>),
    /// Type 1: bytes (kept unsigned; interpret as needed).
    Bytes(Vec<u8>),
    /// Type 2: 16-bit integers (kept signed; reinterpret as `u16` where the spec says so).
    Ints(Vec<i16>),
    /// Type 4: 32-bit floats.
    Floats(Vec<f32>),
}

/// One parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// Dimensions as stored (empty = scalar).
    pub dims: Vec<u8>,
    /// Values.
    pub value: Value,
}

impl Param {
    /// The values as `f64`, when the parameter is numeric.
    pub fn numbers(&self) -> Option<Vec<f64>> {
        match &self.value {
            Value::Chars(_) => None,
            Value::Bytes(v) => Some(v.iter().map(|&b| f64::from(b)).collect()),
            Value::Ints(v) => Some(v.iter().map(|&b| f64::from(b)).collect()),
            Value::Floats(v) => Some(v.iter().map(|&b| f64::from(b)).collect()),
        }
    }

    /// The first value as `f64`, when numeric and non-empty.
    pub fn first_number(&self) -> Option<f64> {
        match &self.value {
            Value::Chars(_) => None,
            Value::Bytes(v) => v.first().map(|&b| f64::from(b)),
            Value::Ints(v) => v.first().map(|&b| f64::from(b)),
            Value::Floats(v) => v.first().map(|&b| f64::from(b)),
        }
    }

    /// The strings, when the parameter is character data.
    pub fn strings(&self) -> Option<&[String]> {
        match &self.value {
            Value::Chars(v) => Some(v),
            _ => None,
        }
    }

    /// Short type name for error messages.
    pub fn type_name(&self) -> &'static str {
        match &self.value {
            Value::Chars(_) => "char",
            Value::Bytes(_) => "byte",
            Value::Ints(_) => "int16",
            Value::Floats(_) => "float32",
        }
    }
}

/// All parameters of a file, by upper-case group and parameter name.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Parameters {
    /// `groups[GROUP][PARAM]`.
    pub groups: BTreeMap<String, BTreeMap<String, Param>>,
    /// Processor type from byte 4 of the section.
    pub processor: Option<Processor>,
}

impl Parameters {
    /// Looks a parameter up (names are upper-case).
    pub fn get(&self, group: &str, name: &str) -> Option<&Param> {
        self.groups.get(group)?.get(name)
    }

    /// Strings of a parameter, empty when absent or not character data.
    pub fn strings(&self, group: &str, name: &str) -> &[String] {
        self.get(group, name)
            .and_then(Param::strings)
            .unwrap_or(&[])
    }

    /// The strings of `NAME`, `NAME2`, `NAME3`, … concatenated (POINT:LABELS style).
    pub fn strings_continued(&self, group: &str, name: &str) -> Vec<String> {
        let mut out = self.strings(group, name).to_vec();
        for k in 2.. {
            match self
                .get(group, &format!("{name}{k}"))
                .and_then(Param::strings)
            {
                Some(s) => out.extend_from_slice(s),
                None => break,
            }
        }
        out
    }

    /// The first number of a parameter.
    pub fn number(&self, group: &str, name: &str) -> Option<f64> {
        self.get(group, name)?.first_number()
    }
}

/// Parses the parameter section starting at the 1-based `block`. Returns the parameters and
/// the processor byte's meaning. Warnings go to `warnings`.
pub(crate) fn parse(
    ctx: &Ctx,
    bytes: &[u8],
    block: u8,
    warnings: &mut Vec<String>,
) -> Result<(Parameters, Processor)> {
    let start = (usize::from(block) - 1) * BLOCK;
    if start + 4 > bytes.len() {
        return Err(ctx.malformed(
            "file length",
            format!("{} bytes", bytes.len()),
            format!(
                "truncated C3D: the parameter section (block {block}, header byte 1) starts at \
                 byte offset {start}, but the file ends at byte offset {}",
                bytes.len()
            ),
        ));
    }
    let proc_byte = bytes[start + 3];
    let proc_ = Processor::from_byte(proc_byte).ok_or_else(|| {
        ctx.malformed(
            "parameter section byte 4 (processor type)",
            proc_byte.to_string(),
            "expected 84 (Intel), 85 (DEC) or 86 (SGI/MIPS)",
        )
    })?;
    let mut group_names: BTreeMap<u8, String> = BTreeMap::new();
    let mut pending: Vec<(u8, String, Param)> = Vec::new();
    let mut pos = start + 4;
    loop {
        // Name length (sign = locked) and id (negative = group).
        if pos + 2 > bytes.len() {
            warnings
                .push("parameter section runs to the end of the file without a terminator".into());
            break;
        }
        let name_len = usize::from((bytes[pos] as i8).unsigned_abs());
        let id = bytes[pos + 1] as i8;
        if name_len == 0 || id == 0 {
            break;
        }
        let name_at = pos + 2;
        let off_at = name_at + name_len;
        if off_at + 2 > bytes.len() {
            warnings.push("parameter section truncated by the end of the file".into());
            break;
        }
        let name = trim_str(&bytes[name_at..off_at]).to_ascii_uppercase();
        let offset = proc_.i16([bytes[off_at], bytes[off_at + 1]]);
        let body = off_at + 2;
        // The next entry starts `offset` bytes after the offset field itself.
        let next = if offset > 0 {
            Some(off_at + offset as usize)
        } else {
            None
        };
        let end = next.unwrap_or(bytes.len()).min(bytes.len());
        if id < 0 {
            group_names.insert(id.unsigned_abs(), name);
        } else {
            match parse_param(proc_, bytes, body, end) {
                Some(p) => pending.push((id as u8, name, p)),
                None => warnings.push(format!(
                    "parameter {} (group {id}, at byte {name_at}) is truncated; ignored",
                    crate::error::shown_bytes(&bytes[name_at..off_at])
                )),
            }
        }
        match next {
            Some(n) if n > pos && n < bytes.len() => pos = n,
            _ => break,
        }
    }
    let mut params = Parameters {
        processor: Some(proc_),
        ..Default::default()
    };
    for name in group_names.values() {
        params.groups.entry(name.clone()).or_default();
    }
    for (gid, name, p) in pending {
        let group = match group_names.get(&gid) {
            Some(g) => g.clone(),
            None => {
                warnings.push(format!("parameter {name} belongs to undefined group {gid}"));
                format!("GROUP{gid}")
            }
        };
        params.groups.entry(group).or_default().insert(name, p);
    }
    Ok((params, proc_))
}

/// Decodes one parameter body at `at`, not reading past `end`. `None` when truncated.
fn parse_param(proc_: Processor, bytes: &[u8], at: usize, end: usize) -> Option<Param> {
    let b = bytes.get(at..end)?;
    let ty = *b.first()? as i8;
    let n_dims = usize::from(*b.get(1)?);
    let dims = b.get(2..2 + n_dims)?.to_vec();
    let data = &b[2 + n_dims..];
    let elem = match ty {
        -1 | 1 => 1,
        2 => 2,
        4 => 4,
        _ => return None,
    };
    // Element count: product of dims (at most 255^255 in theory: saturate, then bound by data).
    let count = dims
        .iter()
        .try_fold(1usize, |acc, &d| acc.checked_mul(usize::from(d)))?;
    let n_bytes = count.checked_mul(elem)?;
    let raw = data.get(..n_bytes)?;
    let value = match ty {
        -1 => {
            if dims.is_empty() {
                Value::Chars(vec![trim_str(raw)])
            } else {
                let len = usize::from(dims[0]);
                if len == 0 {
                    Value::Chars(Vec::new())
                } else {
                    Value::Chars(raw.chunks_exact(len).map(trim_str).collect())
                }
            }
        }
        1 => Value::Bytes(raw.to_vec()),
        2 => Value::Ints(
            raw.chunks_exact(2)
                .map(|c| proc_.i16([c[0], c[1]]))
                .collect(),
        ),
        _ => Value::Floats(
            raw.chunks_exact(4)
                .map(|c| proc_.f32([c[0], c[1], c[2], c[3]]))
                .collect(),
        ),
    };
    Some(Param { dims, value })
}
