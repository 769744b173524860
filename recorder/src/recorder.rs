//! The [`Recorder`] and its typed [`Channel`] handles.

use std::{
    borrow::Cow,
    collections::BTreeMap,
    fmt,
    fs::File,
    io::{BufWriter, Write},
    marker::PhantomData,
    path::{Path, PathBuf},
    sync::atomic::{AtomicU64, Ordering},
};

use mcap::{
    records::{MessageHeader, Metadata},
    write::NoSeek,
    Attachment, WriteOptions,
};
use schemars::{JsonSchema, SchemaGenerator};
use serde::Serialize;

use crate::{
    error::{Error, Result},
    foxglove::{self, Log, LogLevel, Timestamp},
    options::{Compression, RecorderOptions, LIBRARY},
    time::seconds_to_nanos,
};

/// Topic of the [`Recorder::log`] channel.
pub const LOG_TOPIC: &str = "/log";
/// MCAP schema encoding of every channel.
pub const SCHEMA_ENCODING: &str = "jsonschema";
/// MCAP message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "json";

/// Capacity of the file buffer in front of the output file. It collects the small records
/// (message indexes, metadata, summary); a finished chunk of at least this size (compressed)
/// bypasses it and goes straight to the OS, so it is in the file even if the process is
/// killed before the next flush.
const FILE_BUFFER_CAPACITY: usize = 8 * 1024;

/// Initial capacity of the reused JSON serialisation buffer.
const SERIALIZE_BUFFER_CAPACITY: usize = 4096;

/// Distinguishes recorders so a channel handle cannot be used with the wrong one. Not written
/// to any file.
static NEXT_RECORDER_ID: AtomicU64 = AtomicU64::new(1);

/// A typed handle to a registered channel. Cheap to copy; only valid with the
/// [`Recorder`] that created it.
pub struct Channel<T: ?Sized> {
    recorder: u64,
    slot: u32,
    id: u16,
    _type: PhantomData<fn(&T)>,
}

impl<T: ?Sized> Clone for Channel<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T: ?Sized> Copy for Channel<T> {}

impl<T: ?Sized> fmt::Debug for Channel<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Channel")
            .field("id", &self.id)
            .field("type", &std::any::type_name::<T>())
            .finish()
    }
}

impl<T: ?Sized> Channel<T> {
    /// The MCAP channel id.
    pub fn id(&self) -> u16 {
        self.id
    }
}

impl<T: Serialize + ?Sized> Channel<T> {
    /// Writes `message` at simulation time `t` seconds; same as
    /// [`recorder.write(self, t, message)`](Recorder::write).
    #[inline]
    pub fn write<W: Write>(&self, recorder: &mut Recorder<W>, t: f64, message: &T) -> Result<()> {
        recorder.write(self, t, message)
    }
}

struct Slot {
    id: u16,
    sequence: u32,
    topic: String,
    schema: usize,
}

struct SchemaEntry {
    name: String,
    data: Cow<'static, [u8]>,
    id: u16,
}

enum State {
    Open,
    Finished,
    FinishFailed(String),
}

/// Borrowed twin of [`Log`] so that [`Recorder::log`] needs no allocation.
#[derive(Serialize)]
struct LogRef<'a> {
    timestamp: Timestamp,
    level: LogLevel,
    message: &'a str,
    name: &'a str,
    file: &'a str,
    line: u32,
}

/// Writes one simulation run to an MCAP file.
///
/// * Every channel has schema encoding `jsonschema` and message encoding `json`.
/// * Times are simulation seconds converted with [`seconds_to_nanos`]
///   (`round(t * 1e9)` ns); log time and publish time are both set to it. The recorder never
///   reads a clock, so the same calls produce a byte-identical file.
/// * Per channel, the MCAP `sequence` counts messages from 0.
/// * Chunks are compressed and assembled in memory and only written when complete, so the
///   file always consists of complete records (plus, after a crash, at most one torn write
///   at the end). A streaming reader recovers everything up to the last complete chunk;
///   [`flush`](Self::flush) closes the open chunk and hands everything to the OS.
/// * [`finish`](Self::finish) writes the summary and footer. It is idempotent and is also
///   called on drop (errors there are logged with the `log` crate, never panicked on), so a
///   run that stops with an error still leaves a complete, indexed file.
///
/// ```
/// use pathsnap_recorder::{foxglove::LogLevel, Recorder, RecorderOptions};
/// use schemars::JsonSchema;
/// use serde::Serialize;
///
/// #[derive(Serialize, JsonSchema)]
/// struct Step {
///     q: [f64; 7],
/// }
///
/// let mut rec = Recorder::new(Vec::new(), "doc-example", RecorderOptions::default())?;
/// rec.metadata("scenario", [("name", "pick"), ("seed", "42")])?;
/// let joints = rec.channel::<Step>("/joints")?;
/// for i in 0..10 {
///     let t = i as f64 * 1e-3;
///     joints.write(&mut rec, t, &Step { q: [t; 7] })?;
/// }
/// rec.log(0.01, LogLevel::Info, "runner", "done")?;
/// let bytes = rec.into_inner()?;
/// assert!(bytes.ends_with(b"\x89MCAP0\r\n"));
/// # Ok::<(), pathsnap_recorder::Error>(())
/// ```
pub struct Recorder<W: Write = BufWriter<File>> {
    /// `Some` until [`into_inner`](Self::into_inner).
    writer: Option<mcap::Writer<NoSeek<W>>>,
    state: State,
    path: PathBuf,
    id: u64,
    buf: Vec<u8>,
    slots: Vec<Slot>,
    topics: BTreeMap<String, u32>,
    schemas: Vec<SchemaEntry>,
    log_channel: Option<Channel<Log>>,
    flush_interval_ns: Option<u64>,
    next_flush_ns: u64,
    sync_file: Option<File>,
    message_count: u64,
}

impl Recorder<BufWriter<File>> {
    /// Creates (or truncates) the file at `path` and writes the MCAP header.
    pub fn create(path: impl AsRef<Path>, options: RecorderOptions) -> Result<Self> {
        let path = path.as_ref();
        // Refuse bad options before touching the file system.
        validate(&options, path)?;
        let file = File::create(path).map_err(|source| Error::Create {
            path: path.to_path_buf(),
            source,
        })?;
        // A second handle on the same open file, for `sync`; the MCAP writer owns the first.
        let sync_file = file.try_clone().map_err(|source| Error::Create {
            path: path.to_path_buf(),
            source,
        })?;
        let mut recorder = Self::new(BufWriter::with_capacity(FILE_BUFFER_CAPACITY, file), path, options)?;
        recorder.sync_file = Some(sync_file);
        Ok(recorder)
    }

    /// [`flush`](Self::flush)es, then asks the OS to write the file's data to disk
    /// (`fdatasync`), so everything so far survives a power loss too, not only a killed
    /// process. Much slower than `flush`; for checkpoints, not for every step.
    pub fn sync(&mut self) -> Result<()> {
        self.flush()?;
        if let Some(file) = &self.sync_file {
            file.sync_data().map_err(|source| Error::Io {
                path: self.path.clone(),
                action: "syncing the file to disk",
                source,
            })?;
        }
        Ok(())
    }
}

impl<W: Write> Recorder<W> {
    /// Starts a recording on any writer (a `Vec<u8>`, a socket, `std::io::sink()`...).
    /// `label` names the recording in error messages. The writer needs no `Seek`: the
    /// recorder only appends.
    pub fn new(writer: W, label: impl Into<PathBuf>, options: RecorderOptions) -> Result<Self> {
        let path = label.into();
        let flush_interval_ns = validate(&options, &path)?;
        let writer = mcap_write_options(&options)
            .create(NoSeek::new(writer))
            .map_err(|source| Error::Mcap {
                path: path.clone(),
                action: "writing the MCAP header".into(),
                source,
            })?;
        Ok(Self {
            writer: Some(writer),
            state: State::Open,
            path,
            id: NEXT_RECORDER_ID.fetch_add(1, Ordering::Relaxed),
            buf: Vec::with_capacity(SERIALIZE_BUFFER_CAPACITY),
            slots: Vec::new(),
            topics: BTreeMap::new(),
            schemas: Vec::new(),
            log_channel: None,
            flush_interval_ns,
            next_flush_ns: flush_interval_ns.unwrap_or(u64::MAX),
            sync_file: None,
            message_count: 0,
        })
    }

    /// The file path, or the label given to [`new`](Self::new).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Number of messages written so far.
    pub fn message_count(&self) -> u64 {
        self.message_count
    }

    /// Whether [`finish`](Self::finish) has run (successfully or not).
    pub fn is_finished(&self) -> bool {
        !matches!(self.state, State::Open)
    }

    /// Registers a JSON channel on `topic` for messages of type `T` and returns its handle.
    ///
    /// The schema is `T`'s JSON Schema from `schemars`, named `T::schema_name()`; for the
    /// Foxglove types in [`foxglove`](crate::foxglove) (whose schema names start with
    /// `foxglove.`) it is the official schema text, verbatim. Schemas and channels are
    /// registered once: asking again for the same topic and type returns the same channel,
    /// and several topics of one type share one schema record. A topic cannot be registered
    /// with two different schemas ([`Error::TopicConflict`]), and `T` must serialise to a
    /// JSON object ([`Error::NotAnObject`]).
    ///
    /// Registering writes the schema and channel records into the current chunk.
    pub fn channel<T: Serialize + JsonSchema + ?Sized>(&mut self, topic: &str) -> Result<Channel<T>> {
        self.ensure_open()?;
        let (name, data) = self.schema_of::<T>(topic)?;
        let (slot, id) = self.register(topic, name, data)?;
        Ok(Channel {
            recorder: self.id,
            slot,
            id,
            _type: PhantomData,
        })
    }

    /// The topic, schema name and schema text (as written to the file) of `channel`, e.g. to
    /// forward the same messages to another consumer. `None` for a channel of another recorder.
    pub fn channel_info<T: ?Sized>(&self, channel: &Channel<T>) -> Option<(&str, &str, &[u8])> {
        if channel.recorder != self.id {
            return None;
        }
        let slot = self.slots.get(channel.slot as usize)?;
        let schema = self.schemas.get(slot.schema)?;
        Some((slot.topic.as_str(), schema.name.as_str(), &schema.data))
    }

    /// Serialises `message` to JSON and writes it on `channel` at simulation time `t` seconds
    /// (log time = publish time = `round(t * 1e9)` ns). Times need not increase, but
    /// Foxglove and most tools expect them to.
    ///
    /// A serialisation or time error leaves the recording untouched and usable.
    #[inline]
    pub fn write<T: Serialize + ?Sized>(&mut self, channel: &Channel<T>, t: f64, message: &T) -> Result<()> {
        let slot = self.check_channel(channel.recorder, channel.slot)?;
        let log_time = self.nanos(t, slot)?;
        self.buf.clear();
        if let Err(source) = serde_json::to_writer(&mut self.buf, message) {
            return Err(self.serialize_error(slot, source));
        }
        self.write_buffer(slot, log_time)
    }

    /// Writes a `foxglove.Log` message on [`LOG_TOPIC`] (`/log`), registering that channel on
    /// first use. The log's `timestamp` is `t`; `file` is empty and `line` 0.
    pub fn log(&mut self, t: f64, level: LogLevel, name: &str, message: &str) -> Result<()> {
        let channel = match self.log_channel {
            Some(channel) => channel,
            None => {
                let channel = self.channel::<Log>(LOG_TOPIC)?;
                self.log_channel = Some(channel);
                channel
            }
        };
        let slot = self.check_channel(channel.recorder, channel.slot)?;
        let log_time = self.nanos(t, slot)?;
        let record = LogRef {
            timestamp: Timestamp::from_nanos(log_time),
            level,
            message,
            name,
            file: "",
            line: 0,
        };
        self.buf.clear();
        if let Err(source) = serde_json::to_writer(&mut self.buf, &record) {
            return Err(self.serialize_error(slot, source));
        }
        self.write_buffer(slot, log_time)
    }

    /// Writes an MCAP Metadata record named `name` (e.g. `"scenario"` with entries
    /// `name`, `seed`, `version`). Entries are stored sorted by key.
    ///
    /// Metadata records live outside chunks, so this closes the current chunk; write
    /// metadata before the first messages, or rarely.
    pub fn metadata<I, K, V>(&mut self, name: &str, entries: I) -> Result<()>
    where
        I: IntoIterator<Item = (K, V)>,
        K: Into<String>,
        V: Into<String>,
    {
        let metadata = Metadata {
            name: name.to_owned(),
            metadata: entries.into_iter().map(|(k, v)| (k.into(), v.into())).collect(),
        };
        let writer = open_writer(&self.state, &mut self.writer, &self.path)?;
        writer.write_metadata(&metadata).map_err(|source| Error::Mcap {
            path: self.path.clone(),
            action: format!("writing metadata {name}"),
            source,
        })
    }

    /// Writes an MCAP Attachment (e.g. the scenario script) with log time and create time
    /// both `t` simulation seconds. Closes the current chunk, like [`metadata`](Self::metadata).
    pub fn attach(&mut self, t: f64, name: &str, media_type: &str, data: &[u8]) -> Result<()> {
        let time = seconds_to_nanos(t).ok_or_else(|| Error::InvalidTime {
            path: self.path.clone(),
            what: format!("attachment {name}"),
            t,
        })?;
        let attachment = Attachment {
            log_time: time,
            create_time: time,
            name: name.to_owned(),
            media_type: media_type.to_owned(),
            data: Cow::Borrowed(data),
        };
        let writer = open_writer(&self.state, &mut self.writer, &self.path)?;
        writer.attach(&attachment).map_err(|source| Error::Mcap {
            path: self.path.clone(),
            action: format!("writing attachment {name}"),
            source,
        })
    }

    /// Closes the current chunk and flushes the output (for a file: hands all bytes to the
    /// OS). Afterwards a copy of the file, or the file left by a killed process, can be read
    /// by a streaming reader up to the last message written before this call.
    pub fn flush(&mut self) -> Result<()> {
        let writer = open_writer(&self.state, &mut self.writer, &self.path)?;
        writer.flush().map_err(|source| Error::Mcap {
            path: self.path.clone(),
            action: "flushing".into(),
            source,
        })
    }

    /// Closes the last chunk and writes the summary section (schemas, channels, statistics,
    /// chunk/metadata/attachment indexes) and footer, then flushes.
    ///
    /// Idempotent: later calls return `Ok(())` if the first succeeded and
    /// [`Error::FinishFailed`] if it failed. Called by `Drop` if not called before; call it
    /// explicitly (on success and error paths alike) to see its errors.
    pub fn finish(&mut self) -> Result<()> {
        match &self.state {
            State::Finished => return Ok(()),
            State::FinishFailed(reason) => {
                return Err(Error::FinishFailed {
                    path: self.path.clone(),
                    reason: reason.clone(),
                })
            }
            State::Open => {}
        }
        let Some(writer) = self.writer.as_mut() else {
            self.state = State::Finished;
            return Ok(());
        };
        match writer.finish() {
            Ok(_summary) => {
                self.state = State::Finished;
                Ok(())
            }
            Err(source) => {
                let error = Error::Mcap {
                    path: self.path.clone(),
                    action: "writing the summary and footer".into(),
                    source,
                };
                self.state = State::FinishFailed(error.to_string());
                Err(error)
            }
        }
    }

    /// Finishes the recording and returns the underlying writer (e.g. the `Vec<u8>`).
    pub fn into_inner(mut self) -> Result<W> {
        self.finish()?;
        match self.writer.take() {
            Some(writer) => Ok(writer.into_inner().into_inner()),
            // `writer` is only taken here, and this consumes the recorder.
            None => Err(Error::Finished {
                path: self.path.clone(),
            }),
        }
    }

    fn ensure_open(&self) -> Result<()> {
        match &self.state {
            State::Open => Ok(()),
            State::Finished => Err(Error::Finished {
                path: self.path.clone(),
            }),
            State::FinishFailed(reason) => Err(Error::FinishFailed {
                path: self.path.clone(),
                reason: reason.clone(),
            }),
        }
    }

    #[inline]
    fn check_channel(&self, recorder: u64, slot: u32) -> Result<usize> {
        let slot = slot as usize;
        if recorder != self.id || slot >= self.slots.len() {
            return Err(Error::ForeignChannel {
                path: self.path.clone(),
            });
        }
        Ok(slot)
    }

    #[inline]
    fn nanos(&self, t: f64, slot: usize) -> Result<u64> {
        match seconds_to_nanos(t) {
            Some(ns) => Ok(ns),
            None => Err(Error::InvalidTime {
                path: self.path.clone(),
                what: format!("a message on {}", self.slots[slot].topic),
                t,
            }),
        }
    }

    #[cold]
    fn serialize_error(&self, slot: usize, source: serde_json::Error) -> Error {
        Error::Serialize {
            path: self.path.clone(),
            topic: self.slots[slot].topic.clone(),
            source,
        }
    }

    /// Writes the serialised message in `self.buf`.
    #[inline]
    fn write_buffer(&mut self, slot: usize, log_time: u64) -> Result<()> {
        if log_time >= self.next_flush_ns {
            self.auto_flush(log_time)?;
        }
        let writer = open_writer(&self.state, &mut self.writer, &self.path)?;
        let entry = &mut self.slots[slot];
        let header = MessageHeader {
            channel_id: entry.id,
            sequence: entry.sequence,
            log_time,
            publish_time: log_time,
        };
        match writer.write_to_known_channel(&header, &self.buf) {
            Ok(()) => {
                entry.sequence = entry.sequence.wrapping_add(1);
                self.message_count += 1;
                Ok(())
            }
            Err(source) => Err(Error::Mcap {
                path: self.path.clone(),
                action: format!("writing a message on {}", entry.topic),
                source,
            }),
        }
    }

    #[cold]
    fn auto_flush(&mut self, log_time: u64) -> Result<()> {
        let Some(interval) = self.flush_interval_ns else {
            self.next_flush_ns = u64::MAX;
            return Ok(());
        };
        self.flush()?;
        // The next multiple of the interval after this message.
        self.next_flush_ns = (log_time / interval).saturating_add(1).saturating_mul(interval);
        Ok(())
    }

    fn schema_of<T: JsonSchema + ?Sized>(&self, topic: &str) -> Result<(String, Cow<'static, [u8]>)> {
        let name = T::schema_name().into_owned();
        if let Some(text) = foxglove::well_known_schema(&name) {
            return Ok((name, Cow::Borrowed(text.as_bytes())));
        }
        let schema = SchemaGenerator::default().into_root_schema_for::<T>();
        match schema.get("type") {
            None => {}
            Some(serde_json::Value::String(kind)) if kind == "object" => {}
            Some(other) => {
                return Err(Error::NotAnObject {
                    path: self.path.clone(),
                    topic: topic.to_owned(),
                    schema: name,
                    found: other.to_string(),
                })
            }
        }
        let data = serde_json::to_vec(&schema).map_err(|source| Error::Schema {
            path: self.path.clone(),
            topic: topic.to_owned(),
            schema: name.clone(),
            source,
        })?;
        Ok((name, Cow::Owned(data)))
    }

    fn register(&mut self, topic: &str, name: String, data: Cow<'static, [u8]>) -> Result<(u32, u16)> {
        if let Some(&slot) = self.topics.get(topic) {
            let entry = &self.slots[slot as usize];
            let existing = &self.schemas[entry.schema];
            if existing.name == name && existing.data == data {
                return Ok((slot, entry.id));
            }
            let existing = if existing.name == name {
                format!("{name} (with different content)")
            } else {
                existing.name.clone()
            };
            return Err(Error::TopicConflict {
                path: self.path.clone(),
                topic: topic.to_owned(),
                existing,
                requested: name,
            });
        }
        let slot = u32::try_from(self.slots.len()).map_err(|_| Error::InvalidOption {
            path: self.path.clone(),
            option: "channel",
            reason: "too many channels".into(),
        })?;
        let writer = open_writer(&self.state, &mut self.writer, &self.path)?;
        let schema = match self.schemas.iter().position(|s| s.name == name && s.data == data) {
            Some(index) => index,
            None => {
                let id = writer
                    .add_schema(&name, SCHEMA_ENCODING, &data)
                    .map_err(|source| Error::Mcap {
                        path: self.path.clone(),
                        action: format!("adding schema {name} for {topic}"),
                        source,
                    })?;
                self.schemas.push(SchemaEntry { name, data, id });
                self.schemas.len() - 1
            }
        };
        let id = writer
            .add_channel(self.schemas[schema].id, topic, MESSAGE_ENCODING, &BTreeMap::new())
            .map_err(|source| Error::Mcap {
                path: self.path.clone(),
                action: format!("adding channel {topic}"),
                source,
            })?;
        self.slots.push(Slot {
            id,
            sequence: 0,
            topic: topic.to_owned(),
            schema,
        });
        self.topics.insert(topic.to_owned(), slot);
        Ok((slot, id))
    }
}

impl<W: Write> fmt::Debug for Recorder<W> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Recorder")
            .field("path", &self.path)
            .field("channels", &self.slots.len())
            .field("messages", &self.message_count)
            .field("finished", &self.is_finished())
            .finish_non_exhaustive()
    }
}

impl<W: Write> Drop for Recorder<W> {
    /// Finishes the file if [`finish`](Recorder::finish) was not called, also while
    /// unwinding from a panic. Errors are logged (`log::error!`), never raised.
    fn drop(&mut self) {
        if matches!(self.state, State::Open) {
            if let Err(error) = self.finish() {
                log::error!("{error}");
            }
        }
    }
}

/// The MCAP writer if the recording is open; a free function so callers can keep borrowing
/// the recorder's other fields.
#[inline]
fn open_writer<'a, W: Write>(
    state: &State,
    writer: &'a mut Option<mcap::Writer<NoSeek<W>>>,
    path: &Path,
) -> Result<&'a mut mcap::Writer<NoSeek<W>>> {
    match (state, writer.as_mut()) {
        (State::Open, Some(writer)) => Ok(writer),
        (State::FinishFailed(reason), _) => Err(Error::FinishFailed {
            path: path.to_path_buf(),
            reason: reason.clone(),
        }),
        _ => Err(Error::Finished {
            path: path.to_path_buf(),
        }),
    }
}

/// Checks the options; returns the flush interval in nanoseconds.
fn validate(options: &RecorderOptions, path: &Path) -> Result<Option<u64>> {
    if options.chunk_size == 0 {
        return Err(Error::InvalidOption {
            path: path.to_path_buf(),
            option: "chunk_size",
            reason: "must be at least one byte".into(),
        });
    }
    match options.flush_interval {
        None => Ok(None),
        Some(interval) => match seconds_to_nanos(interval) {
            Some(ns) if ns > 0 => Ok(Some(ns)),
            _ => Err(Error::InvalidOption {
                path: path.to_path_buf(),
                option: "flush_interval",
                reason: format!("{interval} s is not a positive, finite interval"),
            }),
        },
    }
}

fn mcap_write_options(options: &RecorderOptions) -> WriteOptions {
    #[allow(unused_variables)]
    let (compression, level) = match options.compression {
        Compression::None => (None, 0),
        #[cfg(feature = "lz4")]
        Compression::Lz4 => (Some(mcap::Compression::Lz4), 0),
        #[cfg(feature = "zstd")]
        Compression::Zstd { level } => (Some(mcap::Compression::Zstd), level),
    };
    let write_options = WriteOptions::new()
        .compression(compression)
        .chunk_size(Some(options.chunk_size))
        .library(LIBRARY)
        .profile(options.profile.clone())
        // Buffer each chunk in memory and write it whole when it is complete: the file never
        // holds a half-written chunk with a placeholder header, and no seeking is needed.
        .disable_seeking(true);
    #[cfg(any(feature = "lz4", feature = "zstd"))]
    let write_options = write_options.compression_level(level);
    // Single-threaded zstd: deterministic output, and no worker threads competing with the
    // simulation.
    #[cfg(feature = "zstd")]
    let write_options = write_options.compression_threads(0);
    write_options
}
