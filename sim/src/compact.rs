//! Compact JSON: a serde adapter that writes every `f64` with `f32` precision (the shortest
//! decimal that rounds to the same `f32`, 6-9 significant digits) instead of up to 17 digits.
//!
//! The recorded signals are physical quantities measured to far less than 1e-7 relative
//! precision; the last eight digits of a double are noise that neither the plots nor a reader
//! need, and they are what makes simulation JSON incompressible. Writing `f32` digits halves
//! the JSON and the compression work and shrinks the MCAP about threefold. Values outside the
//! `f32` range (|x| > 3.4e38) and non-finite values are written as before. The JSON type
//! (`number`) and the schema are unchanged. [`crate::recording::Precision::Full`] turns it off.

use std::borrow::Cow;

use pathsnap_recorder::schemars::{JsonSchema, Schema, SchemaGenerator};
use serde::ser::{
    Serialize, SerializeMap, SerializeSeq, SerializeStruct, SerializeStructVariant, SerializeTuple,
    SerializeTupleStruct, SerializeTupleVariant, Serializer,
};

/// Serialises `T` with `f64`s rounded to `f32`.
pub struct Compact<'a, T: ?Sized>(pub &'a T);

/// A message for a recorder channel: `T`'s JSON Schema, written compact or in full.
pub struct Wire<T> {
    /// The message.
    pub msg: T,
    /// Write the numbers as `f32` digits (`true`) or with all their digits.
    pub compact: bool,
}

impl<T: Serialize> Serialize for Wire<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if self.compact {
            self.msg.serialize(Rounding(s))
        } else {
            self.msg.serialize(s)
        }
    }
}

impl<T: JsonSchema> JsonSchema for Wire<T> {
    fn inline_schema() -> bool {
        T::inline_schema()
    }
    fn schema_name() -> Cow<'static, str> {
        T::schema_name()
    }
    fn schema_id() -> Cow<'static, str> {
        T::schema_id()
    }
    fn json_schema(generator: &mut SchemaGenerator) -> Schema {
        T::json_schema(generator)
    }
}

impl<T: Serialize + ?Sized> Serialize for Compact<'_, T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(Rounding(s))
    }
}

/// The adapter: forwards everything, rounding `f64`s.
pub struct Rounding<S>(S);

macro_rules! forward {
    ($($name:ident($ty:ty)),* $(,)?) => {
        $(fn $name(self, v: $ty) -> Result<Self::Ok, Self::Error> { self.0.$name(v) })*
    };
}

impl<S: Serializer> Serializer for Rounding<S> {
    type Ok = S::Ok;
    type Error = S::Error;
    type SerializeSeq = Rounding<S::SerializeSeq>;
    type SerializeTuple = Rounding<S::SerializeTuple>;
    type SerializeTupleStruct = Rounding<S::SerializeTupleStruct>;
    type SerializeTupleVariant = Rounding<S::SerializeTupleVariant>;
    type SerializeMap = Rounding<S::SerializeMap>;
    type SerializeStruct = Rounding<S::SerializeStruct>;
    type SerializeStructVariant = Rounding<S::SerializeStructVariant>;

    forward!(
        serialize_bool(bool),
        serialize_i8(i8),
        serialize_i16(i16),
        serialize_i32(i32),
        serialize_i64(i64),
        serialize_u8(u8),
        serialize_u16(u16),
        serialize_u32(u32),
        serialize_u64(u64),
        serialize_f32(f32),
        serialize_char(char),
        serialize_str(&str),
        serialize_bytes(&[u8]),
    );

    fn serialize_f64(self, v: f64) -> Result<Self::Ok, Self::Error> {
        let f = v as f32;
        if f.is_finite() {
            self.0.serialize_f32(f)
        } else {
            self.0.serialize_f64(v)
        }
    }
    fn serialize_none(self) -> Result<Self::Ok, Self::Error> {
        self.0.serialize_none()
    }
    fn serialize_some<T: ?Sized + Serialize>(self, v: &T) -> Result<Self::Ok, Self::Error> {
        self.0.serialize_some(&Compact(v))
    }
    fn serialize_unit(self) -> Result<Self::Ok, Self::Error> {
        self.0.serialize_unit()
    }
    fn serialize_unit_struct(self, name: &'static str) -> Result<Self::Ok, Self::Error> {
        self.0.serialize_unit_struct(name)
    }
    fn serialize_unit_variant(
        self,
        name: &'static str,
        i: u32,
        variant: &'static str,
    ) -> Result<Self::Ok, Self::Error> {
        self.0.serialize_unit_variant(name, i, variant)
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(
        self,
        name: &'static str,
        v: &T,
    ) -> Result<Self::Ok, Self::Error> {
        self.0.serialize_newtype_struct(name, &Compact(v))
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        name: &'static str,
        i: u32,
        variant: &'static str,
        v: &T,
    ) -> Result<Self::Ok, Self::Error> {
        self.0.serialize_newtype_variant(name, i, variant, &Compact(v))
    }
    fn serialize_seq(self, len: Option<usize>) -> Result<Self::SerializeSeq, Self::Error> {
        self.0.serialize_seq(len).map(Rounding)
    }
    fn serialize_tuple(self, len: usize) -> Result<Self::SerializeTuple, Self::Error> {
        self.0.serialize_tuple(len).map(Rounding)
    }
    fn serialize_tuple_struct(self, name: &'static str, len: usize) -> Result<Self::SerializeTupleStruct, Self::Error> {
        self.0.serialize_tuple_struct(name, len).map(Rounding)
    }
    fn serialize_tuple_variant(
        self,
        name: &'static str,
        i: u32,
        variant: &'static str,
        len: usize,
    ) -> Result<Self::SerializeTupleVariant, Self::Error> {
        self.0.serialize_tuple_variant(name, i, variant, len).map(Rounding)
    }
    fn serialize_map(self, len: Option<usize>) -> Result<Self::SerializeMap, Self::Error> {
        self.0.serialize_map(len).map(Rounding)
    }
    fn serialize_struct(self, name: &'static str, len: usize) -> Result<Self::SerializeStruct, Self::Error> {
        self.0.serialize_struct(name, len).map(Rounding)
    }
    fn serialize_struct_variant(
        self,
        name: &'static str,
        i: u32,
        variant: &'static str,
        len: usize,
    ) -> Result<Self::SerializeStructVariant, Self::Error> {
        self.0.serialize_struct_variant(name, i, variant, len).map(Rounding)
    }
    fn is_human_readable(&self) -> bool {
        self.0.is_human_readable()
    }
}

/// The compound serialisers forward each element, or each field under its key, wrapped in
/// [`Compact`].
macro_rules! forward_compound {
    ($($trait:ident: $method:ident;)*) => {$(
        impl<S: $trait> $trait for Rounding<S> {
            type Ok = S::Ok;
            type Error = S::Error;
            fn $method<T: ?Sized + Serialize>(&mut self, v: &T) -> Result<(), Self::Error> {
                self.0.$method(&Compact(v))
            }
            fn end(self) -> Result<Self::Ok, Self::Error> {
                self.0.end()
            }
        }
    )*};
    ($($trait:ident with keys;)*) => {$(
        impl<S: $trait> $trait for Rounding<S> {
            type Ok = S::Ok;
            type Error = S::Error;
            fn serialize_field<T: ?Sized + Serialize>(&mut self, key: &'static str, v: &T) -> Result<(), Self::Error> {
                self.0.serialize_field(key, &Compact(v))
            }
            fn skip_field(&mut self, key: &'static str) -> Result<(), Self::Error> {
                self.0.skip_field(key)
            }
            fn end(self) -> Result<Self::Ok, Self::Error> {
                self.0.end()
            }
        }
    )*};
}

forward_compound! {
    SerializeSeq: serialize_element;
    SerializeTuple: serialize_element;
    SerializeTupleStruct: serialize_field;
    SerializeTupleVariant: serialize_field;
}

forward_compound! {
    SerializeStruct with keys;
    SerializeStructVariant with keys;
}

impl<S: SerializeMap> SerializeMap for Rounding<S> {
    type Ok = S::Ok;
    type Error = S::Error;
    fn serialize_key<T: ?Sized + Serialize>(&mut self, k: &T) -> Result<(), Self::Error> {
        self.0.serialize_key(&Compact(k))
    }
    fn serialize_value<T: ?Sized + Serialize>(&mut self, v: &T) -> Result<(), Self::Error> {
        self.0.serialize_value(&Compact(v))
    }
    fn end(self) -> Result<Self::Ok, Self::Error> {
        self.0.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Serialize)]
    struct M {
        t: f64,
        v: Vec<[f64; 2]>,
        o: Option<f64>,
        n: f64,
        big: f64,
        s: String,
    }

    #[test]
    fn doubles_are_written_with_f32_digits_and_the_rest_unchanged() {
        let m = M {
            t: 0.1 + 0.2,
            v: vec![[1.0 / 3.0, -2.5e-7]],
            o: Some(std::f64::consts::PI),
            n: f64::NAN,
            big: 1e300,
            s: "x".into(),
        };
        let full = serde_json::to_string(&m).unwrap();
        let compact = serde_json::to_string(&Compact(&m)).unwrap();
        assert_eq!(
            full,
            r#"{"t":0.30000000000000004,"v":[[0.3333333333333333,-2.5e-7]],"o":3.141592653589793,"n":null,"big":1e+300,"s":"x"}"#
        );
        assert_eq!(
            compact,
            r#"{"t":0.3,"v":[[0.33333334,-2.5e-7]],"o":3.1415927,"n":null,"big":1e+300,"s":"x"}"#
        );
        // Every value reads back within f32 precision.
        let back: serde_json::Value = serde_json::from_str(&compact).unwrap();
        assert!((back["v"][0][0].as_f64().unwrap() - 1.0 / 3.0).abs() < 1e-7);
    }
}
