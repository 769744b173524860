//! Deterministic, crash-tolerant MCAP recording for pathsnap simulation runs.
//!
//! A [`Recorder`] writes one run to an MCAP file that opens in Foxglove and reads with the
//! `mcap` Rust crate or Python package:
//!
//! * **Typed JSON channels**: [`Recorder::channel::<T>(topic)`](Recorder::channel) for any
//!   `T: Serialize + JsonSchema` registers a `jsonschema` schema (from `schemars`) and a
//!   `json` channel; [`Channel::write`] / [`Recorder::write`] serialise into a reused buffer.
//! * **Foxglove well-known schemas**: the types in [`foxglove`] (`FrameTransforms`,
//!   `SceneUpdate`, `Log`, `PosesInFrame`, ...) register under their official names with the
//!   official JSON Schemas, so Foxglove's 3D, Log and other panels understand them.
//! * **Event log**: [`Recorder::log`] writes `foxglove.Log` messages on `/log`.
//! * **Metadata and attachments**: [`Recorder::metadata`], [`Recorder::attach`].
//!
//! # Time
//!
//! All times are *simulation* time in seconds (`f64`), converted to MCAP nanoseconds with
//! [`seconds_to_nanos`]: `round(t * 1e9)`. Messages get log time = publish time = that
//! value. Nothing reads the wall clock.
//!
//! # Determinism
//!
//! The same sequence of calls gives a byte-identical file: no clock, a fixed library string
//! ([`LIBRARY`]), a fixed chunk size, deterministic single-threaded compression, sequential
//! ids, and sorted metadata.
//!
//! # Failure behaviour
//!
//! Chunks (default 256 KiB uncompressed, zstd level 1) are built in memory and written whole, so the
//! file is always a sequence of complete records. [`Recorder::finish`] writes the summary; it
//! is idempotent and also runs on drop, including while unwinding from an error or panic.
//! [`Recorder::flush`] (also done automatically every [`RecorderOptions::flush_interval`] of
//! simulation time, 1 s by default) closes the open chunk and hands the bytes to the OS, so
//! even a killed process leaves a file that a streaming reader (`mcap::MessageStream`,
//! `mcap::io::MessageReader`, Python `mcap.stream_reader.StreamReader`) reads up to the last
//! flush. [`Recorder::sync`] additionally fsyncs.
#![deny(missing_docs)]

mod error;
pub mod foxglove;
mod options;
mod recorder;
mod time;
pub mod topics;

pub use error::{Error, Result};
pub use options::{Compression, RecorderOptions, DEFAULT_CHUNK_SIZE, DEFAULT_FLUSH_INTERVAL, LIBRARY};
pub use recorder::{Channel, Recorder, LOG_TOPIC, MESSAGE_ENCODING, SCHEMA_ENCODING};
pub use time::{nanos_to_seconds, seconds_to_nanos};

// Re-exported so callers can derive `JsonSchema` with the same version.
pub use schemars;
