//! A model that runs on a thread of its own (e.g. a script engine that is not `Send`): the
//! thread sends its results through a bounded channel, so it runs at most that many messages
//! ahead of the FMU; a panic on it is caught there and becomes its last message; stopping
//! drops the receiver (the thread's next send fails, which should end it) and joins it.
//!
//! A [`Stream`] is such a thread that sends one value per step and then how it ended, read
//! one message ahead: a step is known to be the last when it is taken (a model that reports
//! "done" with its last outputs).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::thread::JoinHandle;

use crate::FmuError;

/// A worker thread and the receiving end of its channel.
#[derive(Debug)]
pub struct Worker<T: Send + 'static> {
    /// `None` once stopped.
    rx: Option<Receiver<T>>,
    handle: Option<JoinHandle<()>>,
}

impl<T: Send + 'static> Worker<T> {
    /// Starts the thread `name` running `body`, which sends through a channel holding up to
    /// `capacity` unread messages and returns its last message; a panic in `body` sends
    /// `panicked(the panic's message)` instead.
    pub fn spawn(
        name: &str,
        capacity: usize,
        body: impl FnOnce(SyncSender<T>) -> T + Send + 'static,
        panicked: impl FnOnce(String) -> T + Send + 'static,
    ) -> Result<Worker<T>, FmuError> {
        let (tx, rx) = mpsc::sync_channel::<T>(capacity);
        let handle = std::thread::Builder::new()
            .name(name.to_string())
            .spawn(move || {
                let body_tx = tx.clone();
                let last = match catch_unwind(AssertUnwindSafe(move || body(body_tx))) {
                    Ok(m) => m,
                    Err(p) => panicked(crate::adapter::panic_message(p.as_ref())),
                };
                let _ = tx.send(last);
            })
            .map_err(|e| FmuError::new(format!("cannot start the worker thread {name}: {e}")))?;
        Ok(Worker {
            rx: Some(rx),
            handle: Some(handle),
        })
    }

    /// The next message, waiting for it; `None` once stopped or if the thread has ended and
    /// every message was read.
    pub fn recv(&self) -> Option<T> {
        self.rx.as_ref().and_then(|rx| rx.recv().ok())
    }

    /// Stops the thread (its next send fails) and joins it.
    pub fn stop(&mut self) {
        self.rx = None;
        if let Some(h) = self.handle.take() {
            // Panics were caught on the thread; a join error cannot carry anything new.
            let _ = h.join();
        }
    }
}

impl<T: Send + 'static> Drop for Worker<T> {
    fn drop(&mut self) {
        self.stop();
    }
}

/// What a [`Stream`]'s thread sends: a value per step, then how it ended.
#[derive(Debug)]
pub enum Streamed<S, E> {
    /// One step's value.
    Step(S),
    /// The end (the thread's last message).
    End(E),
}

/// The next message of a [`Stream`].
#[derive(Debug, PartialEq)]
pub enum Next<S, E> {
    /// A step's value, and the end if the step is the last.
    Step(S, Option<E>),
    /// The end, after the last step (again at each later call).
    End(E),
}

/// A worker thread streaming steps, read one message ahead (see the [module docs](self)).
#[derive(Debug)]
pub struct Stream<S: Send + 'static, E: Send + 'static> {
    worker: Worker<Streamed<S, E>>,
    ahead: Option<Streamed<S, E>>,
    /// The end once the thread has ended without one (after [`Stream::stop`], or a bug).
    lost: fn() -> E,
}

impl<S: Send + 'static, E: Clone + Send + 'static> Stream<S, E> {
    /// Starts the thread `name` running `body`, which sends its steps through a channel
    /// holding up to `capacity` unread messages and returns its end; a panic in `body` ends
    /// the stream with `panicked(the panic's message)`, a thread gone without an end with
    /// `lost()`.
    pub fn spawn(
        name: &str,
        capacity: usize,
        body: impl FnOnce(SyncSender<Streamed<S, E>>) -> E + Send + 'static,
        panicked: fn(String) -> E,
        lost: fn() -> E,
    ) -> Result<Self, FmuError> {
        let body = move |tx| Streamed::End(body(tx));
        let worker = Worker::spawn(name, capacity, body, move |m| Streamed::End(panicked(m)))?;
        Ok(Stream {
            worker,
            ahead: None,
            lost,
        })
    }

    fn recv(&self) -> Streamed<S, E> {
        self.worker.recv().unwrap_or_else(|| Streamed::End((self.lost)()))
    }

    /// The next step, waiting for it and for the message after it; or the end.
    pub fn take(&mut self) -> Next<S, E> {
        match self.ahead.take().unwrap_or_else(|| self.recv()) {
            Streamed::Step(s) => {
                let after = self.recv();
                let last = match &after {
                    Streamed::End(e) => Some(e.clone()),
                    Streamed::Step(_) => None,
                };
                self.ahead = Some(after);
                Next::Step(s, last)
            }
            Streamed::End(e) => {
                self.ahead = Some(Streamed::End(e.clone()));
                Next::End(e)
            }
        }
    }

    /// Stops the thread and joins it ([`Worker::stop`]).
    pub fn stop(&mut self) {
        self.worker.stop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_messages_arrive_in_order_then_the_last_and_a_panic_is_the_last() {
        let w = Worker::spawn(
            "counting",
            2,
            |tx| {
                for k in 0..5 {
                    tx.send(k).expect("the receiver is there");
                }
                99
            },
            |_| -1,
        )
        .expect("spawn");
        let got: Vec<i32> = std::iter::from_fn(|| w.recv()).collect();
        assert_eq!(got, vec![0, 1, 2, 3, 4, 99]);
        let w = Worker::<String>::spawn("panicking", 1, |_| panic!("boom {}", 7), |m| format!("panicked: {m}"))
            .expect("spawn");
        assert_eq!(w.recv().as_deref(), Some("panicked: boom 7"));
        assert_eq!(w.recv(), None, "the thread has ended");
    }

    #[test]
    fn stop_ends_a_sender_blocked_on_a_full_channel() {
        let (done_tx, done_rx) = mpsc::channel();
        let mut w = Worker::spawn(
            "blocked",
            1,
            move |tx| {
                let mut sent = 0;
                while tx.send(sent).is_ok() {
                    sent += 1;
                }
                let _ = done_tx.send(sent);
                sent
            },
            |_| -1,
        )
        .expect("spawn");
        assert_eq!(w.recv(), Some(0));
        w.stop();
        let sent = done_rx.recv().expect("the body ended after stop");
        assert!(
            (1..=3).contains(&sent),
            "at most the channel's capacity beyond what was read: {sent}"
        );
        assert_eq!(w.recv(), None, "stopped");
    }

    #[test]
    fn a_stream_tells_the_last_step_when_it_is_taken() {
        let body = |tx: SyncSender<Streamed<i32, String>>| {
            for k in 0..3 {
                tx.send(Streamed::Step(k)).expect("the receiver is there");
            }
            "done".to_string()
        };
        let mut s = Stream::spawn("streaming", 1, body, |m| m, || "lost".to_string()).expect("spawn");
        assert_eq!(s.take(), Next::Step(0, None));
        assert_eq!(s.take(), Next::Step(1, None));
        assert_eq!(s.take(), Next::Step(2, Some("done".to_string())));
        assert_eq!(s.take(), Next::End("done".to_string()));
        assert_eq!(s.take(), Next::End("done".to_string()), "the end stays");
        // A panic after a step ends the stream there; a stopped stream has lost its end.
        let body = |tx: SyncSender<Streamed<i32, String>>| -> String {
            let _ = tx.send(Streamed::Step(7));
            panic!("boom")
        };
        let panicked = |m: String| format!("panicked: {m}");
        let mut s = Stream::spawn("panicking", 4, body, panicked, || "lost".to_string()).expect("spawn");
        assert_eq!(s.take(), Next::Step(7, Some("panicked: boom".to_string())));
        let body = |tx: SyncSender<Streamed<i32, String>>| {
            let mut k = 0;
            while tx.send(Streamed::Step(k)).is_ok() {
                k += 1;
            }
            "stopped".to_string()
        };
        let mut s = Stream::spawn("endless", 2, body, |m| m, || "lost".to_string()).expect("spawn");
        assert_eq!(s.take(), Next::Step(0, None));
        s.stop();
        let lost = Some("lost".to_string());
        assert_eq!(s.take(), Next::Step(1, lost), "the message read ahead, then nothing");
    }
}
