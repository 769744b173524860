//! Files named by String parameters (a tasks file, a preset, a scenario, ...): one lookup for
//! every FMU. A value starting with `{` is inline JSON; an absolute path is that file; a
//! relative one is looked up in a list of directories in order (e.g. the master's working
//! directory, then the FMU's resources directory), and an error names every place looked at;
//! [`locate_or_embedded`] falls back to a copy compiled into the library.

use std::path::{Path, PathBuf};

use crate::FmuError;

/// A directory a relative file name is looked up in, with its name for messages ("the FMU's
/// resources directory"); `None` if the FMU has no such directory.
pub type Dir<'a> = (&'a str, Option<&'a Path>);

/// A file [`locate`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct Found<'a> {
    /// Its path.
    pub path: PathBuf,
    /// The name of the directory it was found in (`None`: an absolute path).
    pub dir: Option<&'a str>,
    /// The directories looked at before, that do not hold it ("the working directory /x").
    pub missed: Vec<String>,
}

/// Where the file `value` is: an absolute path as it is, a relative one in the first of `dirs`
/// that holds it. Otherwise every directory looked at ("the working directory /x"; empty if
/// none of `dirs` is known).
pub fn locate<'a>(value: &str, dirs: &[Dir<'a>]) -> Result<Found<'a>, Vec<String>> {
    let p = Path::new(value);
    let mut missed = Vec::new();
    if p.is_absolute() {
        let path = p.to_path_buf();
        return Ok(Found {
            path,
            dir: None,
            missed,
        });
    }
    for &(label, dir) in dirs {
        if let Some(dir) = dir {
            let path = dir.join(p);
            if path.is_file() {
                return Ok(Found {
                    path,
                    dir: Some(label),
                    missed,
                });
            }
            missed.push(format!("{label} {}", dir.display()));
        }
    }
    Err(missed)
}

/// Where [`locate_or_embedded`] found a file.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// A file: absolute, or found in one of the directories.
    File(PathBuf),
    /// The copy compiled into the library of a relative path that is in no directory (e.g. a
    /// master that gives no resource location): the path, for messages, and the text.
    Embedded(PathBuf, &'static str),
}

impl Source {
    /// The file's path (of an embedded copy: the relative path it stands for).
    pub fn path(&self) -> &Path {
        let (Source::File(p) | Source::Embedded(p, _)) = self;
        p
    }
}

impl std::fmt::Display for Source {
    /// The path, for messages; an embedded copy's followed by ` (embedded)`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Source::File(p) => write!(f, "{}", p.display()),
            Source::Embedded(p, _) => write!(f, "{} (embedded)", p.display()),
        }
    }
}

/// [`locate`], and if it finds nothing the `embedded` copy of the file; also how the file was
/// found, for the log: `absolute path /x`, `found in the FMU's resources: /r/x (not in the
/// working directory /w)` or `running the copy compiled into the FMU (fmuResourceLocation not
/// given; not in the working directory /w)`. The error is [`locate`]'s: the places looked at.
pub fn locate_or_embedded(
    value: &str,
    dirs: &[Dir<'_>],
    embedded: Option<&'static str>,
) -> Result<(Source, String), Vec<String>> {
    match (locate(value, dirs), embedded) {
        (Ok(Found { path, dir, missed }), _) => {
            let mut how = match dir {
                None => format!("absolute path {}", path.display()),
                Some(dir) => format!("found in {dir}: {}", path.display()),
            };
            if !missed.is_empty() {
                how.push_str(&format!(" (not in {})", missed.join(", ")));
            }
            Ok((Source::File(path), how))
        }
        (Err(looked), Some(text)) => {
            let not_in = match looked.is_empty() {
                true => dirs.first().map_or("any directory", |d| d.0).to_string(),
                false => looked.join(", "),
            };
            let how =
                format!("running the copy compiled into the FMU (fmuResourceLocation not given; not in {not_in})");
            Ok((Source::Embedded(PathBuf::from(value), text), how))
        }
        (Err(looked), None) => Err(looked),
    }
}

/// Why a relative file name is in none of `dirs`, from [`locate`]'s error `looked` (the places
/// looked at; `unknown` says so if none of `dirs` is known): `no such file; a relative path is
/// looked up in A, then in B (looked in A /a and B /b)`.
pub fn not_found(dirs: &[Dir<'_>], looked: &[String], unknown: &str) -> String {
    let labels: Vec<&str> = dirs.iter().map(|d| d.0).collect();
    let looked = if looked.is_empty() {
        unknown.to_string()
    } else {
        looked.join(" and ")
    };
    let order = labels.join(", then in ");
    format!("no such file; a relative path is looked up in {order} (looked in {looked})")
}

/// The text the String parameter `name` = `value` gives and where it came from: inline JSON
/// if it starts with `{`, else the file [`locate`] finds in `dirs`. The error names the
/// parameter, the value and every place looked at.
pub fn read_text(name: &str, value: &str, dirs: &[Dir<'_>]) -> Result<(String, String), FmuError> {
    let v = value.trim();
    if v.starts_with('{') {
        return Ok((v.to_string(), "inline JSON".to_string()));
    }
    let found = locate(v, dirs).map_err(|looked| {
        let labels: Vec<&str> = dirs.iter().map(|d| d.0).collect();
        let why = match looked.is_empty() {
            true => format!("{} unknown, so give an absolute path", labels.join(" and ")),
            false => format!("no such file in {}", looked.join(", ")),
        };
        FmuError::new(format!(
            "parameter '{name}': cannot read \"{v}\" (a relative path is looked up in {}): {why}",
            labels.join(", then in ")
        ))
    })?;
    let path = found.path;
    let text = std::fs::read_to_string(&path)
        .map_err(|e| FmuError::new(format!("parameter '{name}': cannot read {}: {e}", path.display())))?;
    Ok((text, path.display().to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_relative_name_is_found_in_the_first_directory_that_holds_it() {
        let root = std::env::temp_dir().join(format!("pathsnap-files-{}", std::process::id()));
        let (a, b) = (root.join("a"), root.join("b"));
        std::fs::create_dir_all(&a).expect("dir a");
        std::fs::create_dir_all(&b).expect("dir b");
        std::fs::write(b.join("x.json"), "{}").expect("b/x.json");
        let dirs = [("a", Some(a.as_path())), ("b", Some(b.as_path()))];
        let found = locate("x.json", &dirs).expect("in b");
        assert_eq!((found.path, found.dir), (b.join("x.json"), Some("b")));
        assert_eq!(found.missed, vec![format!("a {}", a.display())]);
        std::fs::write(a.join("x.json"), "[1]").expect("a/x.json");
        assert_eq!(read_text("p", "x.json", &dirs).map(|t| t.0), Ok("[1]".to_string()));
        let missing = read_text("p", "y.json", &dirs).expect_err("y.json is nowhere");
        for part in [
            "parameter 'p'",
            "\"y.json\"",
            "looked up in a, then in b",
            "a /",
            "b /",
            "no such file",
        ] {
            assert!(missing.message().contains(part), "{part:?} in {}", missing.message());
        }
        assert_eq!(
            locate("x.json", &[("a", None), ("b", None)]),
            Err(Vec::new()),
            "no directory"
        );
        let nowhere = read_text("p", "x.json", &[("a", None)]).expect_err("no directory");
        assert!(
            nowhere.message().ends_with("a unknown, so give an absolute path"),
            "{}",
            nowhere.message()
        );
        assert_eq!(
            read_text("p", " {\"k\": 1}", &[]).map(|t| t.1),
            Ok("inline JSON".to_string())
        );
        let abs = b.join("x.json");
        let found = locate(abs.to_str().expect("utf-8"), &dirs).expect("absolute");
        assert_eq!((found.path, found.dir, found.missed.len()), (abs, None, 0));
        let looked = locate("y.json", &dirs).expect_err("y.json is nowhere");
        assert_eq!(
            not_found(&dirs, &looked, "none known"),
            format!(
                "no such file; a relative path is looked up in a, then in b (looked in a {} and b {})",
                a.display(),
                b.display()
            )
        );
        assert_eq!(
            not_found(&[("a", None), ("b", None)], &[], "no a and no b"),
            "no such file; a relative path is looked up in a, then in b (looked in no a and no b)"
        );
        std::fs::remove_dir_all(&root).expect("clean up");
    }

    #[test]
    fn a_file_in_no_directory_is_the_embedded_copy_and_the_log_says_where_it_was_found() {
        let root = std::env::temp_dir().join(format!("pathsnap-embedded-{}", std::process::id()));
        let (a, b) = (root.join("a"), root.join("b"));
        std::fs::create_dir_all(&a).expect("dir a");
        std::fs::create_dir_all(&b).expect("dir b");
        std::fs::write(b.join("x.rhai"), "run(1.0);").expect("b/x.rhai");
        let dirs = [("dir a", Some(a.as_path())), ("dir b", Some(b.as_path()))];
        let (src, how) = locate_or_embedded("x.rhai", &dirs, Some("copy")).expect("on disk");
        assert_eq!(src, Source::File(b.join("x.rhai")), "a file on disk wins");
        assert_eq!(
            how,
            format!(
                "found in dir b: {} (not in dir a {})",
                b.join("x.rhai").display(),
                a.display()
            )
        );
        let (src, how) = locate_or_embedded("y.rhai", &dirs, Some("copy")).expect("embedded");
        assert_eq!(src, Source::Embedded(PathBuf::from("y.rhai"), "copy"));
        assert_eq!(
            (src.path(), src.to_string()),
            (Path::new("y.rhai"), "y.rhai (embedded)".to_string())
        );
        let on_disk = Source::File(b.join("x.rhai"));
        assert_eq!(
            (on_disk.path(), on_disk.to_string()),
            (b.join("x.rhai").as_path(), b.join("x.rhai").display().to_string())
        );
        assert!(
            how.ends_with(&format!("not in dir a {}, dir b {})", a.display(), b.display())),
            "{how}"
        );
        let (_, how) = locate_or_embedded("y.rhai", &[("dir a", None)], Some("copy")).expect("embedded");
        assert!(how.ends_with("(fmuResourceLocation not given; not in dir a)"), "{how}");
        assert_eq!(
            locate_or_embedded("y.rhai", &dirs, None)
                .map(|f| f.0)
                .expect_err("nowhere")
                .len(),
            2
        );
        let abs = b.join("x.rhai");
        let (_, how) = locate_or_embedded(abs.to_str().expect("utf-8"), &dirs, None).expect("absolute");
        assert_eq!(how, format!("absolute path {}", abs.display()));
        std::fs::remove_dir_all(&root).expect("clean up");
    }
}
