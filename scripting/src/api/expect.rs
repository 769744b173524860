//! Expectations: checks that count in `summary.json`.

use pathsnap_sim::EventLevel;
use rhai::{Dynamic, Engine, NativeCallContext};

use crate::convert::*;
use crate::state::State;

use super::common::*;

pub(super) fn register(e: &mut Engine, st: &St) {
    reg!(e, st, "expect", |s, ctx, cond, msg| {
        let ok = boolean("expect condition", &cond)?;
        let msg = string("expect message", &msg)?;
        record_expectation(s, &ctx, ok, msg)
    });
    reg!(e, st, "expect_near", |s, ctx, a, b, tol, msg| {
        let (a, b) = (num("expect_near value", &a)?, num("expect_near expected", &b)?);
        let tol = num_in("expect_near tolerance", &tol, 0.0, f64::MAX, "")?;
        let msg = string("expect_near message", &msg)?;
        let ok = (a - b).abs() <= tol;
        record_expectation(s, &ctx, ok, format!("{msg}: {a} is not within {tol} of {b}"))
    });
    reg!(e, st, "expect_below", |s, ctx, x, limit, msg| {
        let (x, limit) = (num("expect_below value", &x)?, num("expect_below limit", &limit)?);
        let msg = string("expect_below message", &msg)?;
        record_expectation(s, &ctx, x <= limit, format!("{msg}: {x} > {limit}"))
    });
    reg!(e, st, "expect_above", |s, ctx, x, limit, msg| {
        let (x, limit) = (num("expect_above value", &x)?, num("expect_above limit", &limit)?);
        let msg = string("expect_above message", &msg)?;
        record_expectation(s, &ctx, x >= limit, format!("{msg}: {x} < {limit}"))
    });
    reg!(e, st, "note", |s, ctx, msg| {
        let text = msg.to_string();
        let at = s.at(ctx.call_position());
        s.cell()?.event(EventLevel::Info, "script", format!("{at}: {text}"));
        unit()
    });
}
