//! Simulated time: running, waiting, waiting for a condition.

use rhai::{Dynamic, Engine, FnPtr, NativeCallContext};

use crate::convert::*;
use crate::state::State;

use super::common::*;

pub(super) fn register(e: &mut Engine, st: &St) {
    reg!(e, st, "run", |s, c, secs| {
        let secs = num_in("run seconds", &secs, 0.0, MAX_WAIT, " s")?;
        s.run_for(secs)?;
        unit()
    });
    reg!(e, st, "time", |s, c| Ok(Dynamic::from_float(s.cell()?.t())));
    reg!(e, st, "dt", |s, c| Ok(Dynamic::from_float(s.cell()?.dt())));
    let s2 = st.clone();
    e.register_fn(
        "wait_until",
        move |ctx: NativeCallContext, cond: FnPtr, timeout: Dynamic| -> R<Dynamic> {
            let timeout = num_in("wait_until timeout", &timeout, 0.0, MAX_WAIT, " s")?;
            let t_end = lock(&s2)?.cell()?.t() + timeout;
            loop {
                let ok = cond.call_within_context::<Dynamic>(&ctx, ())?;
                let Ok(ok) = ok.as_bool() else {
                    return fail(format!(
                        "wait_until: the condition must return true or false, got {}",
                        ok.type_name()
                    ));
                };
                if ok {
                    return Ok(Dynamic::from_bool(true));
                }
                let mut s = lock(&s2)?;
                if s.cell()?.t() >= t_end - 1e-9 {
                    return Ok(Dynamic::from_bool(false));
                }
                s.step()?;
            }
        },
    );
}
