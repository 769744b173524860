//! Per-instance logger wrapping the master's `fmi2CallbackLogger`.
//!
//! # Calling convention
//!
//! The FMI logger is variadic and treats `message` as a printf format string. This crate
//! always passes the message **as the format string with no variadic arguments**, after
//! escaping every `%` as `%%` (and dropping interior NUL bytes). A conforming master that
//! runs the string through `vsnprintf` therefore prints the original text; a master that
//! displays the raw argument (fmpy does) shows `%%` for each `%`. We never use the
//! `"%s"` + argument form.
//!
//! # Filtering
//!
//! Every message carries a category. A message is forwarded to the master when
//! * its status is `fmi2Error` or `fmi2Fatal` (errors are **always** logged, whatever
//!   `loggingOn` / `fmi2SetDebugLogging` say), or
//! * its category is enabled, or the `logAll` category is enabled.
//!
//! `fmi2Instantiate(loggingOn = true)` enables all categories, `false` disables all.
//! `fmi2SetDebugLogging(on, 0, NULL)` sets all categories to `on`;
//! `fmi2SetDebugLogging(on, n, cats)` sets just the listed categories to `on` and fails
//! (nothing changed) if one of them is not declared in the model description.
//! If no logger callback was supplied (NULL `functions` or NULL `logger`), nothing is
//! ever called.

use crate::ffi::{fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status};
use std::ffi::CString;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Category for lifecycle events (instantiate, initialization, terminate, reset, state).
pub const LOG_EVENTS: &str = "logEvents";
/// Category tracing every FMI call and its arguments.
pub const LOG_CALLS: &str = "logCalls";
/// Category of `fmi2Warning` messages.
pub const LOG_STATUS_WARNING: &str = "logStatusWarning";
/// Category of `fmi2Discard` messages.
pub const LOG_STATUS_DISCARD: &str = "logStatusDiscard";
/// Category of `fmi2Error` messages (always forwarded).
pub const LOG_STATUS_ERROR: &str = "logStatusError";
/// Category of `fmi2Fatal` messages (always forwarded).
pub const LOG_STATUS_FATAL: &str = "logStatusFatal";
/// Enabling this category forwards every message.
pub const LOG_ALL: &str = "logAll";

/// The categories every FMU built with this crate declares, in this order, followed by
/// the model's own [`crate::ModelInfo::log_categories`].
pub const STANDARD_LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        LOG_EVENTS,
        "Lifecycle events: instantiation, initialization, termination, reset, FMU state",
    ),
    (LOG_CALLS, "Every FMI function call with its arguments"),
    (LOG_STATUS_WARNING, "Messages with status fmi2Warning"),
    (LOG_STATUS_DISCARD, "Messages with status fmi2Discard"),
    (LOG_STATUS_ERROR, "Messages with status fmi2Error (always logged)"),
    (LOG_STATUS_FATAL, "Messages with status fmi2Fatal (always logged)"),
    (LOG_ALL, "All messages of every category"),
];

/// Maximum number of categories (standard + model) an FMU may declare.
pub const MAX_LOG_CATEGORIES: usize = 64;

/// Escapes a message for use as a printf format string: `%` becomes `%%`, NUL bytes are
/// dropped.
pub fn escape_percent(message: &str) -> String {
    let mut out = String::with_capacity(message.len() + 8);
    for ch in message.chars() {
        match ch {
            '%' => out.push_str("%%"),
            '\0' => {}
            c => out.push(c),
        }
    }
    out
}

struct LoggerInner {
    callback: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    instance_name: CString,
    category_names: Vec<String>,
    category_cstrings: Vec<CString>,
    enabled: AtomicU64,
    log_all_bit: u64,
}

// SAFETY: `env` is an opaque token owned by the master that we only hand back to the
// master's own callback; we never dereference it. FMI 2.0 requires the master not to call
// one instance concurrently, and the logger is only invoked from within calls on that
// instance (or from model code running inside them), so sharing the handle between
// threads cannot introduce data races on our side. The enabled mask is atomic.
unsafe impl Send for LoggerInner {}
// SAFETY: see `Send` above; all interior mutability goes through `AtomicU64`.
unsafe impl Sync for LoggerInner {}

/// A log category that the model does not declare (`fmi2SetDebugLogging`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown log category '{name}' (declared: {})", declared.join(", "))]
pub(crate) struct UnknownCategory {
    /// The name given.
    pub name: String,
    /// The categories the model declares.
    pub declared: Vec<String>,
}

/// Cheaply clonable per-instance logger handle. Models may keep a clone (it is `Send`)
/// and log from any trait method. Filtering follows the rules in the module docs.
#[derive(Clone)]
pub struct Logger {
    inner: Arc<LoggerInner>,
}

impl std::fmt::Debug for Logger {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Logger")
            .field("instance_name", &self.inner.instance_name)
            .field("has_callback", &self.inner.callback.is_some())
            .field("enabled", &self.inner.enabled.load(Ordering::Relaxed))
            .finish()
    }
}

impl Logger {
    /// Creates a logger. `categories` are the declared category names (standard first).
    pub(crate) fn new(
        callback: fmi2CallbackLogger,
        env: fmi2ComponentEnvironment,
        instance_name: &str,
        categories: &[String],
        logging_on: bool,
    ) -> Logger {
        let category_names: Vec<String> = categories.iter().take(MAX_LOG_CATEGORIES).cloned().collect();
        let category_cstrings = category_names.iter().map(|c| to_cstring_lossy(c)).collect();
        let log_all_bit = category_names
            .iter()
            .position(|c| c == LOG_ALL)
            .map_or(0, |i| 1u64 << i);
        let logger = Logger {
            inner: Arc::new(LoggerInner {
                callback,
                env,
                instance_name: to_cstring_lossy(instance_name),
                category_names,
                category_cstrings,
                enabled: AtomicU64::new(0),
                log_all_bit,
            }),
        };
        logger.set_all(logging_on);
        logger
    }

    /// A logger that never calls anything (for tests of model code outside an FMU).
    pub fn disabled() -> Logger {
        Logger::new(None, std::ptr::null_mut(), "", &[], false)
    }

    fn all_mask(&self) -> u64 {
        let n = self.inner.category_names.len();
        if n >= 64 {
            u64::MAX
        } else {
            (1u64 << n) - 1
        }
    }

    fn set_all(&self, on: bool) {
        let mask = if on { self.all_mask() } else { 0 };
        self.inner.enabled.store(mask, Ordering::Relaxed);
    }

    /// The instance name this logger reports.
    pub fn instance_name(&self) -> &str {
        self.inner.instance_name.to_str().unwrap_or("")
    }

    /// Implements `fmi2SetDebugLogging`. With `categories == None` every category is set
    /// to `on`; otherwise only the listed ones. An unknown name is an error naming it and the
    /// declared categories; nothing is changed.
    pub(crate) fn set_debug_logging(&self, on: bool, categories: Option<&[String]>) -> Result<(), UnknownCategory> {
        match categories {
            None => {
                self.set_all(on);
                Ok(())
            }
            Some(cats) => {
                let mut bits = 0u64;
                for cat in cats {
                    match self.category_bit(cat) {
                        Some(b) => bits |= b,
                        None => {
                            return Err(UnknownCategory {
                                name: cat.clone(),
                                declared: self.inner.category_names.clone(),
                            })
                        }
                    }
                }
                if on {
                    self.inner.enabled.fetch_or(bits, Ordering::Relaxed);
                } else {
                    self.inner.enabled.fetch_and(!bits, Ordering::Relaxed);
                }
                Ok(())
            }
        }
    }

    fn category_bit(&self, category: &str) -> Option<u64> {
        self.inner
            .category_names
            .iter()
            .position(|c| c == category)
            .map(|i| 1u64 << i)
    }

    /// Would a message with this status and category be forwarded?
    pub fn is_enabled(&self, status: fmi2Status, category: &str) -> bool {
        if self.inner.callback.is_none() {
            return false;
        }
        if status >= fmi2Status::fmi2Error {
            return true;
        }
        let enabled = self.inner.enabled.load(Ordering::Relaxed);
        if enabled & self.inner.log_all_bit != 0 {
            return true;
        }
        self.category_bit(category).is_some_and(|bit| enabled & bit != 0)
    }

    /// Logs `message` with the given status and category (if the filter lets it through).
    pub fn log(&self, status: fmi2Status, category: &str, message: &str) {
        if !self.is_enabled(status, category) {
            return;
        }
        let Some(callback) = self.inner.callback else {
            return;
        };
        let escaped = to_cstring_lossy(&escape_percent(message));
        let owned_category;
        let category_ptr = match self.inner.category_names.iter().position(|c| c == category) {
            Some(i) => self.inner.category_cstrings[i].as_ptr(),
            None => {
                owned_category = to_cstring_lossy(category);
                owned_category.as_ptr()
            }
        };
        // SAFETY: `callback` is the master's logger. All string arguments are valid,
        // NUL-terminated and outlive the call; `escaped` contains no unescaped `%`, so
        // passing no variadic arguments matches the format string.
        unsafe {
            callback(
                self.inner.env,
                self.inner.instance_name.as_ptr(),
                status,
                category_ptr,
                escaped.as_ptr(),
            );
        }
    }

    /// Logs an informational (`fmi2OK`) message in `category`.
    pub fn info(&self, category: &str, message: &str) {
        self.log(fmi2Status::fmi2OK, category, message);
    }

    /// Logs `message` in `category` as a `fmi2Warning` if `warning`, else as information
    /// (`fmi2OK`): an event that calls for attention only sometimes (a failed check).
    pub fn info_or_warning(&self, warning: bool, category: &str, message: &str) {
        let status = if warning {
            fmi2Status::fmi2Warning
        } else {
            fmi2Status::fmi2OK
        };
        self.log(status, category, message);
    }

    /// Logs a `fmi2Warning` message (category `logStatusWarning`).
    pub fn warning(&self, message: &str) {
        self.log(fmi2Status::fmi2Warning, LOG_STATUS_WARNING, message);
    }

    /// Logs a `fmi2Discard` message (category `logStatusDiscard`).
    pub fn discard(&self, message: &str) {
        self.log(fmi2Status::fmi2Discard, LOG_STATUS_DISCARD, message);
    }

    /// Logs a `fmi2Error` message (category `logStatusError`, always forwarded).
    pub fn error(&self, message: &str) {
        self.log(fmi2Status::fmi2Error, LOG_STATUS_ERROR, message);
    }

    /// Logs a `fmi2Fatal` message (category `logStatusFatal`, always forwarded).
    pub fn fatal(&self, message: &str) {
        self.log(fmi2Status::fmi2Fatal, LOG_STATUS_FATAL, message);
    }
}

/// Converts to a `CString`, dropping interior NUL bytes.
pub(crate) fn to_cstring_lossy(s: &str) -> CString {
    let bytes: Vec<u8> = s.bytes().filter(|&b| b != 0).collect();
    // No NUL left, so this cannot fail; fall back to an empty string defensively.
    CString::new(bytes).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_percent_and_nul() {
        assert_eq!(escape_percent("100% done"), "100%% done");
        assert_eq!(escape_percent("%s%d%%"), "%%s%%d%%%%");
        assert_eq!(escape_percent("a\0b"), "ab");
        assert_eq!(to_cstring_lossy("x\0y").to_str().ok(), Some("xy"));
    }

    type Records = std::sync::Mutex<Vec<(fmi2Status, String, String)>>;

    extern "C" fn sink(
        env: fmi2ComponentEnvironment,
        _instance: crate::ffi::fmi2String,
        status: fmi2Status,
        category: crate::ffi::fmi2String,
        message: crate::ffi::fmi2String,
    ) {
        // SAFETY: the test passes a `Records` as env and valid C strings.
        unsafe {
            let records = &*(env as *const Records);
            let cat = std::ffi::CStr::from_ptr(category).to_string_lossy().into_owned();
            let msg = std::ffi::CStr::from_ptr(message).to_string_lossy().into_owned();
            records.lock().expect("lock").push((status, cat, msg));
        }
    }

    fn logger(records: &Records, on: bool) -> Logger {
        type Sink = extern "C" fn(
            fmi2ComponentEnvironment,
            crate::ffi::fmi2String,
            fmi2Status,
            crate::ffi::fmi2String,
            crate::ffi::fmi2String,
        );
        // SAFETY: a non-variadic callee is ABI-compatible with a variadic call that
        // passes no variadic arguments on the platforms we support (x86_64 SysV,
        // aarch64); see tests/common/mod.rs.
        let cb = unsafe {
            std::mem::transmute::<
                Sink,
                unsafe extern "C" fn(
                    fmi2ComponentEnvironment,
                    crate::ffi::fmi2String,
                    fmi2Status,
                    crate::ffi::fmi2String,
                    crate::ffi::fmi2String,
                    ...
                ),
            >(sink)
        };
        let cats: Vec<String> = STANDARD_LOG_CATEGORIES.iter().map(|(n, _)| n.to_string()).collect();
        Logger::new(
            Some(cb),
            records as *const Records as *mut std::ffi::c_void,
            "inst",
            &cats,
            on,
        )
    }

    #[test]
    fn filtering_rules() {
        let records = Records::default();
        let log = logger(&records, false);
        log.info(LOG_EVENTS, "hidden");
        log.warning("hidden");
        log.error("100% shown");
        assert_eq!(records.lock().expect("lock").len(), 1);
        assert_eq!(records.lock().expect("lock")[0].2, "100%% shown");

        log.set_debug_logging(true, Some(&[LOG_EVENTS.to_string()]))
            .expect("known");
        log.info(LOG_EVENTS, "shown");
        log.info(LOG_CALLS, "hidden");
        assert_eq!(records.lock().expect("lock").len(), 2);

        assert_eq!(
            log.set_debug_logging(true, Some(&["nope".to_string()]))
                .map_err(|e| e.name),
            Err("nope".to_string())
        );
        log.set_debug_logging(true, Some(&[LOG_ALL.to_string()]))
            .expect("known");
        log.info(LOG_CALLS, "shown via logAll");
        assert_eq!(records.lock().expect("lock").len(), 3);

        log.set_debug_logging(false, None).expect("all");
        log.info(LOG_EVENTS, "hidden");
        log.fatal("shown");
        let recs = records.lock().expect("lock");
        assert_eq!(recs.len(), 4);
        assert_eq!(recs[3].0, fmi2Status::fmi2Fatal);
        assert_eq!(recs[3].1, LOG_STATUS_FATAL);
    }

    #[test]
    fn an_event_is_logged_as_a_warning_only_if_it_calls_for_attention() {
        let records = Records::default();
        let log = logger(&records, true);
        log.info_or_warning(true, LOG_EVENTS, "failed");
        log.info_or_warning(false, LOG_EVENTS, "passed");
        let recs = records.lock().expect("lock");
        let got: Vec<(fmi2Status, &str, &str)> = recs.iter().map(|r| (r.0, r.1.as_str(), r.2.as_str())).collect();
        assert_eq!(
            got,
            [
                (fmi2Status::fmi2Warning, LOG_EVENTS, "failed"),
                (fmi2Status::fmi2OK, LOG_EVENTS, "passed")
            ]
        );
    }
}
