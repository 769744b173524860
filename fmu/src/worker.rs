//! A model that runs on a thread of its own (e.g. a script engine that is not `Send`): the
//! thread sends its results through a bounded channel, so it runs at most that many messages
//! ahead of the FMU; a panic on it is caught there and becomes its last message; stopping
//! drops the receiver (the thread's next send fails, which should end it) and joins it.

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
        panicked: fn(String) -> T,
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
}
