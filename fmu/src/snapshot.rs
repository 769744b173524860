//! FMU state snapshots and their serialized byte format.
//!
//! # Serialized format (version 1, little-endian, position independent)
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `b"PSNAPFMU"` |
//! | 4 | format version `u32` = 1 |
//! | 8 | total length of the blob `u64` (must equal the `size` given to deserialize) |
//! | 4 + n | GUID (`u32` length + UTF-8), must equal the instance's GUID |
//! | 4 + n | model identifier (`u32` length + UTF-8) |
//! | 1 | call-sequence state code |
//! | 1 | flags: bit0 `fmi2Terminated` requested, bit1 stop time defined, bit2 tolerance defined |
//! | 8 × 3 | start time, stop time, tolerance (`f64` bits) |
//! | 8 | tick counter `u64` |
//! | 8 × 2 | communication time, last successful time (`f64` bits) |
//! | 8 + n | model payload (`u64` length + bytes from [`crate::FmuModel::save_state`]) |
//!
//! [`StateWriter`] / [`StateReader`] help models encode their payload the same way.

use crate::clock::Clock;
use crate::error::FmuError;
use crate::state::State;

/// Magic bytes at the start of a serialized FMU state.
pub const STATE_MAGIC: &[u8; 8] = b"PSNAPFMU";
/// Current serialized format version.
pub const STATE_FORMAT_VERSION: u32 = 1;

/// Guard value identifying a live in-memory snapshot.
pub(crate) const SNAPSHOT_MAGIC: u64 = 0x5053_4e41_5053_4854; // "PSNAPSHT"

/// The opaque object behind an `fmi2FMUstate` pointer.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Snapshot {
    pub magic: u64,
    pub guid: String,
    pub model_identifier: String,
    pub state: State,
    pub clock: Clock,
    pub payload: Vec<u8>,
}

/// Why a serialized FMU state was refused (`fmi2DeSerializeFMUstate`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SnapshotError {
    /// The data ends early or holds an invalid value.
    #[error("{}", .0.message())]
    Read(FmuError),
    /// The first bytes are not the state's magic.
    #[error("not a pathsnap FMU state (bad magic bytes)")]
    Magic,
    /// Another format version.
    #[error("unsupported FMU state format version {0} (this binary reads version {STATE_FORMAT_VERSION})")]
    Version(u32),
    /// The header's length is not the data's.
    #[error("FMU state length mismatch: header says {header} bytes, got {got}")]
    Length {
        /// The length the header gives.
        header: u64,
        /// The data's length.
        got: usize,
    },
    /// Saved by another model or interface.
    #[error("FMU state was saved by a different model/interface (GUID {guid}, expected {expected})")]
    Guid {
        /// The GUID in the state.
        guid: String,
        /// This model's GUID.
        expected: String,
    },
    /// The instance state's code is none of FMI's.
    #[error("invalid state code in FMU state")]
    StateCode,
    /// The state was saved from a Fatal instance.
    #[error("FMU state records a Fatal instance")]
    Fatal,
    /// Unknown flag bits.
    #[error("invalid flags in FMU state")]
    Flags,
    /// A time that is NaN or infinite.
    #[error("non-finite time in FMU state")]
    NonFiniteTime,
    /// The model payload's length runs past the data.
    #[error("FMU state payload length exceeds the data")]
    Payload,
}

impl Snapshot {
    pub fn serialized_len(&self) -> usize {
        8 + 4
            + 8
            + (4 + self.guid.len())
            + (4 + self.model_identifier.len())
            + 1
            + 1
            + 8 * 3
            + 8
            + 8 * 2
            + 8
            + self.payload.len()
    }

    pub fn serialize(&self) -> Vec<u8> {
        let total = self.serialized_len();
        let mut out = Vec::with_capacity(total);
        let mut w = StateWriter::new(&mut out);
        w.bytes_raw(STATE_MAGIC);
        w.u32(STATE_FORMAT_VERSION);
        w.u64(total as u64);
        w.str(&self.guid);
        w.str(&self.model_identifier);
        w.u8(self.state.code());
        let c = &self.clock;
        let flags = u8::from(c.terminate_requested)
            | (u8::from(c.stop_time.is_some()) << 1)
            | (u8::from(c.tolerance.is_some()) << 2);
        w.u8(flags);
        w.f64(c.start_time);
        w.f64(c.stop_time.unwrap_or(0.0));
        w.f64(c.tolerance.unwrap_or(0.0));
        w.u64(c.ticks);
        w.f64(c.comm_time);
        w.f64(c.last_successful_time);
        w.u64(self.payload.len() as u64);
        w.bytes_raw(&self.payload);
        out
    }

    /// Parses and validates a serialized state against the expected GUID.
    pub fn deserialize(bytes: &[u8], expected_guid: &str) -> Result<Snapshot, SnapshotError> {
        let mut r = StateReader::new(bytes);
        let e = SnapshotError::Read;
        let magic = r.bytes_raw(8).map_err(e)?;
        if magic != STATE_MAGIC {
            return Err(SnapshotError::Magic);
        }
        let version = r.u32().map_err(e)?;
        if version != STATE_FORMAT_VERSION {
            return Err(SnapshotError::Version(version));
        }
        let total = r.u64().map_err(e)?;
        if total != bytes.len() as u64 {
            return Err(SnapshotError::Length {
                header: total,
                got: bytes.len(),
            });
        }
        let guid = r.string().map_err(e)?;
        if guid != expected_guid {
            return Err(SnapshotError::Guid {
                guid,
                expected: expected_guid.to_string(),
            });
        }
        let model_identifier = r.string().map_err(e)?;
        let state = State::from_code(r.u8().map_err(e)?).ok_or(SnapshotError::StateCode)?;
        if state == State::Fatal {
            return Err(SnapshotError::Fatal);
        }
        let flags = r.u8().map_err(e)?;
        if flags & !0b111 != 0 {
            return Err(SnapshotError::Flags);
        }
        let start_time = r.f64().map_err(e)?;
        let stop_time = r.f64().map_err(e)?;
        let tolerance = r.f64().map_err(e)?;
        let ticks = r.u64().map_err(e)?;
        let comm_time = r.f64().map_err(e)?;
        let last_successful_time = r.f64().map_err(e)?;
        for x in [start_time, stop_time, tolerance, comm_time, last_successful_time] {
            if !x.is_finite() {
                return Err(SnapshotError::NonFiniteTime);
            }
        }
        let n = r.u64().map_err(e)?;
        let payload = usize::try_from(n)
            .ok()
            .and_then(|n| r.bytes_raw(n).ok())
            .ok_or(SnapshotError::Payload)?
            .to_vec();
        r.finish().map_err(e)?;
        Ok(Snapshot {
            magic: SNAPSHOT_MAGIC,
            guid,
            model_identifier,
            state,
            clock: Clock {
                start_time,
                stop_time: (flags & 2 != 0).then_some(stop_time),
                tolerance: (flags & 4 != 0).then_some(tolerance),
                ticks,
                comm_time,
                last_successful_time,
                terminate_requested: flags & 1 != 0,
            },
            payload,
        })
    }
}

/// Little-endian writer for model state payloads.
#[derive(Debug)]
pub struct StateWriter<'a> {
    out: &'a mut Vec<u8>,
}

impl<'a> StateWriter<'a> {
    /// Appends to `out`.
    pub fn new(out: &'a mut Vec<u8>) -> StateWriter<'a> {
        StateWriter { out }
    }
    /// One byte.
    pub fn u8(&mut self, x: u8) -> &mut Self {
        self.out.push(x);
        self
    }
    /// Boolean as one byte 0/1.
    pub fn bool(&mut self, x: bool) -> &mut Self {
        self.u8(u8::from(x))
    }
    /// `u32` LE.
    pub fn u32(&mut self, x: u32) -> &mut Self {
        self.out.extend_from_slice(&x.to_le_bytes());
        self
    }
    /// `i32` LE.
    pub fn i32(&mut self, x: i32) -> &mut Self {
        self.out.extend_from_slice(&x.to_le_bytes());
        self
    }
    /// `u64` LE.
    pub fn u64(&mut self, x: u64) -> &mut Self {
        self.out.extend_from_slice(&x.to_le_bytes());
        self
    }
    /// `f64` as its IEEE bits, LE (bit-exact, NaN payloads included).
    pub fn f64(&mut self, x: f64) -> &mut Self {
        self.u64(x.to_bits())
    }
    /// Slice of f64.
    pub fn f64s(&mut self, xs: &[f64]) -> &mut Self {
        self.u64(xs.len() as u64);
        for &x in xs {
            self.f64(x);
        }
        self
    }
    /// String (`u32` length + UTF-8).
    pub fn str(&mut self, s: &str) -> &mut Self {
        self.u32(u32::try_from(s.len()).unwrap_or(u32::MAX));
        self.out.extend_from_slice(s.as_bytes());
        self
    }
    /// Raw bytes without length.
    pub fn bytes_raw(&mut self, b: &[u8]) -> &mut Self {
        self.out.extend_from_slice(b);
        self
    }
}

/// Little-endian reader matching [`StateWriter`]; every read checks bounds.
#[derive(Debug)]
pub struct StateReader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> StateReader<'a> {
    /// Reads from `data`.
    pub fn new(data: &'a [u8]) -> StateReader<'a> {
        StateReader { data, pos: 0 }
    }
    /// `n` raw bytes.
    pub fn bytes_raw(&mut self, n: usize) -> Result<&'a [u8], FmuError> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.data.len())
            .ok_or_else(|| FmuError::new("state data truncated"))?;
        let s = &self.data[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn array<const N: usize>(&mut self) -> Result<[u8; N], FmuError> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.bytes_raw(N)?);
        Ok(a)
    }
    /// One byte.
    pub fn u8(&mut self) -> Result<u8, FmuError> {
        Ok(self.array::<1>()?[0])
    }
    /// Boolean (0/1; other values are an error).
    pub fn bool(&mut self) -> Result<bool, FmuError> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(FmuError::new("invalid boolean in state data")),
        }
    }
    /// `u32` LE.
    pub fn u32(&mut self) -> Result<u32, FmuError> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    /// `i32` LE.
    pub fn i32(&mut self) -> Result<i32, FmuError> {
        Ok(i32::from_le_bytes(self.array()?))
    }
    /// `u64` LE.
    pub fn u64(&mut self) -> Result<u64, FmuError> {
        Ok(u64::from_le_bytes(self.array()?))
    }
    /// `f64` from bits.
    pub fn f64(&mut self) -> Result<f64, FmuError> {
        Ok(f64::from_bits(self.u64()?))
    }
    /// Slice of f64 written by [`StateWriter::f64s`].
    pub fn f64s(&mut self) -> Result<Vec<f64>, FmuError> {
        let n = usize::try_from(self.u64()?)
            .ok()
            .filter(|&n| n <= self.remaining() / 8)
            .ok_or_else(|| FmuError::new("state data truncated"))?;
        (0..n).map(|_| self.f64()).collect()
    }
    /// Exactly `M` reals written by [`StateWriter::f64s`]; `what` names them in the error.
    pub fn f64_array<const M: usize>(&mut self, what: &str) -> Result<[f64; M], FmuError> {
        let v = self.f64s()?;
        <[f64; M]>::try_from(v.as_slice())
            .map_err(|_| FmuError::new(format!("FMU state: {what} has {} entries, expected {M}", v.len())))
    }
    /// String written by [`StateWriter::str`].
    pub fn string(&mut self) -> Result<String, FmuError> {
        let n = usize::try_from(self.u32()?).map_err(|_| FmuError::new("bad length"))?;
        let b = self.bytes_raw(n)?;
        String::from_utf8(b.to_vec()).map_err(|_| FmuError::new("invalid UTF-8 in state data"))
    }
    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }
    /// Errors if bytes are left over.
    pub fn finish(&self) -> Result<(), FmuError> {
        if self.remaining() == 0 {
            Ok(())
        } else {
            Err(FmuError::new(format!(
                "{} unexpected trailing bytes in state data",
                self.remaining()
            )))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snap() -> Snapshot {
        let mut clock = Clock::new(0.5);
        clock.ticks = 42;
        clock.comm_time = 0.542;
        clock.stop_time = Some(2.0);
        Snapshot {
            magic: SNAPSHOT_MAGIC,
            guid: "{g}".into(),
            model_identifier: "toy".into(),
            state: State::StepComplete,
            clock,
            payload: vec![1, 2, 3],
        }
    }

    #[test]
    fn round_trip_and_validation() {
        let s = snap();
        let bytes = s.serialize();
        assert_eq!(bytes.len(), s.serialized_len());
        assert_eq!(Snapshot::deserialize(&bytes, "{g}"), Ok(s));
        assert!(Snapshot::deserialize(&bytes, "{other}")
            .expect_err("guid")
            .to_string()
            .contains("different model"));
        let mut bad = bytes.clone();
        bad[0] = b'X';
        assert!(Snapshot::deserialize(&bad, "{g}")
            .expect_err("magic")
            .to_string()
            .contains("magic"));
        let mut bad = bytes.clone();
        bad[8] = 9;
        assert!(Snapshot::deserialize(&bad, "{g}")
            .expect_err("version")
            .to_string()
            .contains("version"));
        assert!(Snapshot::deserialize(&bytes[..bytes.len() - 1], "{g}")
            .expect_err("len")
            .to_string()
            .contains("length"));
        assert!(Snapshot::deserialize(&bytes[..5], "{g}").is_err());
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(Snapshot::deserialize(&longer, "{g}").is_err());
    }

    #[test]
    fn writer_reader() {
        let mut v = Vec::new();
        StateWriter::new(&mut v)
            .f64(-0.0)
            .f64s(&[1.0, f64::NAN])
            .str("é")
            .bool(true)
            .i32(-7);
        let mut r = StateReader::new(&v);
        assert_eq!(r.f64().expect("f64").to_bits(), (-0.0f64).to_bits());
        let xs = r.f64s().expect("f64s");
        assert_eq!(xs[0], 1.0);
        assert!(xs[1].is_nan());
        assert_eq!(r.string().expect("str"), "é");
        assert!(r.bool().expect("bool"));
        assert_eq!(r.i32().expect("i32"), -7);
        r.finish().expect("done");
        assert!(r.u8().is_err());
    }
}
