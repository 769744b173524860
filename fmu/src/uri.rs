//! Parsing of `fmuResourceLocation` (a `file:` URI) into a filesystem path.
//!
//! Accepted forms (scheme case-insensitive): `file:///abs/path`, `file:/abs/path`,
//! `file://localhost/abs/path`, and — as a tolerance for non-conforming masters — a
//! plain absolute path without scheme (taken verbatim, not percent-decoded).
//! Percent-escapes (`%20`, `%C3%A9`, ...) are decoded; a trailing slash is optional and
//! removed. `file://host/...` with another host, other schemes, relative paths and
//! malformed escapes are errors. On Windows a leading `/` before a drive letter
//! (`file:///C:/x`) is dropped.

use std::path::PathBuf;

/// Why a resource location is not a local directory's path.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum UriError {
    /// A `%` not followed by two hexadecimal digits.
    #[error("malformed percent-escape in '{0}'")]
    MalformedEscape(String),
    /// A `file://host/...` with a host other than `localhost`.
    #[error("resource location '{location}' names host '{host}'; only local files are supported")]
    RemoteHost {
        /// The location as given.
        location: String,
        /// The host it names.
        host: String,
    },
    /// Neither a `file:` URI nor an absolute path.
    #[error("resource location '{0}' is not a file: URI or absolute path")]
    NotAFileUri(String),
    /// A `file:` URI whose path is relative.
    #[error("resource location '{0}' does not contain an absolute path")]
    NotAbsolute(String),
    /// The decoded bytes are not UTF-8 (on systems whose paths are text).
    #[error("resource location is not valid UTF-8 after decoding")]
    NotUtf8,
}

/// Decodes `%XX` escapes.
pub fn percent_decode(s: &str) -> Result<Vec<u8>, UriError> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = |c: u8| (c as char).to_digit(16);
            match (b.get(i + 1).copied().and_then(hex), b.get(i + 2).copied().and_then(hex)) {
                (Some(h), Some(l)) => {
                    // h, l < 16, so the value fits in a byte.
                    out.push((h * 16 + l) as u8);
                    i += 3;
                }
                _ => return Err(UriError::MalformedEscape(s.to_string())),
            }
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    Ok(out)
}

/// Parses a resource location. `Ok(None)` for NULL/empty input.
pub fn resource_path(location: Option<&str>) -> Result<Option<PathBuf>, UriError> {
    let Some(loc) = location.map(str::trim) else {
        return Ok(None);
    };
    if loc.is_empty() {
        return Ok(None);
    }
    let path_part: String;
    let decode;
    if loc.len() >= 5 && loc[..5].eq_ignore_ascii_case("file:") {
        let rest = &loc[5..];
        if let Some(after) = rest.strip_prefix("//") {
            // authority present
            let (host, path) = match after.find('/') {
                Some(p) => (&after[..p], &after[p..]),
                None => (after, ""),
            };
            if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
                return Err(UriError::RemoteHost {
                    location: loc.to_string(),
                    host: host.to_string(),
                });
            }
            path_part = path.to_string();
        } else {
            path_part = rest.to_string();
        }
        decode = true;
    } else if loc.starts_with('/') || is_windows_abs(loc) {
        path_part = loc.to_string();
        decode = false;
    } else {
        return Err(UriError::NotAFileUri(loc.to_string()));
    }
    let bytes = if decode {
        percent_decode(&path_part)?
    } else {
        path_part.into_bytes()
    };
    let mut bytes = bytes;
    if cfg!(windows) && bytes.len() >= 3 && bytes[0] == b'/' && bytes[2] == b':' {
        bytes.remove(0);
    }
    while bytes.len() > 1 && bytes.last() == Some(&b'/') {
        bytes.pop();
    }
    let is_abs = bytes.first() == Some(&b'/') || (bytes.len() >= 2 && bytes[1] == b':' && cfg!(windows));
    if !is_abs {
        return Err(UriError::NotAbsolute(loc.to_string()));
    }
    bytes_to_path(bytes).map(Some)
}

fn is_windows_abs(s: &str) -> bool {
    let b = s.as_bytes();
    cfg!(windows) && b.len() >= 3 && b[0].is_ascii_alphabetic() && b[1] == b':'
}

#[cfg(unix)]
fn bytes_to_path(bytes: Vec<u8>) -> Result<PathBuf, UriError> {
    use std::os::unix::ffi::OsStringExt;
    Ok(PathBuf::from(std::ffi::OsString::from_vec(bytes)))
}

#[cfg(not(unix))]
fn bytes_to_path(bytes: Vec<u8>) -> Result<PathBuf, UriError> {
    String::from_utf8(bytes)
        .map(PathBuf::from)
        .map_err(|_| UriError::NotUtf8)
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;
    use std::path::Path;

    fn p(s: &str) -> Option<PathBuf> {
        resource_path(Some(s)).expect("valid")
    }

    #[test]
    fn accepted_forms() {
        let want = Some(Path::new("/tmp/my fmu/resources").to_path_buf());
        assert_eq!(p("file:///tmp/my%20fmu/resources"), want);
        assert_eq!(p("file:///tmp/my%20fmu/resources/"), want);
        assert_eq!(p("file:/tmp/my%20fmu/resources"), want);
        assert_eq!(p("file://localhost/tmp/my%20fmu/resources/"), want);
        assert_eq!(p("FILE://LOCALHOST/tmp/my%20fmu/resources"), want);
        assert_eq!(p("/tmp/my fmu/resources/"), want);
        assert_eq!(p("file:///tmp/caf%C3%A9"), Some(PathBuf::from("/tmp/café")));
        assert_eq!(p("file:///"), Some(PathBuf::from("/")));
        assert_eq!(resource_path(None), Ok(None));
        assert_eq!(resource_path(Some("")), Ok(None));
        assert_eq!(resource_path(Some("   ")), Ok(None));
    }

    #[test]
    fn rejected_forms() {
        for bad in [
            "file://server/share/x",
            "http://example.invalid/x",
            "file:relative/path",
            "relative/path",
            "file:///tmp/%zz",
            "file:///tmp/%2",
        ] {
            assert!(resource_path(Some(bad)).is_err(), "{bad}");
        }
    }
}
