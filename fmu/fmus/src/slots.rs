//! The variable table of an adapter built side by side with what each value reference means
//! to it (its `Slot`), so that row `i` of the table is slot `i`.

use pathsnap_fmu::{Variable, VariableTable};

/// Table rows and their slots, added together.
pub(crate) struct SlotTable<S> {
    table: VariableTable,
    slots: Vec<S>,
}

impl<S> SlotTable<S> {
    pub(crate) fn new() -> Self {
        Self {
            table: VariableTable::new(),
            slots: Vec::new(),
        }
    }

    /// One scalar variable.
    pub(crate) fn add(&mut self, var: Variable, slot: S) {
        self.table.add(var);
        self.slots.push(slot);
    }

    /// `name[1..=n]` from `template`, `each` adjusting element `i` (0-based); `slot(i)` its slot.
    pub(crate) fn array(
        &mut self,
        template: Variable,
        n: usize,
        slot: fn(usize) -> S,
        each: impl Fn(usize, Variable) -> Variable,
    ) {
        self.table.add_array_with(template, n, each);
        self.slots.extend((0..n).map(slot));
    }

    /// The table and the slot of every row.
    pub(crate) fn finish(self) -> (VariableTable, Vec<S>) {
        debug_assert_eq!(self.table.len(), self.slots.len());
        (self.table, self.slots)
    }
}

/// Axis names of vector elements in descriptions.
pub(crate) const XYZ: [&str; 3] = ["x", "y", "z"];

/// Quaternion component names (w, x, y, z) in descriptions.
pub(crate) const WXYZ: [&str; 4] = ["w", "x", "y", "z"];
