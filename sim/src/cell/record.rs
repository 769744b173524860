//! The cell's recording: the run's setup and static scene, the MCAP file, the events in `/log`.

use std::path::Path as FsPath;

use pathsnap_control::Path;
use pathsnap_recorder::foxglove::LogLevel;

use super::{Cell, Event, EventLevel};
use crate::error::SimError;
use crate::messages::{PanelMsg, SetupMsg};
use crate::recording::{RecordOptions, Recording, Scene};

impl Cell {
    /// Starts recording to an MCAP file (before the first step).
    pub fn record_to(
        &mut self,
        path: &FsPath,
        scenario: &str,
        script: Option<(&str, &str)>,
        options: RecordOptions,
    ) -> Result<(), SimError> {
        if self.steps > 0 {
            return Err(SimError::invalid(
                "recording",
                "started after the first step",
                "before the first step",
            ));
        }
        let setup = SetupMsg {
            scenario: scenario.into(),
            seed: self.config.seed,
            path_names: self.paths.iter().map(|p| p.name().to_string()).collect(),
            path_points: self.paths.iter().map(sample_path).collect(),
            panels: self
                .config
                .panels
                .iter()
                .map(|p| PanelMsg {
                    center: p.center.into(),
                    normal: p.normal.into(),
                    u_axis: p.u_axis.into(),
                    size: [p.width, p.height],
                    thickness: p.thickness,
                })
                .collect(),
            controller_inertia: self.config.controller_inertia.name().into(),
            plant_inertia: self.config.plant_inertia.name().into(),
            tool: self.config.tool.name().into(),
            params: serde_json::to_value(self.ctrl.params()).unwrap_or(serde_json::Value::Null),
        };
        let scene = Scene {
            path_names: setup.path_names.clone(),
            path_points: setup.path_points.clone(),
            panels: setup.panels.clone(),
        };
        let model = self.plant.model().clone();
        self.recording = Some(Recording::start(path, model, setup, scene, script, options)?);
        for e in self.events.clone() {
            self.send_log(&e)?;
        }
        Ok(())
    }

    /// Ends the recording (waits for the writer); returns the message count.
    pub fn finish_recording(&mut self) -> Result<Option<u64>, SimError> {
        match self.recording.take() {
            Some(r) => r.finish().map(Some),
            None => Ok(None),
        }
    }

    pub(super) fn send_log(&mut self, e: &Event) -> Result<(), SimError> {
        if let Some(r) = &mut self.recording {
            let level = match e.level {
                EventLevel::Info => LogLevel::Info,
                EventLevel::Warning => LogLevel::Warning,
                EventLevel::Error => LogLevel::Error,
            };
            let name: &'static str = match e.source.as_str() {
                "controller" => "controller",
                "drill" => "drill",
                "operator" => "operator",
                "teach_in" => "teach_in",
                "expect" => "expect",
                "script" => "script",
                _ => "cell",
            };
            r.log(e.t, level, name, e.message.clone())?;
        }
        Ok(())
    }
}

/// A path's polyline for plotting: 50 samples.
fn sample_path(p: &Path) -> Vec<[f64; 3]> {
    let (lo, hi) = p.domain();
    (0..=50)
        .map(|k| {
            let s = p.sample(lo + (hi - lo) * k as f64 / 50.0).pos;
            [s.x, s.y, s.z]
        })
        .collect()
}
