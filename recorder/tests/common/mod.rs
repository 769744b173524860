//! Helpers shared by the integration tests.
#![allow(dead_code, clippy::unwrap_used)]

use std::collections::BTreeMap;

use mcap::{read::ChunkFlattener, records::Record, McapError};

/// One message as read back.
#[derive(Debug, Clone, PartialEq)]
pub struct Read {
    pub topic: String,
    pub schema_name: String,
    pub schema_encoding: String,
    pub message_encoding: String,
    pub sequence: u32,
    pub log_time: u64,
    pub publish_time: u64,
    pub data: Vec<u8>,
}

impl Read {
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_slice(&self.data).unwrap()
    }
}

/// Reads messages with `mcap::MessageStream` until the end or the first error.
pub fn stream(bytes: &[u8]) -> (Vec<Read>, Option<McapError>) {
    let mut out = Vec::new();
    let stream = match mcap::MessageStream::new(bytes) {
        Ok(stream) => stream,
        Err(error) => return (out, Some(error)),
    };
    for message in stream {
        match message {
            Ok(m) => out.push(Read::of(m)),
            Err(error) => return (out, Some(error)),
        }
    }
    (out, None)
}

impl Read {
    /// What a read message carries.
    fn of(m: mcap::Message<'_>) -> Read {
        let schema = m.channel.schema.as_ref();
        Read {
            topic: m.channel.topic.clone(),
            schema_name: schema.map(|s| s.name.clone()).unwrap_or_default(),
            schema_encoding: schema.map(|s| s.encoding.clone()).unwrap_or_default(),
            message_encoding: m.channel.message_encoding.clone(),
            sequence: m.sequence,
            log_time: m.log_time,
            publish_time: m.publish_time,
            data: m.data.into_owned(),
        }
    }
}

/// Reads messages from any `Read` with the incremental `mcap::io::MessageReader`.
pub fn stream_reader(source: impl std::io::Read) -> (Vec<Read>, Option<McapError>) {
    let mut out = Vec::new();
    for message in mcap::io::MessageReader::new(source) {
        match message {
            Ok(m) => out.push(Read::of(m)),
            Err(error) => return (out, Some(error)),
        }
    }
    (out, None)
}

/// Reads all messages of a complete file, failing on any error.
pub fn read_all(bytes: &[u8]) -> Vec<Read> {
    let (messages, error) = stream(bytes);
    assert!(error.is_none(), "unexpected read error: {error:?}");
    messages
}

/// Counts of the record kinds in the data section (inside chunks too), up to DataEnd.
#[derive(Debug, Default)]
pub struct DataSection {
    pub header_library: String,
    pub header_profile: String,
    pub schemas: Vec<(u16, String, String)>,
    pub channels: Vec<(u16, String, u16)>,
    pub messages: usize,
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    pub attachments: Vec<(String, String, u64, Vec<u8>)>,
    pub saw_data_end: bool,
}

pub fn data_section(bytes: &[u8]) -> DataSection {
    let mut section = DataSection::default();
    for record in ChunkFlattener::new(bytes).unwrap() {
        match record.unwrap() {
            Record::Header(h) => {
                section.header_library = h.library;
                section.header_profile = h.profile;
            }
            Record::Schema { header, .. } => section.schemas.push((header.id, header.name, header.encoding)),
            Record::Channel(c) => section.channels.push((c.id, c.topic, c.schema_id)),
            Record::Message { .. } => section.messages += 1,
            Record::Metadata(m) => section.metadata.push((m.name, m.metadata)),
            Record::Attachment { header, data, .. } => {
                section
                    .attachments
                    .push((header.name, header.media_type, header.log_time, data.into_owned()))
            }
            Record::DataEnd(_) => {
                section.saw_data_end = true;
                break;
            }
            _ => {}
        }
    }
    section
}
