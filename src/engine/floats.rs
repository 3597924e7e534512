//! JSON for f32 values that may not be finite: a diverged learner's gating, bias and weight
//! watch hold NaN or ∞, which JSON numbers cannot (serde_json would write `null` and fail to
//! read it back). Finite values are written as numbers, the others as the strings "NaN",
//! "inf" and "-inf"; both forms read back.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum Repr {
    Number(f32),
    Text(String),
}

fn to_repr(v: f32) -> Repr {
    if v.is_finite() {
        Repr::Number(v)
    } else if v.is_nan() {
        Repr::Text("NaN".into())
    } else if v > 0.0 {
        Repr::Text("inf".into())
    } else {
        Repr::Text("-inf".into())
    }
}

fn from_repr<E: serde::de::Error>(r: Repr) -> Result<f32, E> {
    match r {
        Repr::Number(v) => Ok(v),
        Repr::Text(t) => match t.as_str() {
            "NaN" => Ok(f32::NAN),
            "inf" => Ok(f32::INFINITY),
            "-inf" => Ok(f32::NEG_INFINITY),
            other => Err(E::custom(format!("{other:?} is not a number"))),
        },
    }
}

/// One f32.
pub mod one {
    use super::*;
    pub fn serialize<S: Serializer>(v: &f32, s: S) -> Result<S::Ok, S::Error> {
        to_repr(*v).serialize(s)
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
        from_repr(Repr::deserialize(d)?)
    }
}

/// A vector of f32.
pub mod vec {
    use super::*;
    pub fn serialize<S: Serializer>(v: &[f32], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(v.iter().map(|&x| to_repr(x)))
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f32>, D::Error> {
        Vec::<Repr>::deserialize(d)?.into_iter().map(from_repr).collect()
    }
}

/// A vector of f32 pairs.
pub mod pairs {
    use super::*;
    pub fn serialize<S: Serializer>(v: &[[f32; 2]], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(v.iter().map(|p| [to_repr(p[0]), to_repr(p[1])]))
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[f32; 2]>, D::Error> {
        Vec::<[Repr; 2]>::deserialize(d)?.into_iter().map(|[a, b]| Ok([from_repr(a)?, from_repr(b)?])).collect()
    }
}

#[cfg(test)]
mod tests {
    #[derive(serde::Serialize, serde::Deserialize, PartialEq, Debug)]
    struct T {
        #[serde(with = "super::one")]
        a: f32,
        #[serde(with = "super::vec")]
        b: Vec<f32>,
        #[serde(with = "super::pairs")]
        c: Vec<[f32; 2]>,
    }

    #[test]
    fn non_finite_values_round_trip_and_finite_ones_stay_numbers() {
        let t = T { a: f32::INFINITY, b: vec![1.5, f32::NAN, f32::NEG_INFINITY], c: vec![[0.25, f32::INFINITY]] };
        let text = serde_json::to_string(&t).unwrap();
        assert_eq!(text, r#"{"a":"inf","b":[1.5,"NaN","-inf"],"c":[[0.25,"inf"]]}"#);
        let back: T = serde_json::from_str(&text).unwrap();
        assert!(back.a == f32::INFINITY && back.b[1].is_nan() && back.b[2] == f32::NEG_INFINITY && back.c[0][1] == f32::INFINITY);
        assert_eq!(serde_json::to_string(&back).unwrap(), text);
        assert!(serde_json::from_str::<T>(r#"{"a":"x","b":[],"c":[]}"#).is_err());
    }
}
