//! The recorder's error type.

use std::path::PathBuf;

/// The MCAP error with the operating system's reason when there is one (mcap's own message
/// for an I/O error leaves it out: "No space left on device" is what the user needs).
fn mcap_cause(e: &mcap::McapError) -> String {
    match e {
        mcap::McapError::Io(io) => format!("{e}: {io}"),
        other => other.to_string(),
    }
}

/// Everything that can go wrong while recording.
///
/// Every variant names the recording (`path`: the file path, or the label given to
/// [`Recorder::new`](crate::Recorder::new) for other writers) and, where there is one, the
/// underlying cause, which is both part of the message and available through
/// [`std::error::Error::source`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The output file could not be created or opened.
    #[error("cannot create recording {}: {source}", path.display())]
    Create {
        /// The file that could not be created.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },

    /// The MCAP writer failed (usually an I/O error underneath).
    #[error("recording {}: MCAP error while {action}: {}", path.display(), mcap_cause(source))]
    Mcap {
        /// The recording.
        path: PathBuf,
        /// What the recorder was doing, e.g. "writing a message on /joint_states".
        action: String,
        /// The MCAP library's error.
        #[source]
        source: mcap::McapError,
    },

    /// An I/O operation outside the MCAP writer failed (e.g. `sync`).
    #[error("recording {}: I/O error while {action}: {source}", path.display())]
    Io {
        /// The recording.
        path: PathBuf,
        /// What the recorder was doing.
        action: &'static str,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },

    /// A message could not be serialised to JSON. The recording itself is unaffected.
    #[error("recording {}: cannot serialise a message for topic {topic}: {source}", path.display())]
    Serialize {
        /// The recording.
        path: PathBuf,
        /// The topic of the message.
        topic: String,
        /// serde_json's error.
        #[source]
        source: serde_json::Error,
    },

    /// A JSON Schema could not be serialised (should not happen for schemars output).
    #[error("recording {}: cannot serialise the JSON Schema {schema} for topic {topic}: {source}", path.display())]
    Schema {
        /// The recording.
        path: PathBuf,
        /// The topic being registered.
        topic: String,
        /// The schema name.
        schema: String,
        /// serde_json's error.
        #[source]
        source: serde_json::Error,
    },

    /// The schema of a type does not describe a JSON object; Foxglove needs every JSON
    /// message to be an object.
    #[error(
        "recording {}: the JSON Schema {schema} for topic {topic} is not an object schema (its type is {found})",
        path.display()
    )]
    NotAnObject {
        /// The recording.
        path: PathBuf,
        /// The topic being registered.
        topic: String,
        /// The schema name.
        schema: String,
        /// The `type` the schema declares.
        found: String,
    },

    /// A simulation time could not be converted to MCAP nanoseconds: it is not finite, or it
    /// rounds to a value below 0 ns or above `u64::MAX` ns.
    #[error(
        "recording {}: invalid time {t} s for {what}: times must be finite and within 0 ..= 18446744073.709551615 s",
        path.display()
    )]
    InvalidTime {
        /// The recording.
        path: PathBuf,
        /// What the time was for (a topic, "an attachment", ...).
        what: String,
        /// The offending time in seconds.
        t: f64,
    },

    /// A topic was registered twice with different schemas.
    #[error(
        "recording {}: topic {topic} is already registered with schema {existing}; cannot register it again with schema {requested}",
        path.display()
    )]
    TopicConflict {
        /// The recording.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// The schema name it already has.
        existing: String,
        /// The schema name that was asked for.
        requested: String,
    },

    /// A [`Channel`](crate::Channel) handle from another recorder was used.
    #[error("recording {}: the channel handle belongs to another recorder", path.display())]
    ForeignChannel {
        /// The recording.
        path: PathBuf,
    },

    /// The recording was already finished; nothing more can be written to it.
    #[error("recording {} is already finished", path.display())]
    Finished {
        /// The recording.
        path: PathBuf,
    },

    /// An earlier [`finish`](crate::Recorder::finish) failed; the file may lack its summary
    /// but is readable by streaming readers up to the last complete chunk.
    #[error("recording {}: finishing failed earlier: {reason}", path.display())]
    FinishFailed {
        /// The recording.
        path: PathBuf,
        /// The message of the first failure.
        reason: String,
    },

    /// An option passed to the recorder is out of range.
    #[error("recording {}: invalid option {option}: {reason}", path.display())]
    InvalidOption {
        /// The recording.
        path: PathBuf,
        /// The option's name.
        option: &'static str,
        /// Why it was refused.
        reason: String,
    },
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
