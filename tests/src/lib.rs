//! End-to-end tests of pathsnap live in `tests/tests/`; this library is empty.
#![deny(missing_docs)]
