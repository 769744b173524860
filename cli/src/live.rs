//! `pathsnap run --live`: the run streamed over the Foxglove WebSocket protocol while it
//! simulates, with the official Foxglove SDK's server.
//!
//! Every channel of the recording is advertised with the same topic, schema name, schema
//! encoding (`jsonschema`) and message encoding (`json`) as in `run.mcap`, and every recorded
//! message is logged on it with its simulation time as log time (nanoseconds from 0). The
//! messages reach the sink on the recording's writer thread in file order (in batches of about
//! 40 ms of simulation). The pace (`--speed`) is kept on the simulation thread, after each
//! control step, so the run itself goes at the requested multiple of real time (Ctrl-C stops
//! it there and then) and the recording is unchanged.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use foxglove::websocket::{ChannelView, Client, ServerListener};
use foxglove::{Context, PartialMetadata, RawChannel, Schema, WebSocketServerHandle};
use pathsnap_sim::recording::LiveSink;

/// How long the first message waits for the first client's subscriptions to settle
/// (`--wait-for-client`): a subscribe request names all channels at once, the server reports
/// them one by one.
const SUBSCRIBE_SETTLE: Duration = Duration::from_millis(250);
/// Pacing sleeps only when the stream is at least this far ahead of the clock.
const PACE_SLACK: Duration = Duration::from_millis(2);

/// Subscriptions seen by the server, for `--wait-for-client`.
#[derive(Default)]
struct Subscriptions {
    count: AtomicUsize,
    last: Mutex<Option<Instant>>,
}

impl ServerListener for Listener {
    fn on_subscribe(&self, _client: Client, _channel: ChannelView) {
        self.0.count.fetch_add(1, Ordering::SeqCst);
        if let Ok(mut last) = self.0.last.lock() {
            *last = Some(Instant::now());
        }
    }
}

struct Listener(Arc<Subscriptions>);

/// A running Foxglove WebSocket server of its own context (nothing else logs to it).
pub struct LiveServer {
    handle: Option<WebSocketServerHandle>,
    context: Arc<Context>,
    subscriptions: Arc<Subscriptions>,
    url: String,
}

impl LiveServer {
    /// Starts the server on `host:port` (`port` 0: any free port).
    pub fn start(host: &str, port: u16) -> Result<Self, String> {
        let context = Context::new();
        let subscriptions = Arc::new(Subscriptions::default());
        let handle = context
            .websocket_server()
            .name(format!("pathsnap {}", env!("CARGO_PKG_VERSION")))
            .bind(host, port)
            .listener(Arc::new(Listener(subscriptions.clone())))
            .start_blocking()
            .map_err(|e| format!("--live: cannot serve the Foxglove WebSocket on {host}:{port}: {e}"))?;
        let url = format!("ws://{host}:{}", handle.port());
        Ok(Self {
            handle: Some(handle),
            context,
            subscriptions,
            url,
        })
    }

    /// `ws://HOST:PORT` (with the port actually bound).
    pub fn url(&self) -> &str {
        &self.url
    }

    /// The sink for the recording. With `wait_for_subscription` the first message (sent when
    /// the recording starts, before the first step) waits until a client has subscribed (or
    /// `interrupt` is set).
    ///
    /// Waiting there, after the recording has registered every channel, rather than before the
    /// run means a client that connects gets all channels in its first advertisement. (The
    /// SDK queues an advertisement before it records the channel as advertised to that
    /// client, so a subscription that races a channel added while the client is connected can
    /// be refused as "Unknown channel ID".)
    pub fn sink(&self, wait_for_subscription: bool, interrupt: Arc<AtomicBool>) -> Box<dyn LiveSink> {
        Box::new(FoxgloveSink {
            context: self.context.clone(),
            channels: Vec::new(),
            wait: wait_for_subscription.then(|| self.subscriptions.clone()),
            interrupt,
        })
    }

    /// Closes the connections and stops the server.
    pub fn stop(mut self) {
        if let Some(handle) = self.handle.take() {
            handle.stop().wait_blocking();
        }
    }
}

struct FoxgloveSink {
    context: Arc<Context>,
    /// By the id handed out in [`LiveSink::channel`]; `None`: the SDK refused the channel.
    channels: Vec<Option<Arc<RawChannel>>>,
    wait: Option<Arc<Subscriptions>>,
    interrupt: Arc<AtomicBool>,
}

impl FoxgloveSink {
    fn wait_for_subscriptions(&self, subs: &Subscriptions) {
        crate::out::errln!("live view: waiting for a client to subscribe");
        while !self.interrupt.load(Ordering::Relaxed) {
            let settled = subs.count.load(Ordering::SeqCst) > 0
                && subs
                    .last
                    .lock()
                    .ok()
                    .and_then(|l| *l)
                    .is_some_and(|l| l.elapsed() >= SUBSCRIBE_SETTLE);
            if settled {
                return;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

/// Keeps a run at `speed` x real time: called after every control step with the simulated
/// time, it sleeps while the simulation is ahead of the wall clock (started at the first call).
/// No pace once `interrupt` is set.
pub struct Pacer {
    speed: f64,
    clock: Option<(Instant, f64)>,
    interrupt: Arc<AtomicBool>,
}

impl Pacer {
    pub fn new(speed: f64, interrupt: Arc<AtomicBool>) -> Self {
        Self {
            speed,
            clock: None,
            interrupt,
        }
    }

    /// Waits until simulation time `t` is due.
    pub fn pace(&mut self, t: f64) {
        if self.speed <= 0.0 || self.interrupt.load(Ordering::Relaxed) {
            return;
        }
        let (wall0, t0) = *self.clock.get_or_insert((Instant::now(), t));
        let ahead = (t - t0) / self.speed;
        if !(ahead.is_finite() && ahead > 0.0) {
            return;
        }
        let due = wall0 + Duration::from_secs_f64(ahead);
        let now = Instant::now();
        if due > now + PACE_SLACK {
            std::thread::sleep(due - now);
        }
    }
}

impl LiveSink for FoxgloveSink {
    fn channel(&mut self, topic: &str, schema_name: &str, schema: &[u8]) -> usize {
        let channel = self
            .context
            .channel_builder(topic)
            .message_encoding("json")
            .schema(Schema::new(schema_name, "jsonschema", schema.to_vec()))
            .build_raw();
        let channel = match channel {
            Ok(c) => Some(c),
            Err(e) => {
                crate::out::errln!("warning: --live: channel {topic} is not streamed: {e}");
                None
            }
        };
        self.channels.push(channel);
        self.channels.len() - 1
    }

    fn message(&mut self, channel: usize, t: f64, json: &[u8]) {
        if let Some(subs) = self.wait.take() {
            self.wait_for_subscriptions(&subs);
        }
        if let Some(Some(ch)) = self.channels.get(channel) {
            let log_time = sim_nanos(t);
            ch.log_with_meta(
                json,
                PartialMetadata {
                    log_time: Some(log_time),
                },
            );
        }
    }
}

/// Simulation time as MCAP/Foxglove nanoseconds, as the recording writes it.
fn sim_nanos(t: f64) -> u64 {
    if t.is_finite() && t > 0.0 {
        (t * 1e9).round() as u64
    } else {
        0
    }
}
