//! Fixed-length arrays of the scene format (`eye = [0, 0, 5]`, `divisions = [2, 2, 2]`):
//! exactly their length, neither fewer nor more elements (serde's `[T; N]` reads the first
//! `N` of a longer TOML array and drops the rest silently). Used as
//! `#[serde(deserialize_with = "fixed::array")]` and its `option`, `vec` and `option_vec`
//! forms; the error, "expected 3 numbers, found 4", is placed at the array by `toml`.

use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, Deserializer, IgnoredAny, SeqAccess, Visitor};
use serde::Deserialize;

use super::deform::ParamEntry;

/// What an array's elements are called in the length error.
pub trait Element {
    /// The plural noun: "numbers", "integers", "points".
    const PLURAL: &'static str;
}

impl Element for f64 {
    const PLURAL: &'static str = "numbers";
}

impl Element for usize {
    const PLURAL: &'static str = "integers";
}

impl Element for ParamEntry {
    const PLURAL: &'static str = "numbers or time-function names";
}

impl<T: Element, const N: usize> Element for Exact<T, N> {
    const PLURAL: &'static str = "arrays";
}

/// `[T; N]` read from an array of exactly `N` elements.
pub struct Exact<T, const N: usize>(pub [T; N]);

struct ExactVisitor<T, const N: usize>(PhantomData<T>);

impl<'de, T: Deserialize<'de> + Element, const N: usize> Visitor<'de> for ExactVisitor<T, N> {
    type Value = Exact<T, N>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "an array of {N} {}", T::PLURAL)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut items = Vec::with_capacity(N);
        while items.len() < N {
            match seq.next_element::<T>()? {
                Some(x) => items.push(x),
                None => break,
            }
        }
        let mut found = items.len();
        while seq.next_element::<IgnoredAny>()?.is_some() {
            found += 1;
        }
        <[T; N]>::try_from(items)
            .ok()
            .filter(|_| found == N)
            .map(Exact)
            .ok_or_else(|| de::Error::custom(format!("expected {N} {}, found {found}", T::PLURAL)))
    }
}

impl<'de, T: Deserialize<'de> + Element, const N: usize> Deserialize<'de> for Exact<T, N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_tuple(N, ExactVisitor(PhantomData))
    }
}

/// `[T; N]`, exactly `N` elements.
///
/// # Errors
/// Another length, or an element that is not a `T`.
pub fn array<'de, D, T, const N: usize>(d: D) -> Result<[T; N], D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de> + Element,
{
    Exact::<T, N>::deserialize(d).map(|e| e.0)
}

/// `Option<[T; N]>` (use with `#[serde(default)]`).
///
/// # Errors
/// As [`array`].
pub fn option<'de, D, T, const N: usize>(d: D) -> Result<Option<[T; N]>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de> + Element,
{
    array(d).map(Some)
}

/// `Option<Vec<[T; N]>>` (use with `#[serde(default)]`).
///
/// # Errors
/// As [`array`], for any element.
pub fn option_vec<'de, D, T, const N: usize>(d: D) -> Result<Option<Vec<[T; N]>>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de> + Element,
{
    Vec::<Exact<T, N>>::deserialize(d).map(|v| Some(v.into_iter().map(|e| e.0).collect()))
}

/// `Option<[[T; N]; M]>` (use with `#[serde(default)]`).
///
/// # Errors
/// As [`array`], for the outer array and every inner one.
pub fn option_nested<'de, D, T, const N: usize, const M: usize>(
    d: D,
) -> Result<Option<[[T; N]; M]>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de> + Element,
{
    Exact::<Exact<T, N>, M>::deserialize(d).map(|e| Some(e.0.map(|inner| inner.0)))
}
