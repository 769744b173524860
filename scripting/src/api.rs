//! The scenario API registered in the Rhai engine. Every function is documented with a
//! runnable example in `scenarios/README.md` (a test runs them). Conventions:
//!
//! * positions in metres, base frame; orientations as Euler angles `[phi, theta, psi]` in
//!   degrees with `R = R_z(phi) R_y(theta) R_z(psi)` (the Orientation Snap grid's angles);
//!   forces in N, torques in Nm, times in s;
//! * a `path` argument is a 0-based index (the order of the tasks, of `summary.json` and of
//!   the MCAP arrays) or a path name; holes and panels are numbered from 1 as in the thesis;
//! * numbers may be written as integers or floats; every number is checked where it enters
//!   (non-finite or out of range: an error naming the argument).

mod common;
mod control;
mod drilling;
mod expect;
mod operator;
mod queries;
mod setup;
mod time;

use std::cell::RefCell;
use std::rc::Rc;

use rhai::Engine;

use crate::state::State;
pub(crate) use common::{mode_of, preset_of};

pub(crate) fn register(engine: &mut Engine, st: &Rc<RefCell<State>>) {
    setup::register(engine, st);
    control::register(engine, st);
    operator::register(engine, st);
    drilling::register(engine, st);
    time::register(engine, st);
    queries::register(engine, st);
    expect::register(engine, st);
}
