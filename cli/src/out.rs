//! Printing that survives a closed pipe: `pathsnap model ... | head -1` or `pathsnap run ... |
//! head` must not panic ("failed printing to stdout") when the reader goes away. Once stdout
//! is closed (EPIPE) every further line is dropped quietly and the command finishes its work
//! (a run still writes its recording and summary) with its normal exit code. Other write errors
//! on stdout (a full disk behind a redirect) are reported once on stderr. Writing to stderr
//! never fails loudly.

use std::fmt;
use std::io::{self, Write};
use std::sync::atomic::{AtomicBool, Ordering};

static STDOUT_GONE: AtomicBool = AtomicBool::new(false);

/// Writes formatted text to stdout (see the module docs).
pub fn stdout(args: fmt::Arguments<'_>) {
    if STDOUT_GONE.load(Ordering::Relaxed) {
        return;
    }
    let mut out = io::stdout().lock();
    if let Err(e) = out.write_fmt(args).and_then(|()| out.flush()) {
        STDOUT_GONE.store(true, Ordering::Relaxed);
        if e.kind() != io::ErrorKind::BrokenPipe {
            stderr(format_args!(
                "warning: cannot write to stdout ({e}); further output is dropped\n"
            ));
        }
    }
}

/// Writes formatted text to stderr, ignoring errors (there is nowhere left to report them).
pub fn stderr(args: fmt::Arguments<'_>) {
    let mut err = io::stderr().lock();
    let _ = err.write_fmt(args);
}

/// `println!` that survives a closed stdout.
macro_rules! outln {
    () => { $crate::out::stdout(format_args!("\n")) };
    ($($arg:tt)*) => { $crate::out::stdout(format_args!("{}\n", format_args!($($arg)*))) };
}

/// `eprintln!` that never panics.
macro_rules! errln {
    ($($arg:tt)*) => { $crate::out::stderr(format_args!("{}\n", format_args!($($arg)*))) };
}

pub(crate) use {errln, outln};
