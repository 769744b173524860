//! MCAP recording on a second thread.
//!
//! The simulation thread turns each control step into the messages of [`crate::messages`]
//! (every step), Foxglove `FrameTransforms` of the links (every 10th step) and force-arrow
//! `SceneUpdate`s (every 20th step), serialises them to JSON ([`crate::compact`] precision by
//! default) and hands them over in batches through a bounded channel; the writer thread only
//! frames, compresses and writes them. This splits the work about evenly between two cores.
//! The channel keeps the order and the writer thread is the only one touching the file, so the
//! bytes are those a single-threaded writer would produce: deterministic.
//!
//! Failure behaviour: dropping a [`Recording`] (after an error, a panic or Ctrl-C) sends the
//! last batch and closes the channel; the writer thread writes everything it received and
//! finishes the file (summary and footer), so the MCAP holds every step simulated.

mod scene;
mod session;
mod step;
mod view;
mod writer;

pub use session::{Recording, URDF_ATTACHMENT};
pub use view::{LiveSink, Precision, RecordOptions, Scene, StepView};
