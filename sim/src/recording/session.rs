//! A recording in progress: it serialises each step's messages on the simulation thread and
//! hands them in batches to the writer thread.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::thread::JoinHandle;

use pathsnap_models::urdf::{frames, iiwa14_urdf};
use pathsnap_models::{Data, RobotModel};
use pathsnap_recorder::foxglove::LogLevel;
use pathsnap_recorder::{Recorder, RecorderOptions};
use serde::Serialize;

use super::scene;
use super::view::{Precision, RecordOptions, Scene, StepView};
use super::writer::{Entry, Item, Slot, Writer, WriterError};
use crate::compact::Wire;
use crate::error::SimError;
use crate::messages::SetupMsg;

/// A recording in progress (see the module documentation).
pub struct Recording {
    tx: Option<SyncSender<Item>>,
    /// Emptied batches coming back from the writer.
    recycled: Receiver<Vec<Entry>>,
    /// The batch being filled and how many of its entries are in use.
    batch: Vec<Entry>,
    used: usize,
    thread: Option<JoinHandle<Result<u64, WriterError>>>,
    path: PathBuf,
    precision: Precision,
    model: RobotModel<7>,
    data: Data<7>,
    steps: u64,
    every: u64,
    /// The static scene, serialised once, and when it is due again [s].
    static_json: Vec<u8>,
    next_static: f64,
}

/// Name of the URDF attachment (the output of `pathsnap urdf` for the run's robot and tool).
pub const URDF_ATTACHMENT: &str = "robot.urdf";

/// Batches in flight between the threads (the writer drains the queue on close, so nothing
/// simulated is lost), and messages per batch (about 50 ms of simulation).
const QUEUE: usize = 64;
const BATCH: usize = 500;
/// TF every 10th step (100 Hz at 1 ms), force arrows every 20th (50 Hz).
const TF_EVERY: u64 = 10;
const ARROWS_EVERY: u64 = 20;
/// The static scene (paths, panels, robot geometry) is republished every second of
/// simulation, so that any window of a recording (and a live viewer that connects late) has it.
const STATIC_EVERY_S: f64 = 1.0;

pub(super) fn ser_into<T: Serialize>(buf: &mut Vec<u8>, msg: T, precision: Precision) -> Result<(), SimError> {
    buf.clear();
    serde_json::to_writer(
        &mut *buf,
        &Wire {
            msg,
            compact: precision == Precision::Compact,
        },
    )
    .map_err(|e| SimError::Record(format!("serialising a message: {e}")))
}

impl Recording {
    /// Creates the MCAP file and starts the writer thread; writes `/setup`, the robot's URDF
    /// (attachment `robot.urdf` and metadata `robot`) and prepares the static scene.
    pub fn start(
        path: &Path,
        model: RobotModel<7>,
        setup: SetupMsg,
        scene: Scene,
        script: Option<(&str, &str)>,
        options: RecordOptions,
    ) -> Result<Self, SimError> {
        let RecordOptions { precision, every, live } = options;
        let every = every.max(1);
        if every > 1000 {
            return Err(SimError::invalid("record_every", every, "1 ..= 1000 steps"));
        }
        let mut rec =
            Recorder::create(path, RecorderOptions::default()).map_err(|e| SimError::Record(e.to_string()))?;
        let err = |e: pathsnap_recorder::Error| SimError::Record(e.to_string());
        rec.metadata(
            "scenario",
            [
                ("name", setup.scenario.clone()),
                ("seed", setup.seed.to_string()),
                ("version", env!("CARGO_PKG_VERSION").to_string()),
            ],
        )
        .map_err(err)?;
        let urdf = iiwa14_urdf(&model);
        rec.metadata(
            "robot",
            [
                ("name", model.name().to_string()),
                ("tool", model.tool().name.clone()),
                ("urdf_attachment", URDF_ATTACHMENT.to_string()),
                ("root_frame", frames::WORLD.to_string()),
                ("tcp_frame", frames::TCP.to_string()),
            ],
        )
        .map_err(err)?;
        if let Some((name, text)) = script {
            rec.attach(0.0, name, "text/plain", text.as_bytes()).map_err(err)?;
        }
        rec.attach(0.0, URDF_ATTACHMENT, "application/xml", urdf.as_bytes())
            .map_err(err)?;
        let data = Data::new(&model);
        let mut static_json = Vec::new();
        ser_into(&mut static_json, scene::static_scene(&model, &scene), precision)?;
        let mut writer = Writer::new(rec, live).map_err(err)?;
        writer.setup(&setup).map_err(err)?;
        let (tx, rx) = sync_channel(QUEUE);
        let (back_tx, back_rx) = sync_channel(QUEUE + 2);
        let thread = std::thread::Builder::new()
            .name("mcap-writer".into())
            .spawn(move || writer.run(rx, back_tx))
            .map_err(|e| SimError::Record(format!("starting the writer thread: {e}")))?;
        Ok(Self {
            tx: Some(tx),
            recycled: back_rx,
            batch: Vec::with_capacity(BATCH + 16),
            used: 0,
            thread: Some(thread),
            path: path.to_path_buf(),
            precision,
            model,
            data,
            steps: 0,
            every,
            static_json,
            next_static: 0.0,
        })
    }

    /// The MCAP file written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    pub(super) fn push<T: Serialize>(&mut self, slot: Slot, t: f64, msg: T) -> Result<(), SimError> {
        if self.used == self.batch.len() {
            self.batch.push((slot, t, Vec::with_capacity(1024)));
        }
        let e = &mut self.batch[self.used];
        (e.0, e.1) = (slot, t);
        ser_into(&mut e.2, msg, self.precision)?;
        self.used += 1;
        Ok(())
    }

    fn push_raw(&mut self, slot: Slot, t: f64, raw: &[u8]) {
        if self.used == self.batch.len() {
            self.batch.push((slot, t, Vec::with_capacity(raw.len())));
        }
        let e = &mut self.batch[self.used];
        (e.0, e.1) = (slot, t);
        e.2.clear();
        e.2.extend_from_slice(raw);
        self.used += 1;
    }

    fn send_batch(&mut self) -> Result<(), SimError> {
        if self.used == 0 {
            return Ok(());
        }
        let next = self
            .recycled
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(BATCH + 16));
        let batch = std::mem::replace(&mut self.batch, next);
        let used = std::mem::replace(&mut self.used, 0);
        self.send(Item::Messages(batch, used))
    }

    /// Records one step.
    pub fn step(&mut self, v: &StepView) -> Result<(), SimError> {
        let k = self.steps;
        self.steps += 1;
        if k % self.every != 0 {
            return Ok(());
        }
        if v.t >= self.next_static - 1e-9 {
            let raw = std::mem::take(&mut self.static_json);
            self.push_raw(Slot::Static, v.t, &raw);
            self.static_json = raw;
            self.next_static += STATIC_EVERY_S;
        }
        self.step_messages(v)?;
        if k % TF_EVERY == 0 {
            let tf = scene::frame_transforms(&self.model, &mut self.data, v);
            self.push(Slot::Tf, v.t, tf)?;
        }
        if k % ARROWS_EVERY == 0 {
            self.push(Slot::Scene, v.t, scene::arrows(v))?;
        }
        if self.used >= BATCH {
            self.send_batch()?;
        }
        Ok(())
    }

    /// Queues a `/log` message.
    pub fn log(&mut self, t: f64, level: LogLevel, name: &'static str, message: String) -> Result<(), SimError> {
        // Keep the order: the steps before the event first.
        self.send_batch()?;
        self.send(Item::Log {
            t,
            level,
            name,
            message,
        })
    }

    fn send(&mut self, item: Item) -> Result<(), SimError> {
        let Some(tx) = &self.tx else {
            return Err(SimError::Record("the recording is finished".into()));
        };
        if tx.send(item).is_err() {
            // The writer stopped: report its error.
            return Err(SimError::Record(
                self.join()
                    .err()
                    .map_or_else(|| "writer stopped".to_string(), |e| e.to_string()),
            ));
        }
        Ok(())
    }

    fn join(&mut self) -> Result<u64, WriterError> {
        if self.used > 0 {
            if let Some(tx) = &self.tx {
                let batch = std::mem::take(&mut self.batch);
                let used = std::mem::replace(&mut self.used, 0);
                // A closed writer reports its error below.
                let _ = tx.send(Item::Messages(batch, used));
            }
        }
        self.tx = None;
        match self.thread.take() {
            None => Ok(0),
            Some(h) => match h.join() {
                Ok(r) => r,
                Err(_) => Err(WriterError::Panicked),
            },
        }
    }

    /// Sends what is queued, waits for the writer to finish the file; returns the message count.
    pub fn finish(mut self) -> Result<u64, SimError> {
        self.join().map_err(|e| SimError::Record(e.to_string()))
    }
}

impl Drop for Recording {
    fn drop(&mut self) {
        if let Err(e) = self.join() {
            log::error!("MCAP recording {}: {e}", self.path.display());
        }
    }
}
