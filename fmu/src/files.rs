//! Files named by String parameters (a tasks file, a preset, a scenario, ...): one lookup for
//! every FMU. A value starting with `{` is inline JSON; an absolute path is that file; a
//! relative one is looked up in a list of directories in order (e.g. the master's working
//! directory, then the FMU's resources directory), and an error names every place looked at.

use std::path::{Path, PathBuf};

use crate::FmuError;

/// A directory a relative file name is looked up in, with its name for messages ("the FMU's
/// resources directory"); `None` if the FMU has no such directory.
pub type Dir<'a> = (&'a str, Option<&'a Path>);

/// Where the file `value` is found: an absolute path as it is (`None`: no directory), a
/// relative one in the first of `dirs` that holds it (with that directory's name). Otherwise
/// every place looked at ("the working directory /x: no such file").
pub fn locate<'a>(value: &str, dirs: &[Dir<'a>]) -> Result<(PathBuf, Option<&'a str>), Vec<String>> {
    let p = Path::new(value);
    if p.is_absolute() {
        return Ok((p.to_path_buf(), None));
    }
    let mut looked = Vec::new();
    for &(label, dir) in dirs {
        if let Some(dir) = dir {
            let f = dir.join(p);
            if f.is_file() {
                return Ok((f, Some(label)));
            }
            looked.push(format!("{label} {}: no such file", dir.display()));
        }
    }
    if looked.is_empty() {
        let labels: Vec<&str> = dirs.iter().map(|d| d.0).collect();
        looked.push(format!("no {} to resolve a relative path", labels.join(" and no ")));
    }
    Err(looked)
}

/// The text the String parameter `name` = `value` gives and where it came from: inline JSON
/// if it starts with `{`, else the file [`locate`] finds in `dirs`. The error names the
/// parameter, the value and every place looked at.
pub fn read_text(name: &str, value: &str, dirs: &[Dir<'_>]) -> Result<(String, String), FmuError> {
    let v = value.trim();
    if v.starts_with('{') {
        return Ok((v.to_string(), "inline JSON".to_string()));
    }
    let (path, _) = locate(v, dirs).map_err(|looked| {
        let labels: Vec<&str> = dirs.iter().map(|d| d.0).collect();
        FmuError::new(format!(
            "parameter '{name}': cannot read \"{v}\" (a relative path is looked up in {}): {}",
            labels.join(", then in "),
            looked.join("; ")
        ))
    })?;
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
        assert_eq!(locate("x.json", &dirs), Ok((b.join("x.json"), Some("b"))));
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
        let nowhere = locate("x.json", &[("a", None), ("b", None)]).expect_err("no directory");
        assert_eq!(nowhere, vec!["no a and no b to resolve a relative path".to_string()]);
        assert_eq!(
            read_text("p", " {\"k\": 1}", &[]).map(|t| t.1),
            Ok("inline JSON".to_string())
        );
        let abs = b.join("x.json");
        assert_eq!(locate(abs.to_str().expect("utf-8"), &[]), Ok((abs.clone(), None)));
        std::fs::remove_dir_all(&root).expect("clean up");
    }
}
