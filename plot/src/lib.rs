//! # pathsnap-plot
//!
//! Figures of a pathsnap recording (MCAP, JSON messages of `pathsnap_sim::messages`), drawn as
//! PNG (or SVG, [`PlotOptions::format`]) after the thesis's Figures 5.2-5.11.
//!
//! ```no_run
//! let written = pathsnap_plot::plot_run("run.mcap".as_ref(), "figures".as_ref())?;
//! for path in written {
//!     println!("{}", path.display());
//! }
//! # Ok::<(), pathsnap_plot::PlotError>(())
//! ```
//!
//! | file | shows | thesis |
//! |---|---|---|
//! | `trajectory_3d.png` | TCP path in 3D and projected onto xy, xz, yz; paths, panels, force arrows; coloured by μ (Snap-In), μ_r (Orientation Snap) or PFC/TTC (Path Switch) | 5.2, 5.3, 5.5, 5.9 |
//! | `teach_in.png` | μ_r,i and ‖ε_i‖ of the orientations that snapped, ‖f_est‖, ν_r | 5.4 |
//! | `weights.png` | μ_i, ξ∥,i, dξ∥,i/dt (thick where selected), distances d_t,i | 5.6 |
//! | `drilling.png` | ξ∥ and dξ∥/dt of the active path, drill phases (shaded), thrust, hole depth | 5.7 |
//! | `errors.png` | Snap-In: μ, ‖ε_i‖, ξ̃_i, and both where μ_i > 0.95; Path Switch: PFC/TTC position, velocity, rotation and angular velocity errors | 5.8, 5.11 |
//! | `beliefs.png` | beliefs b_i, f_est,t x/y/z, ξ∥ and dξ∥/dt of the active path, transitions shaded | 5.10 |
//! | `force_estimate.png` | estimated vs. true (operator + drill) external force, per axis and norms | — |
//!
//! A figure whose channels are missing, or that does not belong to the run's controller mode,
//! is skipped (see [`PlotReport::skipped`]). A recording that was cut short is read up to its
//! last complete chunk and plotted as far as it goes.
//!
//! Text uses the embedded DejaVu Sans (Bitstream Vera licence, `assets/LICENSE-DejaVu.txt`)
//! through plotters' `ab_glyph` backend: no system font or fontconfig is needed.
#![deny(missing_docs)]

mod canvas;
mod figures;
mod layout;
mod record;
mod series;
mod style;
mod timeseries;
mod trajectory;

use std::path::{Path, PathBuf};

pub use layout::{FigureLayout, PanelLayout};
pub use record::DecodeErrors;

/// Why no figures could be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The recording could not be read.
    #[error("cannot read recording {}: {source}", path.display())]
    Read {
        /// The recording.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file does not start with the MCAP magic.
    #[error("{} is not an MCAP recording (it does not start with the MCAP magic bytes)", path.display())]
    NotMcap {
        /// The file.
        path: PathBuf,
    },
    /// The file is MCAP but not a single message could be read from it.
    #[error("{}: no message could be read from the recording: {reason}", path.display())]
    NoMessages {
        /// The recording.
        path: PathBuf,
        /// Why no message could be read.
        reason: String,
    },
    /// The output directory could not be created.
    #[error("cannot create output directory {}: {source}", path.display())]
    CreateDir {
        /// The directory.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A figure could not be written.
    #[error("cannot write figure {}: {source}", path.display())]
    Write {
        /// The figure file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A figure could not be drawn.
    #[error("cannot draw figure {}: {message}", path.display())]
    Draw {
        /// The figure file.
        path: PathBuf,
        /// The drawing backend's message.
        message: String,
    },
    /// The options are unusable.
    #[error("invalid plot options: {0}")]
    InvalidOptions(String),
}

/// The figures, each written to its own file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum Figure {
    /// `trajectory_3d.png`: Figures 5.2, 5.3, 5.5, 5.9.
    Trajectory3d,
    /// `teach_in.png`: Figure 5.4 (Orientation Snap only).
    TeachIn,
    /// `weights.png`: Figure 5.6 (Snap-In only).
    Weights,
    /// `drilling.png`: Figure 5.7.
    Drilling,
    /// `errors.png`: Figure 5.8 (Snap-In) or 5.11 (Path Switch).
    Errors,
    /// `beliefs.png`: Figure 5.10 (Path Switch only).
    Beliefs,
    /// `force_estimate.png`: estimated vs. true external force.
    ForceEstimate,
}

impl Figure {
    /// Every figure, in the order they are drawn.
    pub const ALL: [Figure; 7] = [
        Figure::Trajectory3d,
        Figure::TeachIn,
        Figure::Weights,
        Figure::Drilling,
        Figure::Errors,
        Figure::Beliefs,
        Figure::ForceEstimate,
    ];

    /// The file name (stable).
    pub fn file_name(self) -> &'static str {
        match self {
            Figure::Trajectory3d => "trajectory_3d.png",
            Figure::TeachIn => "teach_in.png",
            Figure::Weights => "weights.png",
            Figure::Drilling => "drilling.png",
            Figure::Errors => "errors.png",
            Figure::Beliefs => "beliefs.png",
            Figure::ForceEstimate => "force_estimate.png",
        }
    }

    /// The file name in `format` (`errors.png`, `errors.svg`).
    pub fn file_name_in(self, format: Format) -> String {
        format!("{}.{}", self.stem(), format.extension())
    }

    /// The file name without its extension (`errors`).
    pub fn stem(self) -> &'static str {
        let name = self.file_name();
        name.strip_suffix(".png").unwrap_or(name)
    }

    /// The figure whose file name (with or without `.png` or `.svg`) is `name`.
    pub fn from_name(name: &str) -> Option<Figure> {
        let stem = name
            .strip_suffix(".png")
            .or_else(|| name.strip_suffix(".svg"))
            .unwrap_or(name);
        Figure::ALL
            .into_iter()
            .find(|f| f.file_name().strip_suffix(".png") == Some(stem))
    }
}

impl std::fmt::Display for Figure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.file_name())
    }
}

/// The file format of the figures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum Format {
    /// 8-bit RGB PNG (the default).
    #[default]
    Png,
    /// SVG: vector graphics of the same size in pixels, every series a `<polyline>`, text as
    /// `<text>` (font family `sans-serif`).
    Svg,
}

impl Format {
    /// The file extension (`png`, `svg`).
    pub fn extension(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
        }
    }
}

/// A figure format name that is neither `png` nor `svg`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown figure format {0:?} (allowed: png, svg)")]
pub struct UnknownFormat(pub String);

impl std::str::FromStr for Format {
    type Err = UnknownFormat;
    fn from_str(s: &str) -> Result<Self, UnknownFormat> {
        match s.trim().to_ascii_lowercase().as_str() {
            "png" => Ok(Format::Png),
            "svg" => Ok(Format::Svg),
            _ => Err(UnknownFormat(s.to_string())),
        }
    }
}

/// What to draw and how large: `PlotOptions::default().size(1200, 900)`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PlotOptions {
    /// Image width in pixels (every figure; default 1600 x 1200).
    pub width: u32,
    /// Image height in pixels (see `width`).
    pub height: u32,
    /// The figures to draw, if the recording has what they need (default: all).
    pub figures: Vec<Figure>,
    /// Force arrows in the trajectory figure: at most one per this many seconds
    /// (default 0.5) ...
    pub force_arrow_period: f64,
    /// ... where the estimated force exceeds this many newtons (default 5, the interaction threshold
    /// of Section 4.2.1).
    pub force_arrow_threshold: f64,
    /// The file format (default PNG).
    pub format: Format,
}

impl Default for PlotOptions {
    fn default() -> Self {
        PlotOptions {
            width: 1600,
            height: 1200,
            figures: Figure::ALL.to_vec(),
            force_arrow_period: 0.5,
            force_arrow_threshold: 5.0,
            format: Format::Png,
        }
    }
}

impl PlotOptions {
    /// Image size in pixels.
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.width = width;
        self.height = height;
        self
    }

    /// The file format.
    pub fn format(mut self, format: Format) -> Self {
        self.format = format;
        self
    }

    /// Only these figures.
    pub fn figures(mut self, figures: impl IntoIterator<Item = Figure>) -> Self {
        self.figures = figures.into_iter().collect();
        self
    }

    fn validate(&self) -> Result<(), PlotError> {
        const MIN: u32 = 320;
        const MAX: u32 = 10_000;
        if !(MIN..=MAX).contains(&self.width) || !(MIN..=MAX).contains(&self.height) {
            return Err(PlotError::InvalidOptions(format!(
                "image size {} x {} is outside {MIN}..={MAX} pixels per side",
                self.width, self.height
            )));
        }
        if !(self.force_arrow_period.is_finite() && self.force_arrow_period >= 0.0) {
            return Err(PlotError::InvalidOptions(format!(
                "force_arrow_period {} is not a non-negative number of seconds",
                self.force_arrow_period
            )));
        }
        if self.force_arrow_threshold.is_nan() {
            return Err(PlotError::InvalidOptions("force_arrow_threshold is NaN".into()));
        }
        Ok(())
    }
}

/// A figure that was not drawn, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SkippedFigure {
    /// The figure.
    pub figure: Figure,
    /// Why it was not drawn (what the recording lacks).
    pub reason: String,
}

/// What [`plot_run_report`] did.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PlotReport {
    /// The written figures with their panels' pixel layout, in [`Figure::ALL`] order.
    pub figures: Vec<FigureLayout>,
    /// The requested figures that were not drawn.
    pub skipped: Vec<SkippedFigure>,
    /// The controller mode the figures were chosen for (`snap_in`, `path_switch`, ...).
    pub mode: Option<String>,
    /// Messages read.
    pub messages: usize,
    /// Set when the recording ended early (unfinished or damaged): the reader's error after
    /// the last message that could be read.
    pub truncated: Option<String>,
    /// Topics some of whose messages could not be decoded (those messages are left out).
    pub decode_errors: Vec<DecodeErrors>,
}

impl PlotReport {
    /// The written files.
    pub fn written(&self) -> Vec<PathBuf> {
        self.figures.iter().map(|f| f.path.clone()).collect()
    }
}

/// Reads the recording `mcap` and writes every figure it has the data for into `out_dir`
/// (created if missing), with the default [`PlotOptions`]. Returns the written files.
pub fn plot_run(mcap: &Path, out_dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    plot_run_with(mcap, out_dir, &PlotOptions::default())
}

/// [`plot_run`] with options.
pub fn plot_run_with(mcap: &Path, out_dir: &Path, options: &PlotOptions) -> Result<Vec<PathBuf>, PlotError> {
    plot_run_report(mcap, out_dir, options).map(|r| r.written())
}

/// [`plot_run_with`], reporting skipped figures, truncation, decoding problems and each
/// figure's panel layout.
pub fn plot_run_report(mcap: &Path, out_dir: &Path, options: &PlotOptions) -> Result<PlotReport, PlotError> {
    options.validate()?;
    style::register_font()?;
    let rec = record::Recording::read(mcap)?;
    std::fs::create_dir_all(out_dir).map_err(|source| PlotError::CreateDir {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let mode = rec.mode();
    let t_range = rec.time_range().unwrap_or((0.0, 1.0));
    let t_range = if t_range.1 > t_range.0 {
        t_range
    } else {
        (t_range.0, t_range.0 + 1.0)
    };
    let sizes = style::Sizes::for_size(options.width, options.height);
    let mut wanted = options.figures.clone();
    wanted.sort_unstable();
    wanted.dedup();

    // Assemble every figure's data first (cheap), then draw and encode them on up to two
    // threads (the expensive part).
    enum Job {
        Trajectory(trajectory::Trajectory),
        Series(timeseries::TimeFigure),
    }
    let mut jobs = Vec::new();
    let mut skipped = Vec::new();
    for figure in wanted {
        let job = match figure {
            Figure::Trajectory3d => trajectory::Trajectory::from_recording(&rec, mode, options)
                .map(Job::Trajectory)
                .ok_or_else(|| "the recording has no /robot/tcp messages".to_string()),
            Figure::TeachIn => figures::teach_in(&rec, t_range, sizes).map(Job::Series),
            Figure::Weights => figures::weights(&rec, mode, t_range, sizes).map(Job::Series),
            Figure::Drilling => figures::drilling(&rec, mode, t_range, sizes).map(Job::Series),
            Figure::Errors => figures::errors(&rec, mode, t_range, sizes).map(Job::Series),
            Figure::Beliefs => figures::beliefs(&rec, mode, t_range, sizes).map(Job::Series),
            Figure::ForceEstimate => figures::force_estimate(&rec, mode, t_range, sizes).map(Job::Series),
        };
        match job {
            Ok(job) => jobs.push((figure, job)),
            Err(reason) => skipped.push(SkippedFigure { figure, reason }),
        }
    }
    struct Drawing<'a>(&'a Job, style::Sizes);
    impl canvas::Draw for Drawing<'_> {
        fn draw<DB: plotters::prelude::DrawingBackend>(
            &self,
            area: &canvas::Area<DB>,
        ) -> canvas::DrawResult<Vec<PanelLayout>> {
            match self.0 {
                Job::Trajectory(t) => trajectory::draw(area, t, self.1),
                Job::Series(s) => timeseries::draw(area, s, self.1),
            }
        }
    }
    let (w, h) = (options.width, options.height);
    let render = |(figure, job): &(Figure, Job)| -> Result<FigureLayout, PlotError> {
        let path = out_dir.join(figure.file_name_in(options.format));
        let panels = canvas::render(&path, w, h, options.format, &Drawing(job, sizes))?;
        Ok(FigureLayout {
            figure: *figure,
            path,
            width: w,
            height: h,
            panels,
        })
    };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).clamp(1, 2);
    let results: Vec<Result<FigureLayout, PlotError>> = if threads > 1 && jobs.len() > 1 {
        let half = jobs.len().div_ceil(2);
        let (a, b) = jobs.split_at(half);
        std::thread::scope(|s| {
            let other = s.spawn(|| b.iter().map(render).collect::<Vec<_>>());
            let mut out: Vec<_> = a.iter().map(render).collect();
            match other.join() {
                Ok(rest) => out.extend(rest),
                Err(panic) => std::panic::resume_unwind(panic),
            }
            out
        })
    } else {
        jobs.iter().map(render).collect()
    };
    let figures = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    Ok(PlotReport {
        figures,
        skipped,
        mode: mode.map(|m| m.as_str().to_string()),
        messages: rec.messages,
        truncated: rec.truncated,
        decode_errors: rec.decode_errors,
    })
}
