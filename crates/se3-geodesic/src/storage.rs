//! Fixed-capacity storage: an inline array with a length, serialised as a sequence of its
//! used elements (serde derives arrays only up to 32 elements).

use core::fmt;
use core::marker::PhantomData;

use serde::de::{self, SeqAccess, Visitor};
use serde::ser::SerializeSeq;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// At most `CAP` elements of `T`, stored inline (no heap).
#[derive(Clone, Copy, PartialEq)]
pub(crate) struct FixedVec<T: Copy + Default, const CAP: usize> {
    items: [T; CAP],
    len: usize,
}

impl<T: Copy + Default, const CAP: usize> FixedVec<T, CAP> {
    pub(crate) fn new() -> Self {
        Self {
            items: [T::default(); CAP],
            len: 0,
        }
    }

    /// Appends `x`; `Err(())` when full.
    pub(crate) fn push(&mut self, x: T) -> Result<(), ()> {
        if self.len == CAP {
            return Err(());
        }
        self.items[self.len] = x;
        self.len += 1;
        Ok(())
    }

    pub(crate) fn clear(&mut self) {
        self.len = 0;
    }

    pub(crate) fn as_slice(&self) -> &[T] {
        &self.items[..self.len]
    }

    pub(crate) fn len(&self) -> usize {
        self.len
    }
}

impl<T: Copy + Default + fmt::Debug, const CAP: usize> fmt::Debug for FixedVec<T, CAP> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.as_slice()).finish()
    }
}

impl<T: Copy + Default + Serialize, const CAP: usize> Serialize for FixedVec<T, CAP> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.len))?;
        for x in self.as_slice() {
            seq.serialize_element(x)?;
        }
        seq.end()
    }
}

struct FixedVecVisitor<T, const CAP: usize>(PhantomData<T>);

impl<'de, T, const CAP: usize> Visitor<'de> for FixedVecVisitor<T, CAP>
where
    T: Copy + Default + Deserialize<'de>,
{
    type Value = FixedVec<T, CAP>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "a sequence of at most {CAP} elements")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut v = FixedVec::new();
        while let Some(x) = seq.next_element()? {
            v.push(x).map_err(|()| {
                de::Error::custom(format_args!("more than the capacity of {CAP} elements"))
            })?;
        }
        Ok(v)
    }
}

impl<'de, T, const CAP: usize> Deserialize<'de> for FixedVec<T, CAP>
where
    T: Copy + Default + Deserialize<'de>,
{
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_seq(FixedVecVisitor::<T, CAP>(PhantomData))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn push_until_full_then_typed_refusal_and_serde_round_trip() {
        let mut v: FixedVec<f64, 3> = FixedVec::new();
        assert!(v.push(1.0).is_ok() && v.push(2.0).is_ok() && v.push(3.0).is_ok());
        assert!(v.push(4.0).is_err());
        let s = serde_json::to_string(&v).unwrap();
        assert_eq!(s, "[1.0,2.0,3.0]");
        let back: FixedVec<f64, 3> = serde_json::from_str(&s).unwrap();
        assert_eq!(back, v);
        let too_long: Result<FixedVec<f64, 2>, _> = serde_json::from_str(&s);
        assert!(too_long.unwrap_err().to_string().contains("capacity of 2"));
    }
}
