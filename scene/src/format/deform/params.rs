//! Numbers of deformations and control functions: a constant or the name of a time function
//! (thesis 2.4.3), and the names those strings resolve through.

use std::collections::HashMap;
use std::fmt;

use imsynth_kernel::deform::anim::Param;
use serde::de::{self, Deserializer, Visitor};
use serde::Deserialize;

use super::super::check::{invalid, Invalid};
use super::super::locate::FieldPath;

/// A number: a constant, or the name of a time function.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamEntry {
    /// A constant.
    Value(f64),
    /// A `[[functions]]` name.
    Function(String),
}

pub(super) struct ParamVisitor;

impl<'de> Visitor<'de> for ParamVisitor {
    type Value = ParamEntry;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a number or the name of a time function")
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<ParamEntry, E> {
        Ok(ParamEntry::Value(v))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<ParamEntry, E> {
        Ok(ParamEntry::Value(v as f64))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<ParamEntry, E> {
        Ok(ParamEntry::Value(v as f64))
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<ParamEntry, E> {
        Ok(ParamEntry::Function(v.to_string()))
    }
}

impl<'de> Deserialize<'de> for ParamEntry {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(ParamVisitor)
    }
}

/// The names of the time functions, for resolving string parameters.
pub struct Names(pub(super) HashMap<String, usize>);

impl Names {
    /// The name of time function `index`.
    pub(super) fn name_of(&self, index: usize) -> String {
        self.0
            .iter()
            .find(|(_, &i)| i == index)
            .map_or_else(|| format!("#{index}"), |(n, _)| n.clone())
    }

    pub(super) fn param(&self, field: &FieldPath, p: &ParamEntry) -> Result<Param, Invalid> {
        match p {
            ParamEntry::Value(v) if v.is_finite() => Ok(Param::Value(*v)),
            ParamEntry::Value(v) => invalid(field, format!("must be finite, got {v}")),
            ParamEntry::Function(name) => match self.0.get(name) {
                Some(&i) => Ok(Param::Function(i)),
                None => invalid(field, self.unknown(name)),
            },
        }
    }

    pub(super) fn unknown(&self, name: &str) -> String {
        let mut known: Vec<&str> = self.0.keys().map(String::as_str).collect();
        known.sort_unstable();
        if known.is_empty() {
            format!("no time function is named '{name}' (there are no [[functions]])")
        } else {
            format!(
                "no time function is named '{name}' (known: {})",
                known.join(", ")
            )
        }
    }

    pub(super) fn params<const N: usize>(
        &self,
        field: &FieldPath,
        ps: &[ParamEntry; N],
    ) -> Result<[Param; N], Invalid> {
        let mut out = [Param::Value(0.0); N];
        for (i, (o, p)) in out.iter_mut().zip(ps).enumerate() {
            *o = self.param(&field.index(i), p)?;
        }
        Ok(out)
    }
}
