//! # pathsnap-fmus: the pathsnap FMUs
//!
//! The model adapters on top of the generic layer [`pathsnap_fmu`] and the one shared
//! library that serves them all: this crate is built as a `cdylib`
//! (`libpathsnap_fmus.so`, dispatching by GUID in `fmi2Instantiate`) and as an `rlib` (the
//! model descriptions for packaging and tests).
//!
//! | FMU | adapter | resources |
//! |---|---|---|
//! | `pathsnap_plant` | [`PlantFmu`] | none |
//! | `pathsnap_controller` | [`ControllerFmu`] | `tasks_drilling.json` (the reference drilling cell, [`tasks`]), `presets/{teach_in,snap_in,path_switch}.json` |
//! | `pathsnap_cell` | [`CellFmu`] | `scenarios/` of the repository (`*.rhai`, `regression/*.rhai`, `tasks/*`, README) and `scenarios/sweep/snap_in_release.rhai` ([`cell`]) |
//!
//! [`cosim`] runs the native plant and controller coupled exactly as a co-simulation master
//! couples the two FMUs (the reference the FMU-in-the-loop tests compare against).
//!
//! Adding an FMU: write the adapter (`impl FmuModel` plus
//! `impl ExportedFmu` for its archive files), then add its type to the `fmus!` list below;
//! that exports it from the shared library *and* makes [`fmus`] (and so `pathsnap fmu`)
//! pack it.
//!
//! ## Building and packing
//!
//! The `.fmu` files are made from the compiled cdylib by the `pathsnap` binary:
//!
//! ```text
//! cargo build -p pathsnap                  # also builds target/debug/deps/libpathsnap_fmus.so
//! target/debug/pathsnap fmu --out out/fmu  # out/fmu/pathsnap_{plant,controller,cell}.fmu
//! ```
//!
//! Cargo builds every crate type of a dependency, so building `pathsnap` builds this cdylib
//! too (in `target/<profile>/deps/`); `pathsnap fmu` takes it from there
//! ([`locate_library`]), so binary and library always come from the same build. Each FMU
//! contains a copy of the same library under its own model identifier
//! (`binaries/linux64/pathsnap_plant.so`); [`write_fmus`] packs them all.
#![deny(missing_docs)]

use std::path::{Path, PathBuf};

use pathsnap_fmu::{FmuModel, FmuPackager, ModelSpec, PackError, SpecError};

pub mod cell;
pub mod controller;
pub mod cosim;
pub mod plant;
pub mod replay;
mod slots;
pub mod tasks;

pub use cell::CellFmu;
pub use controller::ControllerFmu;
pub use plant::PlantFmu;

/// An exported model: an [`FmuModel`] plus the extra files its archive carries (e.g.
/// `resources/tasks.json`, `documentation/index.html`). Files are embedded in the binary
/// that packs (`include_bytes!`), so packing needs no source tree.
pub trait ExportedFmu: FmuModel {
    /// `(archive path, contents)` pairs added to the `.fmu` (default: none).
    fn archive_files() -> Vec<(String, Vec<u8>)> {
        Vec::new()
    }
}

impl ExportedFmu for PlantFmu {}

impl ExportedFmu for ControllerFmu {
    /// The bundled tasks file and the presets as JSON.
    fn archive_files() -> Vec<(String, Vec<u8>)> {
        let mut files = vec![(
            format!("resources/{}", tasks::BUNDLED_TASKS_FILE),
            tasks::BUNDLED_TASKS.as_bytes().to_vec(),
        )];
        files.extend(tasks::preset_files());
        files
    }
}

impl ExportedFmu for CellFmu {
    /// The repository's scenarios and the sweep scenario, under `resources/`.
    fn archive_files() -> Vec<(String, Vec<u8>)> {
        cell::resource_files()
            .into_iter()
            .map(|(rel, data)| (format!("resources/{rel}"), data.to_vec()))
            .collect()
    }
}

/// One FMU of this library: its model identifier, validated description and files.
pub struct FmuDef {
    /// `modelIdentifier`, also the `.fmu` and `.so` base name.
    pub model_identifier: &'static str,
    spec: fn() -> Result<ModelSpec, SpecError>,
    files: fn() -> Vec<(String, Vec<u8>)>,
}

impl FmuDef {
    /// The definition of model `M`.
    pub fn of<M: ExportedFmu>() -> FmuDef {
        FmuDef {
            model_identifier: M::MODEL_IDENTIFIER,
            spec: ModelSpec::of::<M>,
            files: M::archive_files,
        }
    }

    /// The validated model description (GUID, `modelDescription.xml`).
    pub fn spec(&self) -> Result<ModelSpec, SpecError> {
        (self.spec)()
    }

    /// The extra archive files.
    pub fn archive_files(&self) -> Vec<(String, Vec<u8>)> {
        (self.files)()
    }
}

impl std::fmt::Debug for FmuDef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FmuDef")
            .field("model_identifier", &self.model_identifier)
            .finish_non_exhaustive()
    }
}

/// Exports the listed models from the shared library and lists them in [`fmus`].
macro_rules! fmus {
    ($($model:ty),+ $(,)?) => {
        pathsnap_fmu::export_fmi2!($($model),+);

        /// Every FMU this library serves, in export order.
        pub fn fmus() -> Vec<FmuDef> {
            vec![$(FmuDef::of::<$model>()),+]
        }
    };
}

fmus!(PlantFmu, ControllerFmu, CellFmu);

/// File name of the shared library on this platform (`libpathsnap_fmus.so` on Linux).
pub fn library_file_name() -> String {
    format!(
        "{}pathsnap_fmus{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    )
}

/// Environment variable that overrides where [`locate_library`] looks.
pub const LIBRARY_ENV: &str = "PATHSNAP_FMUS_LIB";

/// Why [`locate_library`] found no library.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LibraryError {
    /// `$PATHSNAP_FMUS_LIB` names something that is not a file.
    #[error("{}={} is not a file", LIBRARY_ENV, .0.display())]
    NotAFile(PathBuf),
    /// No library in any of the places looked at.
    #[error(
        "{name} not found (looked for {}); build it with `cargo build{} -p pathsnap` (builds pathsnap-fmus as \
         its dependency, in the same profile as this executable), or point {} at it",
        .tried.join(", "),
        if *.release { " --release" } else { "" },
        LIBRARY_ENV
    )]
    NotFound {
        /// The library's file name.
        name: String,
        /// The paths looked at, in order.
        tried: Vec<String>,
        /// The executable runs from a release build.
        release: bool,
    },
}

/// Finds the compiled shared library for an executable in a cargo target directory.
///
/// Order: `$PATHSNAP_FMUS_LIB` if set; else, with `<profile>` the executable's directory (or
/// its parent for examples and tests in `target/<profile>/{examples,deps}/`):
/// `<profile>/deps/libpathsnap_fmus.so`, the executable's own directory, `<profile>/`.
/// `deps/` comes first because cargo rebuilds the cdylib there whenever it builds a crate
/// that depends on `pathsnap-fmus` (e.g. `cargo build -p pathsnap`), while the copy in
/// `<profile>/` is only refreshed when `pathsnap-fmus` itself is built. The error says where
/// it looked and which cargo command builds the library.
pub fn locate_library(exe: &Path) -> Result<PathBuf, LibraryError> {
    if let Some(p) = std::env::var_os(LIBRARY_ENV) {
        let p = PathBuf::from(p);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(LibraryError::NotAFile(p))
        };
    }
    let name = library_file_name();
    let exe_dir = exe.parent().unwrap_or(Path::new("."));
    let profile_dir = match exe_dir.file_name().and_then(|n| n.to_str()) {
        Some("examples" | "deps") => exe_dir.parent().unwrap_or(exe_dir),
        _ => exe_dir,
    };
    let mut tried = Vec::new();
    for dir in [
        profile_dir.join("deps"),
        exe_dir.to_path_buf(),
        profile_dir.to_path_buf(),
    ] {
        let candidate = dir.join(&name);
        if candidate.is_file() {
            return Ok(candidate);
        }
        let shown = candidate.display().to_string();
        if !tried.contains(&shown) {
            tried.push(shown);
        }
    }
    let release = profile_dir.file_name().and_then(|n| n.to_str()) == Some("release");
    Err(LibraryError::NotFound { name, tried, release })
}

/// A written `.fmu`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WrittenFmu {
    /// Model identifier.
    pub model_identifier: String,
    /// GUID of its `modelDescription.xml`.
    pub guid: String,
    /// Path of the archive.
    pub path: PathBuf,
}

/// Error while packing the FMUs.
#[derive(Debug)]
pub enum BuildError {
    /// A model description did not validate (a bug in an adapter).
    Spec(SpecError),
    /// Writing an archive failed.
    Pack(String, PackError),
}

impl std::fmt::Display for BuildError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BuildError::Spec(e) => write!(f, "{e}"),
            BuildError::Pack(id, e) => write!(f, "packing {id}.fmu: {e}"),
        }
    }
}

impl std::error::Error for BuildError {}

/// Packs every FMU of [`fmus`] into `out_dir/<modelIdentifier>.fmu` with `library` as its
/// binary for the current platform.
pub fn write_fmus(library: &Path, out_dir: &Path) -> Result<Vec<WrittenFmu>, BuildError> {
    let mut written = Vec::new();
    for def in fmus() {
        let spec = def.spec().map_err(BuildError::Spec)?;
        let path = out_dir.join(format!("{}.fmu", def.model_identifier));
        let mut packager = FmuPackager::new(&spec).binary_for_current_platform(library);
        for (name, data) in def.archive_files() {
            packager = packager.file(&name, data);
        }
        packager
            .write(&path)
            .map_err(|e| BuildError::Pack(def.model_identifier.to_string(), e))?;
        written.push(WrittenFmu {
            model_identifier: def.model_identifier.to_string(),
            guid: spec.guid().to_string(),
            path,
        });
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_fmu_validates_and_is_exported() {
        let registry = __pathsnap_fmu_registry();
        for def in fmus() {
            let spec = def.spec().expect("valid model description");
            assert_eq!(spec.model_identifier(), def.model_identifier);
            let (_, found) = registry.find_by_guid(spec.guid()).expect("exported");
            assert_eq!(found.guid(), spec.guid());
        }
    }

    #[test]
    fn locate_library_explains_how_to_build_it() {
        if std::env::var_os(LIBRARY_ENV).is_some() {
            return; // the override wins; nothing to check here
        }
        let dir = std::env::temp_dir().join(format!("pathsnap_fmus_locate_{}/release", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let err = locate_library(&dir.join("pathsnap"))
            .expect_err("no library there")
            .to_string();
        assert!(err.contains("cargo build --release -p pathsnap"), "{err}");
        std::fs::write(dir.join(library_file_name()), b"").expect("write");
        let uplifted = Some(dir.join(library_file_name()));
        assert_eq!(locate_library(&dir.join("pathsnap")).ok(), uplifted);
        assert_eq!(locate_library(&dir.join("examples").join("an_example")).ok(), uplifted);
        std::fs::create_dir_all(dir.join("deps")).expect("deps");
        std::fs::write(dir.join("deps").join(library_file_name()), b"").expect("write");
        let in_deps = Some(dir.join("deps").join(library_file_name()));
        assert_eq!(locate_library(&dir.join("pathsnap")).ok(), in_deps, "deps/ first");
        assert_eq!(locate_library(&dir.join("deps").join("a_test")).ok(), in_deps);
        let _ = std::fs::remove_dir_all(dir.parent().unwrap_or(&dir));
    }
}
