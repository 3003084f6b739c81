//! JSON input files (`ehvs hinf --ss/--batch`), read by the rules of the
//! TOML and CSV files: a leading UTF-8 byte-order mark is skipped, and a key
//! repeated in one object is refused (serde_json alone keeps the last).

use std::collections::HashSet;
use std::fmt;

use serde::de::{self, DeserializeOwned, Deserializer, MapAccess, SeqAccess, Visitor};

/// Parses `text` as a `T`.
///
/// # Errors
/// serde_json's error (with line and column), or `duplicate key `k``.
pub fn parse<T: DeserializeOwned>(text: &str) -> serde_json::Result<T> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    serde_json::from_str::<NoDuplicates>(text)?;
    serde_json::from_str(text)
}

/// Any JSON value whose objects have no repeated key.
struct NoDuplicates;

impl<'de> de::Deserialize<'de> for NoDuplicates {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(NoDuplicates)
    }
}

impl<'de> Visitor<'de> for NoDuplicates {
    type Value = NoDuplicates;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E>(self, _: bool) -> Result<Self, E> {
        Ok(self)
    }
    fn visit_i64<E>(self, _: i64) -> Result<Self, E> {
        Ok(self)
    }
    fn visit_u64<E>(self, _: u64) -> Result<Self, E> {
        Ok(self)
    }
    fn visit_f64<E>(self, _: f64) -> Result<Self, E> {
        Ok(self)
    }
    fn visit_str<E>(self, _: &str) -> Result<Self, E> {
        Ok(self)
    }
    fn visit_unit<E>(self) -> Result<Self, E> {
        Ok(self)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self, A::Error> {
        while seq.next_element::<NoDuplicates>()?.is_some() {}
        Ok(self)
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self, A::Error> {
        let mut seen = HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            if !seen.insert(key.clone()) {
                return Err(de::Error::custom(format_args!("duplicate key `{key}`")));
            }
            map.next_value::<NoDuplicates>()?;
        }
        Ok(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bom_is_skipped_and_a_repeated_key_refused() {
        let v: serde_json::Value = parse("\u{feff}{\"num\": [1], \"den\": [1, 1]}").unwrap();
        assert_eq!(v["den"], serde_json::json!([1, 1]));
        let e = parse::<serde_json::Value>("{\"num\": [1],\n \"num\": [2], \"den\": [1]}")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("duplicate key `num` at line 2"), "{e}");
        let nested = parse::<serde_json::Value>("[{\"a\": {\"b\": 1, \"b\": 2}}]").unwrap_err();
        assert!(nested.to_string().contains("duplicate key `b`"), "{nested}");
    }
}
