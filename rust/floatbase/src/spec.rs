//! The keyword specs' common parts. Each spec (the env's [`EnvKwargs`](crate::envs::EnvKwargs), the
//! simulator's [`SimKwargs`](crate::sim::SimKwargs), the controller's
//! [`BalanceGainsKwargs`](crate::tasks::BalanceGainsKwargs), the task's
//! [`BalanceTaskKwargs`](crate::tasks::BalanceTaskKwargs)) is a flat serde struct whose fields are the
//! keyword names, each an `Option` (`None`: the default), and the core type's `from_kwargs` applies the
//! defaults and checks every bound with an error that names the keyword. A binding converts a dict of
//! keyword arguments to that struct (serde) and back, and checks nothing itself.
//!
//! The `de` helpers read one kind of value (a real number, an integer, a bool, a range, names, a fixed-size
//! vector) from a self-describing format and reject any other with the message's tail (`"must be a
//! number, got str"`); [`SpecError::at`] puts the keyword in front.

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use std::fmt;

/// A bad value of a keyword: `message` names it.
#[derive(Clone, Debug, PartialEq)]
pub struct SpecError {
    pub keyword: String,
    pub message: String,
}

impl SpecError {
    pub fn new(keyword: &str, message: impl Into<String>) -> SpecError {
        SpecError { keyword: keyword.to_string(), message: message.into() }
    }

    /// A deserialization error `message` about the value at `path` (`"friction"`, `"push_impulse[0]"`): the
    /// `de` helpers' tails (`"must be ..."`, `"contains ..."`) follow the path, other messages after a colon.
    pub fn at(path: &str, message: &str) -> SpecError {
        let keyword = path.split(['[', '.']).next().unwrap_or(path);
        let message = if message.starts_with("must ") || message.starts_with("contains ") {
            format!("{path} {message}")
        } else {
            format!("{path}: {message}")
        };
        SpecError::new(keyword, message)
    }
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for SpecError {}

impl From<SpecError> for String {
    fn from(e: SpecError) -> String {
        e.message
    }
}

/// A number as messages show it: up to 9 decimals, no trailing zeros (`0.001`, `2`, `NaN`, `inf`).
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    let s = format!("{x:.9}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// The keyword names of a spec: the field names its derived `Deserialize` asks for.
pub fn field_names<'de, T: serde::Deserialize<'de>>() -> &'static [&'static str] {
    struct Fields<'a>(&'a mut &'static [&'static str]);
    impl<'de> Deserializer<'de> for Fields<'_> {
        type Error = de::value::Error;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
            Err(de::Error::custom("not a struct"))
        }
        fn deserialize_struct<V: Visitor<'de>>(self, _: &'static str, fields: &'static [&'static str], _: V) -> Result<V::Value, Self::Error> {
            *self.0 = fields;
            Err(de::Error::custom("fields read"))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf option unit
            unit_struct newtype_struct seq tuple tuple_struct map enum identifier ignored_any
        }
    }
    let mut fields: &'static [&'static str] = &[];
    let _ = T::deserialize(Fields(&mut fields));
    fields
}

// ---------------------------------------------------------------------------------------------------------
// Checks (each error names the keyword)
// ---------------------------------------------------------------------------------------------------------

pub(crate) fn finite(name: &str, x: f64) -> Result<f64, SpecError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(SpecError::new(name, format!("{name} must be finite, got {}", num(x))))
    }
}

pub(crate) fn at_least(name: &str, x: f64, min: f64) -> Result<f64, SpecError> {
    if finite(name, x)? < min {
        return Err(SpecError::new(name, format!("{name} must be >= {}, got {}", num(min), num(x))));
    }
    Ok(x)
}

pub(crate) fn positive(name: &str, x: f64) -> Result<f64, SpecError> {
    if finite(name, x)? <= 0.0 {
        return Err(SpecError::new(name, format!("{name} must be > 0, got {}", num(x))));
    }
    Ok(x)
}

pub(crate) fn at_most(name: &str, x: f64, max: f64, unit: &str) -> Result<f64, SpecError> {
    if x > max {
        return Err(SpecError::new(name, format!("{name} must be at most {}{unit}, got {}", num(max), num(x))));
    }
    Ok(x)
}

pub(crate) fn integer(name: &str, n: i64, lo: i64, hi: i64) -> Result<i64, SpecError> {
    if n < lo || n > hi {
        return Err(SpecError::new(name, format!("{name} must be an integer in [{lo}, {hi}], got {n}")));
    }
    Ok(n)
}

/// A range `(low, high)` with `min <= low <= high <= max`.
pub(crate) fn range(name: &str, (lo, hi): (f64, f64), min: f64, max: f64) -> Result<(f64, f64), SpecError> {
    finite(&format!("{name}[0]"), lo).and(finite(&format!("{name}[1]"), hi)).map_err(|e| SpecError::new(name, e.message))?;
    if !(lo >= min && hi <= max && lo <= hi) {
        return Err(SpecError::new(
            name,
            format!("{name} must be a range (low, high) with {} <= low <= high <= {}, got ({}, {})", num(min), num(max), num(lo), num(hi)),
        ));
    }
    Ok((lo, hi))
}

/// The index of `value` among `options` (case-sensitive).
pub(crate) fn choice(name: &str, value: &str, options: &[&str]) -> Result<usize, SpecError> {
    options.iter().position(|o| *o == value).ok_or_else(|| {
        let list = options.iter().map(|o| format!("'{o}'")).collect::<Vec<_>>().join(", ");
        SpecError::new(name, format!("{name} must be one of {list}, got '{value}'"))
    })
}

/// Every entry finite.
pub(crate) fn finite_all(name: &str, xs: &[f64]) -> Result<(), SpecError> {
    if xs.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(SpecError::new(name, format!("{name} contains NaN or inf")))
    }
}

// ---------------------------------------------------------------------------------------------------------
// Reading values (`#[serde(deserialize_with = ...)]` on the specs' `Option` fields)
// ---------------------------------------------------------------------------------------------------------

/// Readers of one kind of value each, for `#[serde(default, deserialize_with = "...")]` on an `Option`
/// field (absent or `None`: `None`). A value of another kind is an error whose message is the tail
/// `"must be <kind>, got <what it is>"` (Python's type names).
pub mod de_helpers {
    use super::*;

    #[derive(Clone, Copy, PartialEq)]
    enum Want {
        Number,
        Integer,
        Bool,
        Text,
    }

    enum Leaf {
        Real(f64),
        Int(i128),
        Bool(bool),
        Text(String),
    }

    struct LeafVisitor(Want);

    impl LeafVisitor {
        fn bad<E: de::Error>(&self, got: &str) -> E {
            let want = match self.0 {
                Want::Number => "a number",
                Want::Integer => "an integer",
                Want::Bool => "True or False",
                Want::Text => "a string",
            };
            E::custom(format!("must be {want}, got {got}"))
        }
        fn int<E: de::Error>(self, v: i128) -> Result<Leaf, E> {
            match self.0 {
                Want::Number => Ok(Leaf::Real(v as f64)),
                Want::Integer => Ok(Leaf::Int(v)),
                _ => Err(self.bad("int")),
            }
        }
    }

    impl<'de> Visitor<'de> for LeafVisitor {
        type Value = Leaf;
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("a value")
        }
        fn visit_bool<E: de::Error>(self, v: bool) -> Result<Leaf, E> {
            if self.0 == Want::Bool {
                Ok(Leaf::Bool(v))
            } else {
                Err(self.bad("a bool"))
            }
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<Leaf, E> {
            self.int(v as i128)
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<Leaf, E> {
            self.int(v as i128)
        }
        fn visit_i128<E: de::Error>(self, v: i128) -> Result<Leaf, E> {
            self.int(v)
        }
        fn visit_u128<E: de::Error>(self, v: u128) -> Result<Leaf, E> {
            match i128::try_from(v) {
                Ok(v) => self.int(v),
                Err(_) if self.0 == Want::Number => Ok(Leaf::Real(v as f64)),
                Err(_) => Err(E::custom(format!("must be an integer in [0, 2**64), got {v}"))),
            }
        }
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<Leaf, E> {
            if self.0 == Want::Number {
                Ok(Leaf::Real(v))
            } else {
                Err(self.bad("float"))
            }
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<Leaf, E> {
            if self.0 == Want::Text {
                Ok(Leaf::Text(v.to_string()))
            } else {
                Err(self.bad("str"))
            }
        }
        fn visit_seq<A: SeqAccess<'de>>(self, _: A) -> Result<Leaf, A::Error> {
            Err(self.bad("a sequence"))
        }
        fn visit_map<A: de::MapAccess<'de>>(self, _: A) -> Result<Leaf, A::Error> {
            Err(self.bad("dict"))
        }
        fn visit_unit<E: de::Error>(self) -> Result<Leaf, E> {
            Err(self.bad("None"))
        }
        fn visit_none<E: de::Error>(self) -> Result<Leaf, E> {
            Err(self.bad("None"))
        }
    }

    fn leaf<'de, D: Deserializer<'de>>(d: D, want: Want) -> Result<Leaf, D::Error> {
        d.deserialize_any(LeafVisitor(want))
    }

    /// One newtype per kind of leaf (a real number: int or float, not bool, finiteness being the spec's
    /// check; a text; an integer; a bool), read through `leaf`, so each can be an `Option`'s or a
    /// sequence's element.
    macro_rules! leaf_newtype {
        ($name:ident($t:ty), $want:ident, $variant:ident) => {
            struct $name($t);
            impl<'de> serde::Deserialize<'de> for $name {
                fn deserialize<D: Deserializer<'de>>(d: D) -> Result<$name, D::Error> {
                    match leaf(d, Want::$want)? {
                        Leaf::$variant(x) => Ok($name(x)),
                        _ => unreachable!(),
                    }
                }
            }
        };
    }
    leaf_newtype!(Real(f64), Number, Real);
    leaf_newtype!(Text(String), Text, Text);
    leaf_newtype!(Int(i128), Integer, Int);
    leaf_newtype!(Flag(bool), Bool, Bool);

    /// Numbers from a sequence (each a `Real`), or what `one` makes of a single number.
    struct Reals<const N: usize> {
        what: &'static str,
        one: fn(f64) -> Option<[f64; N]>,
    }

    impl<'de, const N: usize> Visitor<'de> for Reals<N> {
        type Value = [f64; N];
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str(self.what)
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[f64; N], A::Error> {
            let mut out = [0.0; N];
            let mut n = 0;
            while let Some(Real(x)) = seq.next_element()? {
                if n < N {
                    out[n] = x;
                }
                n += 1;
            }
            if n != N {
                return Err(de::Error::custom(if self.what.starts_with("a range") {
                    format!("must be a range (low, high) of two numbers, got {n} entries")
                } else {
                    format!("must have shape ({N},), got ({n},)")
                }));
            }
            Ok(out)
        }
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<[f64; N], E> {
            (self.one)(v).ok_or_else(|| self.scalar())
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<[f64; N], E> {
            self.visit_f64(v as f64)
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<[f64; N], E> {
            self.visit_f64(v as f64)
        }
        fn visit_bool<E: de::Error>(self, _: bool) -> Result<[f64; N], E> {
            Err(E::custom(format!("must be {}, got a bool", self.what)))
        }
        fn visit_str<E: de::Error>(self, _: &str) -> Result<[f64; N], E> {
            Err(E::custom(format!("must be {}, got a str", self.what)))
        }
        fn visit_map<A: de::MapAccess<'de>>(self, _: A) -> Result<[f64; N], A::Error> {
            Err(de::Error::custom(format!("must be {}, got dict", self.what)))
        }
    }

    impl<const N: usize> Reals<N> {
        fn scalar<E: de::Error>(&self) -> E {
            E::custom(format!("must have shape ({N},), got ()"))
        }
    }

    struct Range((f64, f64));
    impl<'de> serde::Deserialize<'de> for Range {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Range, D::Error> {
            let [a, b] = d.deserialize_any(Reals::<2> { what: "a range (low, high)", one: |x| Some([x, x]) })?;
            Ok(Range((a, b)))
        }
    }

    struct Vector<const N: usize>([f64; N]);
    impl<'de, const N: usize> serde::Deserialize<'de> for Vector<N> {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Vector<N>, D::Error> {
            Ok(Vector(d.deserialize_any(Reals::<N> { what: "a sequence of numbers", one: |_| None })?))
        }
    }

    /// One name (a str) or a sequence of names.
    struct Names(Vec<String>);
    impl<'de> serde::Deserialize<'de> for Names {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Names, D::Error> {
            struct V;
            impl<'de> Visitor<'de> for V {
                type Value = Vec<String>;
                fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                    f.write_str("a name or a list of names")
                }
                fn visit_str<E: de::Error>(self, v: &str) -> Result<Vec<String>, E> {
                    Ok(vec![v.to_string()])
                }
                fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<String>, A::Error> {
                    let mut out = Vec::new();
                    while let Some(Text(s)) = seq.next_element()? {
                        out.push(s);
                    }
                    Ok(out)
                }
                fn visit_bool<E: de::Error>(self, _: bool) -> Result<Vec<String>, E> {
                    Err(E::custom("must be a name or a list of names, got a bool"))
                }
                fn visit_i64<E: de::Error>(self, _: i64) -> Result<Vec<String>, E> {
                    Err(E::custom("must be a name or a list of names, got int"))
                }
                fn visit_u64<E: de::Error>(self, _: u64) -> Result<Vec<String>, E> {
                    Err(E::custom("must be a name or a list of names, got int"))
                }
                fn visit_f64<E: de::Error>(self, _: f64) -> Result<Vec<String>, E> {
                    Err(E::custom("must be a name or a list of names, got float"))
                }
                fn visit_map<A: de::MapAccess<'de>>(self, _: A) -> Result<Vec<String>, A::Error> {
                    Err(de::Error::custom("must be a name or a list of names, got dict"))
                }
            }
            Ok(Names(d.deserialize_any(V)?))
        }
    }

    use serde::Deserialize as _;

    /// A real number (int or float, not bool); whether it is finite is the spec's check.
    pub fn real<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        Ok(Option::<Real>::deserialize(d)?.map(|x| x.0))
    }
    /// An integer (not a bool, not a float) that fits `T`.
    pub fn int<'de, D: Deserializer<'de>, T: TryFrom<i128>>(d: D) -> Result<Option<T>, D::Error> {
        match Option::<Int>::deserialize(d)? {
            None => Ok(None),
            Some(Int(n)) => T::try_from(n).map(Some).map_err(|_| de::Error::custom(format!("must be an integer in range, got {n}"))),
        }
    }
    /// An integer in [0, 2**64).
    pub fn seed<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u64>, D::Error> {
        match Option::<Int>::deserialize(d)? {
            None => Ok(None),
            Some(Int(n)) => u64::try_from(n).map(Some).map_err(|_| de::Error::custom(format!("must be an integer in [0, 2**64), got {n}"))),
        }
    }
    pub fn boolean<'de, D: Deserializer<'de>>(d: D) -> Result<Option<bool>, D::Error> {
        Ok(Option::<Flag>::deserialize(d)?.map(|x| x.0))
    }
    pub fn text<'de, D: Deserializer<'de>>(d: D) -> Result<Option<String>, D::Error> {
        Ok(Option::<Text>::deserialize(d)?.map(|x| x.0))
    }
    /// A range `(low, high)`, or one number `x` for `(x, x)`.
    pub fn range<'de, D: Deserializer<'de>>(d: D) -> Result<Option<(f64, f64)>, D::Error> {
        Ok(Option::<Range>::deserialize(d)?.map(|x| x.0))
    }
    /// Exactly `N` numbers.
    pub fn vector<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<Option<[f64; N]>, D::Error> {
        Ok(Option::<Vector<N>>::deserialize(d)?.map(|x| x.0))
    }
    /// One name or a list of names.
    pub fn names<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<String>>, D::Error> {
        Ok(Option::<Names>::deserialize(d)?.map(|x| x.0))
    }
}

/// Names written as a tuple (as `Vec<String>` would be a list), for `serialize_with`.
pub(crate) fn names_tuple<S: serde::Serializer>(v: &Option<Vec<String>>, s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeTuple;
    match v {
        None => s.serialize_none(),
        Some(v) => {
            let mut t = s.serialize_tuple(v.len())?;
            for x in v {
                t.serialize_element(x)?;
            }
            t.end()
        }
    }
}
