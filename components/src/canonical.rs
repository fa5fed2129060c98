//! A canonical encoding of any `Serialize` value into a [`StateHasher`]: how the state hash
//! (version 2) digests the configuration in force without going through a text format, so the
//! digest never depends on a formatter, its float printing or its field layout.
//!
//! Every value is fed as a tag byte and its little-endian bytes: integers widened to 64 bits,
//! floats by their bits with −0.0 folded to +0.0 (so equal values always encode equally),
//! strings and byte strings length-prefixed, sequences and maps with their length, structs with
//! their field names, enums with their variant index and name, `None` and `Some` told apart.
//! A field skipped by `skip_serializing_if` feeds nothing.

use crate::hash::StateHasher;
use serde::ser::{self, Serialize};

/// Why a value could not be encoded: a sequence or map that does not know its length.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct CanonicalError(String);

impl ser::Error for CanonicalError {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        Self(msg.to_string())
    }
}

/// Feeds the canonical encoding of `value` into `h`.
///
/// # Errors
/// A sequence or map of unknown length (none of dentlab's configuration types has one), or an
/// error the value's own `Serialize` raises.
pub fn feed<T: Serialize + ?Sized>(h: &mut StateHasher, value: &T) -> Result<(), CanonicalError> {
    value.serialize(Canonical(h))
}

mod tag {
    pub const UNIT: u8 = 0;
    pub const BOOL: u8 = 1;
    pub const INT: u8 = 2;
    pub const UINT: u8 = 3;
    pub const F32: u8 = 4;
    pub const F64: u8 = 5;
    pub const CHAR: u8 = 6;
    pub const STR: u8 = 7;
    pub const BYTES: u8 = 8;
    pub const NONE: u8 = 9;
    pub const SOME: u8 = 10;
    pub const STRUCT: u8 = 11;
    pub const VARIANT: u8 = 12;
    pub const SEQ: u8 = 13;
    pub const MAP: u8 = 14;
    pub const NEWTYPE: u8 = 15;
}

struct Canonical<'a>(&'a mut StateHasher);

impl Canonical<'_> {
    fn tag(&mut self, t: u8) {
        self.0.raw(&[t]);
    }
    fn str(&mut self, s: &str) {
        self.0.bytes(s.as_bytes());
    }
    fn variant(&mut self, name: &str, index: u32, variant: &str) {
        self.tag(tag::VARIANT);
        self.str(name);
        self.0.u32(index);
        self.str(variant);
    }
}

/// The compound encoder: every element is encoded in turn (struct fields after their name).
struct Compound<'a>(&'a mut StateHasher);

impl ser::SerializeSeq for Compound<'_> {
    type Ok = ();
    type Error = CanonicalError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Self::Error> {
        feed(self.0, v)
    }
    fn end(self) -> Result<(), Self::Error> {
        Ok(())
    }
}
impl ser::SerializeTuple for Compound<'_> {
    type Ok = ();
    type Error = CanonicalError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Self::Error> {
        feed(self.0, v)
    }
    fn end(self) -> Result<(), Self::Error> {
        Ok(())
    }
}
impl ser::SerializeTupleStruct for Compound<'_> {
    type Ok = ();
    type Error = CanonicalError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Self::Error> {
        feed(self.0, v)
    }
    fn end(self) -> Result<(), Self::Error> {
        Ok(())
    }
}
impl ser::SerializeTupleVariant for Compound<'_> {
    type Ok = ();
    type Error = CanonicalError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Self::Error> {
        feed(self.0, v)
    }
    fn end(self) -> Result<(), Self::Error> {
        Ok(())
    }
}
impl ser::SerializeMap for Compound<'_> {
    type Ok = ();
    type Error = CanonicalError;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, k: &T) -> Result<(), Self::Error> {
        feed(self.0, k)
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Self::Error> {
        feed(self.0, v)
    }
    fn end(self) -> Result<(), Self::Error> {
        Ok(())
    }
}
impl ser::SerializeStruct for Compound<'_> {
    type Ok = ();
    type Error = CanonicalError;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        v: &T,
    ) -> Result<(), Self::Error> {
        self.0.bytes(key.as_bytes());
        feed(self.0, v)
    }
    fn end(self) -> Result<(), Self::Error> {
        self.0.raw(&[0xff]); // end of fields: a skipped field cannot run into the next value
        Ok(())
    }
}
impl ser::SerializeStructVariant for Compound<'_> {
    type Ok = ();
    type Error = CanonicalError;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        v: &T,
    ) -> Result<(), Self::Error> {
        self.0.bytes(key.as_bytes());
        feed(self.0, v)
    }
    fn end(self) -> Result<(), Self::Error> {
        self.0.raw(&[0xff]);
        Ok(())
    }
}

fn length(len: Option<usize>) -> Result<u64, CanonicalError> {
    len.map(|n| n as u64).ok_or_else(|| CanonicalError("a sequence of unknown length".into()))
}

impl<'a> ser::Serializer for Canonical<'a> {
    type Ok = ();
    type Error = CanonicalError;
    type SerializeSeq = Compound<'a>;
    type SerializeTuple = Compound<'a>;
    type SerializeTupleStruct = Compound<'a>;
    type SerializeTupleVariant = Compound<'a>;
    type SerializeMap = Compound<'a>;
    type SerializeStruct = Compound<'a>;
    type SerializeStructVariant = Compound<'a>;

    fn serialize_bool(mut self, v: bool) -> Result<(), Self::Error> {
        self.tag(tag::BOOL);
        self.0.raw(&[v as u8]);
        Ok(())
    }
    fn serialize_i8(self, v: i8) -> Result<(), Self::Error> {
        self.serialize_i64(v.into())
    }
    fn serialize_i16(self, v: i16) -> Result<(), Self::Error> {
        self.serialize_i64(v.into())
    }
    fn serialize_i32(self, v: i32) -> Result<(), Self::Error> {
        self.serialize_i64(v.into())
    }
    fn serialize_i64(mut self, v: i64) -> Result<(), Self::Error> {
        self.tag(tag::INT);
        self.0.raw(&v.to_le_bytes());
        Ok(())
    }
    fn serialize_u8(self, v: u8) -> Result<(), Self::Error> {
        self.serialize_u64(v.into())
    }
    fn serialize_u16(self, v: u16) -> Result<(), Self::Error> {
        self.serialize_u64(v.into())
    }
    fn serialize_u32(self, v: u32) -> Result<(), Self::Error> {
        self.serialize_u64(v.into())
    }
    fn serialize_u64(mut self, v: u64) -> Result<(), Self::Error> {
        self.tag(tag::UINT);
        self.0.u64(v);
        Ok(())
    }
    fn serialize_f32(mut self, v: f32) -> Result<(), Self::Error> {
        self.tag(tag::F32);
        self.0.f32(v);
        Ok(())
    }
    fn serialize_f64(mut self, v: f64) -> Result<(), Self::Error> {
        self.tag(tag::F64);
        let v = if v == 0.0 { 0.0f64 } else { v };
        self.0.u64(v.to_bits());
        Ok(())
    }
    fn serialize_char(mut self, v: char) -> Result<(), Self::Error> {
        self.tag(tag::CHAR);
        self.0.u32(v.into());
        Ok(())
    }
    fn serialize_str(mut self, v: &str) -> Result<(), Self::Error> {
        self.tag(tag::STR);
        self.str(v);
        Ok(())
    }
    fn serialize_bytes(mut self, v: &[u8]) -> Result<(), Self::Error> {
        self.tag(tag::BYTES);
        self.0.bytes(v);
        Ok(())
    }
    fn serialize_none(mut self) -> Result<(), Self::Error> {
        self.tag(tag::NONE);
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(mut self, v: &T) -> Result<(), Self::Error> {
        self.tag(tag::SOME);
        feed(self.0, v)
    }
    fn serialize_unit(mut self) -> Result<(), Self::Error> {
        self.tag(tag::UNIT);
        Ok(())
    }
    fn serialize_unit_struct(mut self, name: &'static str) -> Result<(), Self::Error> {
        self.tag(tag::STRUCT);
        self.str(name);
        Ok(())
    }
    fn serialize_unit_variant(
        mut self,
        name: &'static str,
        index: u32,
        variant: &'static str,
    ) -> Result<(), Self::Error> {
        self.variant(name, index, variant);
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        mut self,
        name: &'static str,
        v: &T,
    ) -> Result<(), Self::Error> {
        self.tag(tag::NEWTYPE);
        self.str(name);
        feed(self.0, v)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        mut self,
        name: &'static str,
        index: u32,
        variant: &'static str,
        v: &T,
    ) -> Result<(), Self::Error> {
        self.variant(name, index, variant);
        feed(self.0, v)
    }
    fn serialize_seq(mut self, len: Option<usize>) -> Result<Compound<'a>, Self::Error> {
        self.tag(tag::SEQ);
        self.0.u64(length(len)?);
        Ok(Compound(self.0))
    }
    fn serialize_tuple(mut self, len: usize) -> Result<Compound<'a>, Self::Error> {
        self.tag(tag::SEQ);
        self.0.u64(len as u64);
        Ok(Compound(self.0))
    }
    fn serialize_tuple_struct(
        mut self,
        name: &'static str,
        len: usize,
    ) -> Result<Compound<'a>, Self::Error> {
        self.tag(tag::STRUCT);
        self.str(name);
        self.0.u64(len as u64);
        Ok(Compound(self.0))
    }
    fn serialize_tuple_variant(
        mut self,
        name: &'static str,
        index: u32,
        variant: &'static str,
        len: usize,
    ) -> Result<Compound<'a>, Self::Error> {
        self.variant(name, index, variant);
        self.0.u64(len as u64);
        Ok(Compound(self.0))
    }
    fn serialize_map(mut self, len: Option<usize>) -> Result<Compound<'a>, Self::Error> {
        self.tag(tag::MAP);
        self.0.u64(length(len)?);
        Ok(Compound(self.0))
    }
    fn serialize_struct(
        mut self,
        name: &'static str,
        _len: usize,
    ) -> Result<Compound<'a>, Self::Error> {
        // The field count is left out: with `skip_serializing_if` it varies, and the names
        // and the end marker already tell the fields apart.
        self.tag(tag::STRUCT);
        self.str(name);
        Ok(Compound(self.0))
    }
    fn serialize_struct_variant(
        mut self,
        name: &'static str,
        index: u32,
        variant: &'static str,
        _len: usize,
    ) -> Result<Compound<'a>, Self::Error> {
        self.variant(name, index, variant);
        Ok(Compound(self.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Fuse, SimulationConfiguration, Warhead};

    fn digest<T: Serialize>(v: &T) -> (u64, u64) {
        let mut h = StateHasher::new();
        feed(&mut h, v).unwrap();
        (h.len(), h.finish())
    }

    #[test]
    fn the_encoding_of_a_small_struct_is_the_bytes_written_out() {
        #[derive(serde::Serialize)]
        struct P {
            a: f32,
            b: Option<u8>,
        }
        // STRUCT, "P" (length 1), then "a" F32 bits(-0.0 → 0.0), "b" SOME UINT 7, end.
        let mut raw = vec![11u8];
        raw.extend_from_slice(&1u64.to_le_bytes());
        raw.push(b'P');
        raw.extend_from_slice(&1u64.to_le_bytes());
        raw.push(b'a');
        raw.push(4);
        raw.extend_from_slice(&0u32.to_le_bytes());
        raw.extend_from_slice(&1u64.to_le_bytes());
        raw.push(b'b');
        raw.push(10);
        raw.push(3);
        raw.extend_from_slice(&7u64.to_le_bytes());
        raw.push(0xff);
        let (len, d) = digest(&P { a: -0.0, b: Some(7) });
        assert_eq!((len, d), (raw.len() as u64, xxhash_rust::xxh3::xxh3_64(&raw)));
    }

    #[test]
    fn every_configuration_field_reaches_the_digest() {
        let base = SimulationConfiguration::standard();
        let d0 = digest(&base);
        let mut changes: Vec<SimulationConfiguration> = Vec::new();
        let mut c = base.clone();
        c.bone_deformation.min_bone_gap_m = 0.2;
        changes.push(c);
        let mut c = base.clone();
        c.projectiles.definitions[2].warhead =
            Some(Warhead { explosion: "missile_warhead".into(), fuse: Fuse::Distance(10.0) });
        changes.push(c);
        let mut c = base.clone();
        c.projectiles.definitions[0].warhead =
            Some(Warhead { explosion: "grenade".into(), fuse: Fuse::Impact });
        changes.push(c);
        let mut c = base.clone();
        c.blocks[3].uses_deformation = false;
        changes.push(c);
        let mut c = base.clone();
        c.explosion.types.swap(0, 1);
        changes.push(c);
        let mut c = base.clone();
        c.grid_impact_damage_settings.falloff = crate::falloff::Falloff::Linear;
        changes.push(c);
        for (i, c) in changes.iter().enumerate() {
            assert_ne!(digest(c), d0, "change {i} left the digest as it was");
        }
        // Equal values encode equally: −0.0 and +0.0 are one value.
        let mut a = base.clone();
        a.random_deformation.min_intensity = 0.0;
        let mut b = base;
        b.random_deformation.min_intensity = -0.0;
        assert_eq!(digest(&a), digest(&b));
    }
}
