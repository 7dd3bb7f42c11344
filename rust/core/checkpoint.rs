//! Checkpoints: the running state of a controller or a stepped plant as bytes, so a
//! run can be stopped and resumed bit for bit (docs/decisions.md, decision 55).
//!
//! A checkpoint holds only what changes while the object runs (weights, Γ, the RISE
//! integral, random-generator words, the plant's time and state …), not what it was
//! built from: it is loaded into an object rebuilt from the same configuration, and a
//! header (a tag and the length of every part) refuses one made by another kind of
//! object. Numbers are stored as their little-endian bits, so nothing is rounded (an
//! `f32` build stores its reals widened to `f64`, which is exact).

use crate::error::Error;
use crate::math::{at, wide, Real};
use std::vec::Vec;

/// Writes a checkpoint.
#[derive(Debug, Default)]
pub struct Writer {
    buf: Vec<u8>,
}

impl Writer {
    /// An empty checkpoint.
    pub fn new() -> Self {
        Self::default()
    }

    /// Append a tag naming what follows (checked on load).
    pub fn tag(&mut self, tag: &str) {
        self.u64(tag.len() as u64);
        self.buf.extend_from_slice(tag.as_bytes());
    }

    /// Append a number.
    pub fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_bits().to_le_bytes());
    }

    /// Append several numbers, with their count.
    pub fn f64s(&mut self, v: &[Real]) {
        self.u64(v.len() as u64);
        for x in v {
            self.f64(wide(*x));
        }
    }

    /// Append an integer.
    pub fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// Append an optional number.
    pub fn opt_f64(&mut self, v: Option<Real>) {
        self.u64(u64::from(v.is_some()));
        self.f64(wide(v.unwrap_or(0.0)));
    }

    /// The bytes.
    pub fn finish(self) -> Vec<u8> {
        self.buf
    }
}

/// Reads a checkpoint, refusing one that does not match.
#[derive(Debug)]
pub struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

const BAD: Error = Error::InvalidParameter {
    name: "state",
    value: Real::NAN,
    expected: "a checkpoint made by state() of an object built from the same configuration",
};

impl<'a> Reader<'a> {
    /// Read `buf`.
    pub fn new(buf: &'a [u8]) -> Self {
        Self { buf, pos: 0 }
    }

    fn bytes(&mut self, n: usize) -> Result<&'a [u8], Error> {
        let end = self.pos.checked_add(n).ok_or(BAD)?;
        let s = self.buf.get(self.pos..end).ok_or(BAD)?;
        self.pos = end;
        Ok(s)
    }

    /// Expect `tag`.
    pub fn tag(&mut self, tag: &str) -> Result<(), Error> {
        let n = self.u64()?;
        if n != tag.len() as u64 || self.bytes(tag.len())? != tag.as_bytes() {
            return Err(BAD);
        }
        Ok(())
    }

    /// A number.
    pub fn f64(&mut self) -> Result<f64, Error> {
        Ok(f64::from_bits(self.u64()?))
    }

    /// `out.len()` numbers (their stored count must match).
    pub fn f64s(&mut self, out: &mut [Real]) -> Result<(), Error> {
        if self.u64()? != out.len() as u64 {
            return Err(BAD);
        }
        for x in out.iter_mut() {
            *x = at(self.f64()?);
        }
        Ok(())
    }

    /// An integer.
    pub fn u64(&mut self) -> Result<u64, Error> {
        let b = self.bytes(8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }

    /// An optional number.
    pub fn opt_f64(&mut self) -> Result<Option<Real>, Error> {
        let some = self.u64()?;
        let v = at(self.f64()?);
        match some {
            0 => Ok(None),
            1 => Ok(Some(v)),
            _ => Err(BAD),
        }
    }

    /// Everything was read.
    pub fn finish(self) -> Result<(), Error> {
        if self.pos == self.buf.len() {
            Ok(())
        } else {
            Err(BAD)
        }
    }
}

/// An object whose running state can be saved and restored.
pub trait Checkpoint {
    /// Append the running state.
    fn save(&self, w: &mut Writer);
    /// Restore the running state saved by [`Checkpoint::save`] of an object built the same way.
    fn load(&mut self, r: &mut Reader<'_>) -> Result<(), Error>;

    /// The running state as bytes.
    fn checkpoint(&self) -> Vec<u8> {
        let mut w = Writer::new();
        self.save(&mut w);
        w.finish()
    }

    /// Restore from [`Checkpoint::checkpoint`]; on error the object is unchanged.
    fn restore(&mut self, bytes: &[u8]) -> Result<(), Error>
    where
        Self: Clone,
    {
        let mut trial = self.clone();
        let mut r = Reader::new(bytes);
        trial.load(&mut r)?;
        r.finish()?;
        *self = trial;
        Ok(())
    }
}
