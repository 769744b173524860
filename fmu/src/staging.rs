//! Staged run-time changes of tunable parameters: checked alone when set, applied as one at
//! the next tick, rolled back as one if the whole is refused.
//!
//! A model with tunable parameters (or inputs it configures itself from, kept in its
//! [`ParamStore`]) that must see the changes of one communication point together keeps a
//! [`Staged`] next to its store:
//!
//! * each setter checks the new value on its own in [`Parametrized::parameter_changed`] (an
//!   error refuses it and the store puts the old value back) and stages it: [`Staged::stage`]
//!   says whether the store now differs from what the model runs on, [`Staged::check_and_stage`]
//!   does both with the messages an FMU user sees;
//! * the next tick calls [`Staged::commit`] with a closure that applies the store to the model,
//!   given the store and the applied one (to see what changed). If it succeeds, the store is
//!   the applied one; if it fails, the store goes back to the applied values (every change of
//!   that communication point is dropped, the model runs on as before) and the error says so.
//!   With nothing staged, `commit` does nothing and allocates nothing;
//! * whatever makes the store the model's configuration without a commit (leaving
//!   initialization mode, restoring an FMU state) calls [`Staged::reset`].
//!
//! ```ignore
//! fn parameter_changed(&mut self, vr: ValueRef) -> Result<(), FmuError> {
//!     self.staged.check_and_stage(&self.params, vr, &self.logger, || check_alone(&self.params, vr))
//! }
//! fn tick(&mut self, tick: &Tick) -> Result<(), StepError> {
//!     self.staged.commit(&mut self.params, |params, applied| self.model.configure(params))?;
//!     // ... step
//! }
//! ```
//!
//! [`Parametrized::parameter_changed`]: crate::params::Parametrized::parameter_changed

use crate::adapter::log_event;
use crate::error::FmuError;
use crate::params::ParamStore;
use crate::variables::ValueRef;
use crate::{Logger, Value};

/// The parameters a model was last configured with, and whether the store holds changes since.
#[derive(Debug, Clone, PartialEq)]
pub struct Staged {
    applied: ParamStore,
    pending: bool,
}

impl Staged {
    /// Nothing staged: `params` is what the model runs on.
    pub fn new(params: &ParamStore) -> Staged {
        Staged {
            applied: params.clone(),
            pending: false,
        }
    }

    /// Drops whatever was staged: `params` is now what the model runs on.
    pub fn reset(&mut self, params: &ParamStore) {
        self.applied.clone_from(params);
        self.pending = false;
    }

    /// The parameters the model was last configured with.
    pub fn applied(&self) -> &ParamStore {
        &self.applied
    }

    /// The store holds changes the next [`Staged::commit`] applies.
    pub fn is_pending(&self) -> bool {
        self.pending
    }

    /// A value of `params` changed and passed its own check: the change is staged if `params`
    /// now differs from the applied parameters (setting a value back un-stages it). Whether a
    /// change is staged.
    pub fn stage(&mut self, params: &ParamStore) -> bool {
        self.pending = *params != self.applied;
        self.pending
    }

    /// The parameter `vr` of `params` has just changed: `check()` tests the value on its own
    /// (an error refuses it, "'NAME' = VALUE rejected: REASON", and the caller's store puts the
    /// old value back), then the change is staged ([`Staged::stage`]) and, if it is, the
    /// category `logEvents` gets "'NAME' = VALUE: applied with the other changes of this
    /// communication point at the next tick".
    pub fn check_and_stage(
        &mut self,
        params: &ParamStore,
        vr: ValueRef,
        logger: &Logger,
        check: impl FnOnce() -> Result<(), FmuError>,
    ) -> Result<(), FmuError> {
        let name = params.name(vr).unwrap_or("?");
        let shown = match params.value(vr) {
            Some(Value::Real(x)) => x.to_string(),
            Some(v) => v.to_string(),
            None => String::new(),
        };
        if let Err(e) = check() {
            return Err(FmuError::new(format!("'{name}' = {shown} rejected: {}", e.message())));
        }
        if self.stage(params) {
            log_event(logger, || {
                format!(
                    "'{name}' = {shown}: applied with the other changes of this communication point at the next tick"
                )
            });
        }
        Ok(())
    }

    /// Applies the staged changes as one: `apply(params, applied)` configures the model.
    /// `Ok(None)` if nothing was staged (`apply` is not called). On success `params` is the
    /// applied store (`Ok(Some(..))` with what `apply` returned); on error `params` gets the
    /// applied values back, nothing stays staged, and the error names the reason:
    /// "the changes set since the last communication point were refused, nothing changed:
    /// REASON".
    pub fn commit<T>(
        &mut self,
        params: &mut ParamStore,
        apply: impl FnOnce(&ParamStore, &ParamStore) -> Result<T, FmuError>,
    ) -> Result<Option<T>, FmuError> {
        if !std::mem::take(&mut self.pending) {
            return Ok(None);
        }
        match apply(params, &self.applied) {
            Ok(v) => {
                self.applied.clone_from(params);
                Ok(Some(v))
            }
            Err(e) => {
                params.clone_from(&self.applied);
                Err(FmuError::new(format!(
                    "the changes set since the last communication point were refused, nothing changed: {}",
                    e.message()
                )))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ParamKey;
    use std::sync::OnceLock;

    fn keys() -> &'static [ParamKey] {
        static KEYS: OnceLock<Vec<ParamKey>> = OnceLock::new();
        KEYS.get_or_init(|| {
            let key = |vr, name: &str, start| ParamKey {
                vr,
                name: name.into(),
                start,
            };
            vec![key(1, "k", Value::Real(1.0)), key(2, "preset", Value::from("a"))]
        })
    }

    /// A model configured from the store: `k` must stay below 10 unless `preset` is "wide".
    #[derive(Debug, Default, PartialEq)]
    struct Model {
        k: f64,
        configured: usize,
    }

    fn configure(m: &mut Model, p: &ParamStore) -> Result<f64, FmuError> {
        let k = p.real("k")?;
        if k >= 10.0 && p.string("preset")? != "wide" {
            return Err(FmuError::new(format!("k = {k} needs preset 'wide'")));
        }
        (m.k, m.configured) = (k, m.configured + 1);
        Ok(k)
    }

    #[test]
    fn nothing_staged_commits_nothing_and_setting_a_value_back_unstages_it() {
        let mut params = ParamStore::new(keys());
        let mut s = Staged::new(&params);
        let mut m = Model::default();
        assert!(!s.is_pending());
        assert_eq!(s.commit(&mut params, |p, _| configure(&mut m, p)), Ok(None));
        assert_eq!(m, Model::default(), "apply is not called");
        params.set("k", Value::Real(3.0)).expect("k");
        assert!(s.stage(&params));
        params.set("k", Value::Real(1.0)).expect("k");
        assert!(!s.stage(&params), "the store equals the applied one again");
        assert_eq!(s.commit(&mut params, |p, _| configure(&mut m, p)), Ok(None));
        assert_eq!(m.configured, 0);
    }

    #[test]
    fn the_changes_of_one_communication_point_commit_as_one() {
        let mut params = ParamStore::new(keys());
        let mut s = Staged::new(&params);
        let mut m = Model::default();
        // k = 12 alone would be refused; with preset 'wide' set after it, the whole is valid.
        params.set("k", Value::Real(12.0)).expect("k");
        assert!(s.stage(&params));
        params.set("preset", Value::from("wide")).expect("preset");
        assert!(s.stage(&params));
        assert_eq!(s.applied().real("k"), Ok(1.0), "not applied before the commit");
        let seen = s.commit(&mut params, |p, applied| {
            assert_eq!(applied.string("preset"), Ok("a"), "apply sees the applied store");
            configure(&mut m, p)
        });
        assert_eq!(seen, Ok(Some(12.0)));
        assert_eq!((m.k, m.configured), (12.0, 1), "configured once");
        assert_eq!(s.applied(), &params);
        assert!(!s.is_pending());
        assert_eq!(s.commit(&mut params, |p, _| configure(&mut m, p)), Ok(None));
        assert_eq!(m.configured, 1, "a second commit has nothing to apply");
    }

    #[test]
    fn a_refused_whole_rolls_every_staged_value_back() {
        let mut params = ParamStore::new(keys());
        let mut s = Staged::new(&params);
        let mut m = Model::default();
        configure(&mut m, &params).expect("the start values");
        params.set("preset", Value::from("b")).expect("preset");
        params.set("k", Value::Real(11.0)).expect("k");
        assert!(s.stage(&params));
        let e = s
            .commit(&mut params, |p, _| configure(&mut m, p))
            .expect_err("k = 11 without preset 'wide'");
        assert_eq!(
            e.message(),
            "the changes set since the last communication point were refused, nothing changed: \
             k = 11 needs preset 'wide'"
        );
        assert_eq!((params.real("k"), params.string("preset")), (Ok(1.0), Ok("a")));
        assert_eq!((m.k, m.configured), (1.0, 1), "the model runs on as before");
        assert!(!s.is_pending(), "the dropped changes are not retried");
        assert_eq!(s.commit(&mut params, |p, _| configure(&mut m, p)), Ok(None));
    }

    #[test]
    fn a_value_refused_alone_is_not_staged_and_the_error_names_it() {
        let mut params = ParamStore::new(keys());
        let mut s = Staged::new(&params);
        let log = Logger::disabled();
        params.set("k", Value::Real(0.5)).expect("k");
        let e = s
            .check_and_stage(&params, 1, &log, || Err(FmuError::new("k < 1")))
            .expect_err("refused");
        assert_eq!(e.message(), "'k' = 0.5 rejected: k < 1");
        assert!(!s.is_pending());
        params.set("preset", Value::from("b")).expect("preset");
        s.check_and_stage(&params, 2, &log, || Ok(())).expect("accepted");
        assert!(s.is_pending(), "preset 'b' differs from the applied 'a'");
        let e = s
            .check_and_stage(&params, 2, &log, || Err(FmuError::new("no")))
            .expect_err("refused");
        assert_eq!(e.message(), "'preset' = b rejected: no");
        assert!(s.is_pending(), "a refused value leaves what was staged before");
    }

    #[test]
    fn reset_makes_the_store_the_applied_one_and_drops_what_was_staged() {
        let mut params = ParamStore::new(keys());
        let mut s = Staged::new(&params);
        params.set("k", Value::Real(5.0)).expect("k");
        assert!(s.stage(&params));
        s.reset(&params);
        assert!(!s.is_pending());
        assert_eq!(s.applied().real("k"), Ok(5.0));
        let mut m = Model::default();
        assert_eq!(s.commit(&mut params, |p, _| configure(&mut m, p)), Ok(None));
        assert_eq!(m.configured, 0);
    }
}
