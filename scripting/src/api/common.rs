//! What the scenario functions share: the state handle, argument conversion, errors.

use std::cell::RefCell;
use std::rc::Rc;

use nalgebra::{UnitQuaternion, Vector3, Vector6};
use pathsnap_control::{Mode, Preset};
use pathsnap_sim::reference::{self, HOLES};
use pathsnap_sim::{Cell, EventLevel};
use rhai::{Dynamic, NativeCallContext};

use crate::convert::*;
use crate::state::State;

pub(super) type St = Rc<RefCell<State>>;

/// Largest single `run`/`wait` duration [s].
pub(super) const MAX_WAIT: f64 = 3600.0;

pub(super) fn lock(st: &St) -> R<std::cell::RefMut<'_, State>> {
    st.try_borrow_mut()
        .or_else(|_| fail("a scenario function was called from inside another (not supported)"))
}

macro_rules! reg {
    ($engine:expr, $st:expr, $name:literal, |$s:ident, $ctx:ident $(, $arg:ident)*| $body:expr) => {{
        let st = $st.clone();
        $engine.register_fn($name, move |$ctx: NativeCallContext $(, $arg: Dynamic)*| -> R<Dynamic> {
            let _ = &$ctx;
            let mut guard = lock(&st)?;
            let $s: &mut State = &mut guard;
            let _ = &$s;
            $body
        });
    }};
}
pub(super) use reg;

pub(super) fn unit() -> R<Dynamic> {
    Ok(Dynamic::UNIT)
}

/// A path argument: index or name.
pub(super) fn path_index(cell: &Cell, what: &str, d: &Dynamic) -> R<usize> {
    let n = cell.paths().len();
    if let Ok(i) = d.as_int() {
        if i < 0 || i as usize >= n {
            return fail(format!(
                "{what}: path index {i} out of range (0 ..= {}; {n} paths)",
                n as i64 - 1
            ));
        }
        return Ok(i as usize);
    }
    if let Some(s) = d.read_lock::<rhai::ImmutableString>() {
        return match cell.paths().iter().position(|p| p.name() == s.as_str()) {
            Some(i) => Ok(i),
            None => {
                let names: Vec<&str> = cell.paths().iter().map(|p| p.name()).collect();
                fail(format!(
                    "{what}: no path named {:?} (paths: {})",
                    s.as_str(),
                    names.join(", ")
                ))
            }
        };
    }
    fail(format!("{what}: a path is an index or a name, got {}", d.type_name()))
}

pub(super) fn hole(what: &str, d: &Dynamic) -> R<&'static reference::ReferenceHole> {
    let n = int(what, d)?;
    if !(1..=HOLES.len() as i64).contains(&n) {
        return fail(format!("{what}: hole {n} out of range (1 ..= {})", HOLES.len()));
    }
    Ok(&HOLES[n as usize - 1])
}

/// A mode of its name and, for `path_following`, its 0-based path ([`Mode::from_name`]), with
/// the scenario's messages.
pub(crate) fn mode_of(what: &str, name: &str, path: Option<usize>) -> R<Mode> {
    Mode::from_name(name, path).or_else(|_| match name {
        "path_following" => fail(format!("{what}: path_following needs a path: mode(\"path_following\", 0)")),
        _ => fail(format!(
            "{what}: unknown mode {name:?} (gravity_compensation, snap_in, orientation_snap, path_switch, path_following)"
        )),
    })
}

pub(crate) fn preset_of(what: &str, name: &str) -> R<Preset> {
    name.parse::<Preset>().or_else(|e| fail(format!("{what}: {e}")))
}

pub(super) fn sim<T>(what: &str, r: Result<T, pathsnap_sim::SimError>) -> R<T> {
    r.or_else(|e| fail(format!("{what}: {e}")))
}

pub(super) fn tcp_target(cell: &Cell) -> (Vector3<f64>, UnitQuaternion<f64>) {
    let t = cell.t();
    cell.operator().grip_target(t).unwrap_or_else(|| {
        let tcp = cell.tcp();
        (tcp.pos, tcp.rot)
    })
}

pub(super) fn wrench_arr(w: &Vector6<f64>) -> Dynamic {
    arr(w.as_slice())
}

pub(super) fn push_opts(d: &Dynamic) -> R<(f64, f64, f64, f64)> {
    #[derive(serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct O {
        ramp: f64,
        hold: Option<f64>,
        down: f64,
        noise: f64,
    }
    let o = options(
        "push options",
        d,
        O {
            ramp: 0.5,
            hold: None,
            down: 0.5,
            noise: 0.0,
        },
    )?;
    let hold = o.hold.unwrap_or(f64::INFINITY);
    Ok((o.ramp, hold, o.down, o.noise))
}

/// Runs until `done(cell)` or the timeout; returns whether it finished.
pub(super) fn run_until(st: &St, timeout: f64, done: impl Fn(&Cell) -> bool) -> R<bool> {
    let mut s = lock(st)?;
    let t_end = s.cell()?.t() + timeout;
    loop {
        let cell = s.cell()?;
        if done(cell) {
            return Ok(true);
        }
        if cell.t() >= t_end - 1e-9 {
            return Ok(false);
        }
        s.step()?;
    }
}

pub(super) fn record_expectation(s: &mut State, ctx: &NativeCallContext, ok: bool, msg: String) -> R<Dynamic> {
    let t = s.cell.as_ref().map_or(0.0, |c| c.t());
    let at = s.at(ctx.call_position());
    if ok {
        s.expectations.passed += 1;
    } else {
        s.expectations.failed += 1;
        let m = format!("{at}: t = {t:.3} s: {msg}");
        s.expectations.messages.push(m.clone());
        if let Some(c) = s.cell.as_mut() {
            c.event(EventLevel::Error, "expect", format!("expectation failed: {m}"));
        }
    }
    Ok(Dynamic::from_bool(ok))
}
