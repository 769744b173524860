//! Following a run step by step: a host's [`StepHook`] sees the cell after every control
//! step; an [`Observer`] adds what happened since the step before (the new events) and the
//! expectations failed so far. A host that reports the run as one row per communication point
//! (the outputs at `t = 0`, then after every step) builds them with [`run_rows`]: the cell FMU
//! streams them from its worker thread, a native reference run collects the same rows on the
//! calling thread ([`collect_rows`]).

use std::cell::RefCell;
use std::path::Path;
use std::rc::Rc;

use pathsnap_sim::{Cell, Event, EventLevel};

use crate::{ErrorKind, Override, RunOptions, RunReport, Scenario, ScenarioError, StepHook};

/// What a host sees of one control step besides the cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observed<'a> {
    /// Steps observed before this one (0: the scenario's first control step).
    pub index: u64,
    /// The events logged since the step before (at the first step: since the start, e.g. a
    /// load-data identification's).
    pub events: &'a [Event],
    /// The scenario's failed expectations so far (each logs an error event of source
    /// `expect`); expectations after the last step are only in the run's summary.
    pub expectations_failed: u64,
}

/// Follows a run from its step hook (see the [module docs](self)).
#[derive(Debug, Clone, Default)]
pub struct Observer {
    steps: u64,
    events_seen: usize,
    expectations_failed: u64,
}

impl Observer {
    /// Observes the cell after a step.
    pub fn observe<'a>(&mut self, cell: &'a Cell) -> Observed<'a> {
        let events = cell.events().get(self.events_seen..).unwrap_or_default();
        let failed = events
            .iter()
            .filter(|e| e.source == "expect" && e.level == EventLevel::Error)
            .count();
        self.expectations_failed += failed as u64;
        self.events_seen = cell.events().len();
        self.steps += 1;
        Observed {
            index: self.steps - 1,
            events,
            expectations_failed: self.expectations_failed,
        }
    }

    /// The cell's events observed so far (those after it are the run's last, in
    /// [`RunReport::events`]).
    pub fn events_seen(&self) -> usize {
        self.events_seen
    }
}

/// A run that [`run_observed`] followed.
#[derive(Debug, Clone)]
pub struct ObservedRun {
    /// The run's report.
    pub report: RunReport,
    /// The cell's events observed at its steps; those after the last step are
    /// `report.events[events_seen..]`.
    pub events_seen: usize,
}

/// Runs `sc` with `opts` and a step hook that calls `f` with the cell and what an
/// [`Observer`] sees of it after every control step. `f` says whether the run goes on; an
/// error of `f` stops it and is returned instead of the run.
pub fn run_observed<E: From<ScenarioError> + 'static>(
    sc: &Scenario,
    opts: RunOptions,
    mut f: impl FnMut(&Cell, Observed<'_>) -> Result<bool, E> + 'static,
) -> Result<ObservedRun, E> {
    let state = Rc::new(RefCell::new((0, None)));
    let s = state.clone();
    let mut observer = Observer::default();
    let hook: StepHook = Box::new(move |cell: &Cell| {
        let o = observer.observe(cell);
        s.borrow_mut().0 = observer.events_seen();
        f(cell, o).unwrap_or_else(|e| {
            s.borrow_mut().1 = Some(e);
            false
        })
    });
    let report = sc.run(RunOptions {
        step_hook: Some(hook),
        ..opts
    })?;
    match state.take() {
        (_, Some(e)) => Err(e),
        (events_seen, None) => Ok(ObservedRun { report, events_seen }),
    }
}

/// Runs `sc` with `opts` and gives `sink` one row per communication point with the events
/// since the one before: first the row at `t = 0`, `row(cell, None)` (built at the first step,
/// so from what the cell keeps of its start, e.g. its initial readout; no events), then
/// `row(cell, Some(observed))` after every step. `sink` returning false stops the run (its
/// report then ends interrupted); an error of `row` stops it and is returned instead.
pub fn run_rows<R, E: From<ScenarioError> + 'static>(
    sc: &Scenario,
    opts: RunOptions,
    mut row: impl FnMut(&Cell, Option<Observed<'_>>) -> Result<R, E> + 'static,
    mut sink: impl FnMut(R, &[Event]) -> bool + 'static,
) -> Result<ObservedRun, E> {
    run_observed(sc, opts, move |cell, o| {
        if o.index == 0 && !sink(row(cell, None)?, &[]) {
            return Ok(false);
        }
        Ok(sink(row(cell, Some(o))?, o.events))
    })
}

/// The rows of a run that [`collect_rows`] collected.
#[derive(Debug, Clone)]
pub struct CollectedRun<R> {
    /// The row at `t = 0` and one after every step.
    pub rows: Vec<R>,
    /// The run's report.
    pub report: RunReport,
}

impl<R> CollectedRun<R> {
    /// The run was stopped (after its `max_steps`, or interrupted), not ended by its script.
    pub fn stopped(&self) -> bool {
        matches!(&self.report.error, Some(e) if e.kind == ErrorKind::Interrupted)
    }
}

/// [`run_rows`] on this thread, collecting the rows, for at most `max_steps` steps (then the
/// run is stopped, as a host stops following it; the first step is always taken, since the
/// row at `t = 0` is built there).
pub fn collect_rows<R: 'static, E: From<ScenarioError> + 'static>(
    sc: &Scenario,
    opts: RunOptions,
    max_steps: Option<u64>,
    row: impl FnMut(&Cell, Option<Observed<'_>>) -> Result<R, E> + 'static,
) -> Result<CollectedRun<R>, E> {
    let rows = Rc::new(RefCell::new(Vec::new()));
    let r = rows.clone();
    let report = run_rows(sc, opts, row, move |row, _| {
        let mut rows = r.borrow_mut();
        rows.push(row);
        let steps = rows.len() as u64 - 1;
        steps == 0 || max_steps.is_none_or(|m| steps < m)
    })?
    .report;
    Ok(CollectedRun {
        rows: rows.take(),
        report,
    })
}

/// Runs the scenario file `scenario` on this thread with `overrides`, `seed` and the step
/// hook `hook`, recording nothing and writing no files.
pub fn run_hooked(
    scenario: &Path,
    overrides: Vec<Override>,
    seed: u64,
    hook: StepHook,
) -> Result<RunReport, ScenarioError> {
    Scenario::load(scenario)?.run(RunOptions {
        record: false,
        seed: Some(seed),
        overrides,
        step_hook: Some(hook),
        ..RunOptions::default()
    })
}

#[cfg(test)]
mod tests {
    use std::cell::RefCell;
    use std::rc::Rc;

    use super::*;

    #[test]
    fn each_event_is_observed_once_at_the_step_after_it_with_the_failed_expectations_so_far() {
        let dir = std::env::temp_dir().join(format!("pathsnap_observe_{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let script = dir.join("observed.rhai");
        let text = "run(0.002); note(\"a\"); expect(false, \"one\"); run(0.002); expect(false, \"two\"); \
                    expect(true, \"fine\"); note(\"b\"); run(0.001); expect(false, \"after the last step\");";
        std::fs::write(&script, text).expect("script");
        let seen = Rc::new(RefCell::new(Vec::new()));
        let s = seen.clone();
        let mut observer = Observer::default();
        let hook: StepHook = Box::new(move |cell: &Cell| {
            let o = observer.observe(cell);
            let sources: Vec<String> = o.events.iter().map(|e| e.source.clone()).collect();
            s.borrow_mut()
                .push((o.index, sources, o.expectations_failed, observer.events_seen()));
            true
        });
        let report = run_hooked(&script, Vec::new(), 0, hook).expect("ran");
        let seen = seen.take();
        assert_eq!(seen.len(), 5, "one observation per control step");
        let index: Vec<u64> = seen.iter().map(|s| s.0).collect();
        assert_eq!(index, [0, 1, 2, 3, 4]);
        // The note and the failed expectation after step 2 show up at step 3, the next two
        // events at step 5; expectations count when they fail.
        let at = |k: usize| (seen[k].1.iter().map(String::as_str).collect::<Vec<_>>(), seen[k].2);
        assert_eq!(at(1), (vec![], 0));
        assert_eq!(at(2), (vec!["script", "expect"], 1));
        assert_eq!(at(3), (vec![], 1));
        assert_eq!(at(4), (vec!["expect", "script"], 2));
        // Every event is seen once, in order; the last failure comes after the last step.
        let observed: Vec<&str> = seen.iter().flat_map(|s| s.1.iter().map(String::as_str)).collect();
        let all: Vec<&str> = report.events.iter().map(|e| e.source.as_str()).collect();
        assert_eq!(seen[4].3, observed.len());
        assert_eq!(&all[..observed.len()], observed.as_slice());
        assert_eq!(&all[observed.len()..], ["expect"]);
        assert_eq!(report.summary.expectations.failed, 3);
        let ending = report.ending();
        let start = format!(
            "scenario finished at t = {} s: expectation_failed; expectations: 1 passed, 3 failed (",
            report.summary.sim_time_s
        );
        assert!(
            ending.starts_with(&start) && ending.ends_with(": after the last step)"),
            "{ending}"
        );
        assert_eq!(ending.matches("; ").count(), 3, "the three messages: {ending}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn an_observed_run_stops_when_the_host_says_so_or_fails() {
        let sc = Scenario::compile(Path::new("inline.rhai"), "run(1.0);", crate::Limits::default()).expect("compiles");
        let opts = || RunOptions {
            record: false,
            ..RunOptions::default()
        };
        let calls = Rc::new(RefCell::new(0));
        let c = calls.clone();
        let stop_at = |k| move |_: &Cell, o: Observed<'_>| Ok::<_, ScenarioError>(o.index < k);
        let run = run_observed(&sc, opts(), stop_at(4)).expect("ran");
        assert_eq!(run.report.error.as_ref().map(|e| e.kind), Some(ErrorKind::Interrupted));
        assert!(
            (run.report.summary.sim_time_s - 0.005).abs() < 1e-12,
            "stopped after its 5th step"
        );
        assert_eq!(
            run.report.ending().split(':').nth(1),
            Some(" interrupted; expectations")
        );
        #[derive(Debug, PartialEq)]
        enum Host {
            Refused(u64),
            Scenario,
        }
        impl From<ScenarioError> for Host {
            fn from(_: ScenarioError) -> Host {
                Host::Scenario
            }
        }
        let refuse = move |_: &Cell, o: Observed<'_>| {
            *c.borrow_mut() += 1;
            if o.index == 2 {
                Err(Host::Refused(o.index))
            } else {
                Ok(true)
            }
        };
        assert_eq!(run_observed(&sc, opts(), refuse).map(|_| ()), Err(Host::Refused(2)));
        assert_eq!(*calls.borrow(), 3, "no step after the error");
        let bad = RunOptions {
            overrides: vec![Override::parse("no_such_setting=1").expect("syntax")],
            ..opts()
        };
        let go_on = |_: &Cell, _: Observed<'_>| Ok::<_, Host>(true);
        assert_eq!(run_observed(&sc, bad, go_on).map(|_| ()), Err(Host::Scenario));
    }

    #[test]
    fn collected_rows_are_one_at_the_start_and_one_per_step_up_to_max_steps() {
        let sc = Scenario::compile(
            Path::new("rows.rhai"),
            "run(0.004); note(\"end\"); run(0.001);",
            crate::Limits::default(),
        )
        .expect("compiles");
        let opts = || RunOptions {
            record: false,
            ..RunOptions::default()
        };
        // The row: which step (None at t = 0), the cell's time and step count.
        let row =
            |cell: &Cell, o: Option<Observed<'_>>| Ok::<_, ScenarioError>((o.map(|o| o.index), cell.t(), cell.steps()));
        let run = collect_rows(&sc, opts(), None, row).expect("ran");
        assert!(!run.stopped() && run.report.error.is_none(), "{:?}", run.report.error);
        let index: Vec<Option<u64>> = run.rows.iter().map(|r| r.0).collect();
        assert_eq!(index, [None, Some(0), Some(1), Some(2), Some(3), Some(4)]);
        // Every row after a step sees the cell after that step; the first one is built there.
        for (k, &(_, t, steps)) in run.rows.iter().enumerate() {
            assert_eq!(steps, k.max(1) as u64, "row {k}");
            assert!((t - steps as f64 * 1e-3).abs() < 1e-12, "row {k}: t = {t}");
        }
        // Stopped after `max_steps` steps, even at the script's last one; not stopped when the
        // script ends first.
        for (max, rows, stopped) in [
            (Some(2), 3, true),
            (Some(0), 2, true),
            (Some(5), 6, true),
            (Some(6), 6, false),
        ] {
            let run = collect_rows(&sc, opts(), max, row).expect("ran");
            assert_eq!(run.rows.len(), rows, "max_steps {max:?}");
            assert_eq!(run.stopped(), stopped, "max_steps {max:?}: {:?}", run.report.error);
        }
        // The sink sees each row with the events since the row before; a failing row stops it.
        let seen = Rc::new(RefCell::new(Vec::new()));
        let s = seen.clone();
        let sink = move |r: (Option<u64>, f64, u64), events: &[Event]| {
            s.borrow_mut()
                .push((r.0, events.iter().map(|e| e.message.clone()).collect::<Vec<_>>()));
            true
        };
        run_rows(&sc, opts(), row, sink).expect("ran");
        let notes: Vec<(Option<u64>, Vec<String>)> = seen.take().into_iter().filter(|r| !r.1.is_empty()).collect();
        assert_eq!(notes, [(Some(4), vec!["rows.rhai:1:13: end".to_string()])]);
        let refused = ScenarioError {
            kind: ErrorKind::Runtime,
            location: "the host".to_string(),
            message: "refused".to_string(),
        };
        let e = refused.clone();
        let fail = move |_: &Cell, o: Option<Observed<'_>>| o.map(|_| ()).ok_or_else(|| e.clone());
        assert_eq!(
            collect_rows(&sc, opts(), None, fail).map(|r| r.rows),
            Err(refused),
            "the row at t = 0 failed"
        );
    }
}
