//! The writer thread of a recording: it frames, compresses and writes the pre-serialised
//! messages it receives, in order, and hands each to the live sink.

use std::marker::PhantomData;
use std::sync::mpsc::{Receiver, SyncSender};

use pathsnap_recorder::foxglove::{FrameTransforms, Log, SceneUpdate, Timestamp};
use pathsnap_recorder::schemars::{JsonSchema, Schema, SchemaGenerator};
use pathsnap_recorder::{Channel, Recorder};
use serde::{Serialize, Serializer};

use pathsnap_recorder::foxglove::LogLevel;

use super::view::LiveSink;
use crate::messages::{
    topics, ControllerMsg, DrillMsg, JointsMsg, OperatorMsg, OrientationSnapMsg, PathsMsg, SetupMsg, SwitchMsg, TcpMsg,
    WrenchesMsg,
};

/// The channels, in a fixed order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Slot {
    Joints,
    Tcp,
    Controller,
    Paths,
    Switch,
    Orientation,
    Wrenches,
    Operator,
    Drill,
    Tf,
    Scene,
    Static,
}

impl Slot {
    pub(super) const ALL: [Slot; 12] = [
        Slot::Joints,
        Slot::Tcp,
        Slot::Controller,
        Slot::Paths,
        Slot::Switch,
        Slot::Orientation,
        Slot::Wrenches,
        Slot::Operator,
        Slot::Drill,
        Slot::Tf,
        Slot::Scene,
        Slot::Static,
    ];
}

/// One message of a batch: channel, time, JSON (the buffers are recycled between the threads
/// so that neither allocates per message, nor frees what the other allocated).
pub(super) type Entry = (Slot, f64, Vec<u8>);

pub(super) enum Item {
    Messages(Vec<Entry>, usize),
    Log {
        t: f64,
        level: LogLevel,
        name: &'static str,
        message: String,
    },
}

/// A pre-serialised message with the JSON Schema of `T`.
pub struct Pre<T> {
    raw: Vec<u8>,
    _t: PhantomData<fn() -> T>,
}

/// serde_json's (feature `raw_value`) marker for a struct whose one field is written verbatim:
/// the protocol of `serde_json::value::RawValue`'s `Serialize`. Used directly because
/// `RawValue::from_string` and `to_raw_value` re-parse the JSON to validate it, which would
/// cost as much as writing it; ours comes straight from serde_json's own serialiser. (Tested:
/// `pre_serialised_messages_are_written_verbatim`.)
const RAW_VALUE_TOKEN: &str = "$serde_json::private::RawValue";

impl<T> Serialize for Pre<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let raw = std::str::from_utf8(&self.raw).map_err(serde::ser::Error::custom)?;
        let mut st = s.serialize_struct(RAW_VALUE_TOKEN, 1)?;
        st.serialize_field(RAW_VALUE_TOKEN, raw)?;
        st.end()
    }
}

impl<T: JsonSchema> JsonSchema for Pre<T> {
    fn inline_schema() -> bool {
        T::inline_schema()
    }
    fn schema_name() -> std::borrow::Cow<'static, str> {
        T::schema_name()
    }
    fn schema_id() -> std::borrow::Cow<'static, str> {
        T::schema_id()
    }
    fn json_schema(generator: &mut SchemaGenerator) -> Schema {
        T::json_schema(generator)
    }
}

struct Channels {
    joints: Channel<Pre<JointsMsg>>,
    tcp: Channel<Pre<TcpMsg>>,
    controller: Channel<Pre<ControllerMsg>>,
    paths: Channel<Pre<PathsMsg>>,
    switch: Channel<Pre<SwitchMsg>>,
    orientation: Channel<Pre<OrientationSnapMsg>>,
    wrenches: Channel<Pre<WrenchesMsg>>,
    operator: Channel<Pre<OperatorMsg>>,
    drill: Channel<Pre<DrillMsg>>,
    tf: Channel<Pre<FrameTransforms>>,
    scene: Channel<Pre<SceneUpdate>>,
    scene_static: Channel<Pre<SceneUpdate>>,
    setup: Channel<SetupMsg>,
    log: Channel<Log>,
}

/// The live sink and its ids of the channels (in [`Slot::ALL`] order, then `/setup`, `/log`).
struct Live {
    sink: Box<dyn LiveSink>,
    ids: [usize; Slot::ALL.len()],
    setup: usize,
    log: usize,
}

pub(super) struct Writer {
    rec: Recorder,
    ch: Channels,
    live: Option<Live>,
    buf: Vec<u8>,
}

impl Writer {
    pub(super) fn new(mut rec: Recorder, sink: Option<Box<dyn LiveSink>>) -> pathsnap_recorder::Result<Self> {
        let ch = Channels {
            setup: rec.channel(topics::SETUP)?,
            joints: rec.channel(topics::JOINTS)?,
            tcp: rec.channel(topics::TCP)?,
            controller: rec.channel(topics::CONTROLLER)?,
            paths: rec.channel(topics::PATHS)?,
            switch: rec.channel(topics::SWITCH)?,
            orientation: rec.channel(topics::ORIENTATION_SNAP)?,
            wrenches: rec.channel(topics::WRENCHES)?,
            operator: rec.channel(topics::OPERATOR)?,
            drill: rec.channel(topics::DRILL)?,
            tf: rec.channel(topics::TF)?,
            scene: rec.channel(topics::SCENE)?,
            scene_static: rec.channel(topics::SCENE_STATIC)?,
            log: rec.channel(pathsnap_recorder::LOG_TOPIC)?,
        };
        let live = sink.map(|mut sink| {
            let mut reg = |info: Option<(&str, &str, &[u8])>| match info {
                Some((topic, name, schema)) => sink.channel(topic, name, schema),
                None => usize::MAX,
            };
            let ids = Slot::ALL.map(|slot| match slot {
                Slot::Joints => reg(rec.channel_info(&ch.joints)),
                Slot::Tcp => reg(rec.channel_info(&ch.tcp)),
                Slot::Controller => reg(rec.channel_info(&ch.controller)),
                Slot::Paths => reg(rec.channel_info(&ch.paths)),
                Slot::Switch => reg(rec.channel_info(&ch.switch)),
                Slot::Orientation => reg(rec.channel_info(&ch.orientation)),
                Slot::Wrenches => reg(rec.channel_info(&ch.wrenches)),
                Slot::Operator => reg(rec.channel_info(&ch.operator)),
                Slot::Drill => reg(rec.channel_info(&ch.drill)),
                Slot::Tf => reg(rec.channel_info(&ch.tf)),
                Slot::Scene => reg(rec.channel_info(&ch.scene)),
                Slot::Static => reg(rec.channel_info(&ch.scene_static)),
            });
            let setup = reg(rec.channel_info(&ch.setup));
            let log = reg(rec.channel_info(&ch.log));
            Live { sink, ids, setup, log }
        });
        Ok(Self {
            rec,
            ch,
            live,
            buf: Vec::new(),
        })
    }

    pub(super) fn setup(&mut self, setup: &SetupMsg) -> pathsnap_recorder::Result<()> {
        self.rec.write(&self.ch.setup, 0.0, setup)?;
        if let Some(live) = &mut self.live {
            if let Ok(json) = serde_json::to_vec(setup) {
                live.sink.message(live.setup, 0.0, &json);
            }
        }
        self.rec.flush()
    }

    pub(super) fn run(mut self, rx: Receiver<Item>, back: SyncSender<Vec<Entry>>) -> Result<u64, WriterError> {
        let result = (|| -> pathsnap_recorder::Result<()> {
            while let Ok(item) = rx.recv() {
                match item {
                    Item::Messages(mut batch, used) => {
                        for e in &mut batch[..used] {
                            let raw = std::mem::take(&mut e.2);
                            e.2 = self.write(e.0, e.1, raw)?;
                        }
                        // Back to the simulation thread for reuse (dropped if it has enough).
                        let _ = back.try_send(batch);
                    }
                    Item::Log {
                        t,
                        level,
                        name,
                        message,
                    } => {
                        self.rec.log(t, level, name, &message)?;
                        if let Some(live) = &mut self.live {
                            let log = Log {
                                timestamp: Timestamp::from_nanos(
                                    pathsnap_recorder::seconds_to_nanos(t).unwrap_or_default(),
                                ),
                                level,
                                message,
                                name: name.into(),
                                file: String::new(),
                                line: 0,
                            };
                            self.buf.clear();
                            if serde_json::to_writer(&mut self.buf, &log).is_ok() {
                                live.sink.message(live.log, t, &self.buf);
                            }
                        }
                    }
                }
            }
            Ok(())
        })();
        // Finish whatever happened (the recorder also finishes on drop).
        let fin = self.rec.finish();
        result?;
        fin?;
        Ok(self.rec.message_count())
    }

    /// Writes one message (and hands it to the live sink); returns its buffer for reuse.
    fn write(&mut self, slot: Slot, t: f64, raw: Vec<u8>) -> pathsnap_recorder::Result<Vec<u8>> {
        macro_rules! put {
            ($ch:ident) => {{
                let pre = Pre { raw, _t: PhantomData };
                self.rec.write(&self.ch.$ch, t, &pre)?;
                pre.raw
            }};
        }
        let raw = match slot {
            Slot::Joints => put!(joints),
            Slot::Tcp => put!(tcp),
            Slot::Controller => put!(controller),
            Slot::Paths => put!(paths),
            Slot::Switch => put!(switch),
            Slot::Orientation => put!(orientation),
            Slot::Wrenches => put!(wrenches),
            Slot::Operator => put!(operator),
            Slot::Drill => put!(drill),
            Slot::Tf => put!(tf),
            Slot::Scene => put!(scene),
            Slot::Static => put!(scene_static),
        };
        if let Some(live) = &mut self.live {
            live.sink.message(live.ids[slot as usize], t, &raw);
        }
        Ok(raw)
    }
}

/// Why the writer thread stopped before the recording was complete.
#[derive(Debug, thiserror::Error)]
pub(super) enum WriterError {
    /// Writing or finishing the MCAP file failed.
    #[error(transparent)]
    Mcap(#[from] pathsnap_recorder::Error),
    /// The writer thread panicked.
    #[error("the writer thread panicked")]
    Panicked,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::TcpMsg;
    use crate::recording::session::ser_into;
    use crate::recording::Precision;

    #[test]
    fn pre_serialised_messages_are_written_verbatim() {
        let mut raw = Vec::new();
        ser_into(
            &mut raw,
            TcpMsg {
                t: 0.5,
                pos: [0.1, 0.2, 0.3],
                quat: [1.0, 0.0, 0.0, 0.0],
                twist: [0.0; 6],
            },
            Precision::Compact,
        )
        .unwrap();
        let pre: Pre<TcpMsg> = Pre {
            raw: raw.clone(),
            _t: PhantomData,
        };
        assert_eq!(serde_json::to_vec(&pre).unwrap(), raw);
        assert_eq!(
            String::from_utf8(raw).unwrap(),
            r#"{"t":0.5,"pos":[0.1,0.2,0.3],"quat":[1.0,0.0,0.0,0.0],"twist":[0.0,0.0,0.0,0.0,0.0,0.0]}"#
        );
        // The recorder registers the message type's own schema.
        assert_eq!(Pre::<TcpMsg>::schema_name(), TcpMsg::schema_name());
    }
}
