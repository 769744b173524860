//! `pathsnap fmu`: packs the FMUs (FMI 2.0 Co-Simulation) of `pathsnap-fmus` from the
//! compiled shared library into `DIR/<modelIdentifier>.fmu`.
//!
//! The library is `libpathsnap_fmus.so`, built by cargo like any workspace member
//! (`cargo build -p pathsnap-fmus`, or `cargo build --workspace`). By default it is taken from
//! this executable's directory (`target/<profile>/`), so a `pathsnap` and the library of the
//! same cargo build go together; `--lib` or `$PATHSNAP_FMUS_LIB` point elsewhere.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::out::outln;
use anyhow::{bail, Context};
use clap::Args;

#[derive(Args, Debug)]
pub struct FmuArgs {
    /// Directory for the .fmu files (created if missing).
    #[arg(long, default_value = "out/fmu", value_name = "DIR")]
    out: PathBuf,
    /// The compiled libpathsnap_fmus.so to pack (default: next to this executable, or
    /// $PATHSNAP_FMUS_LIB).
    #[arg(long, value_name = "PATH")]
    lib: Option<PathBuf>,
}

pub fn run(args: &FmuArgs) -> anyhow::Result<ExitCode> {
    let lib = match &args.lib {
        Some(p) if p.is_file() => p.clone(),
        Some(p) => bail!("--lib {}: no such file", p.display()),
        None => {
            let exe = std::env::current_exe().context("locating the pathsnap executable")?;
            pathsnap_fmus::locate_library(&exe).map_err(anyhow::Error::msg)?
        }
    };
    let written = pathsnap_fmus::write_fmus(&lib, &args.out)?;
    for w in &written {
        outln!("{}  (GUID {})", w.path.display(), w.guid);
    }
    outln!("binary: {}", lib.display());
    Ok(ExitCode::SUCCESS)
}
