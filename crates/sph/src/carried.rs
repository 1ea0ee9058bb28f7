//! Per-particle values that a solver (or any other part of a step) keeps from one step to the
//! next, stored beside the particles without the storage knowing what they mean.
//!
//! A pressure solver that warm-starts from its last solution (DFSPH's κ) must have that value
//! follow its particle when the particles are sorted by grid cell, removed or added. Instead
//! of giving [`crate::particles::Particles`] one field per solver, a solver declares the
//! names of the scalars it carries ([`crate::solver::PressureSolver::carried_fields`]); the
//! world registers them here, and every reorder, removal and push of the particle storage
//! moves them row by row with the positions. A new particle starts at 0. Which solver owns a
//! field is in its name (`"dfsph.density_kappa"`); switching solver drops the fields the new
//! one does not declare.

/// Named per-particle scalars, one row per particle (see the module documentation).
#[derive(Debug, Default, Clone)]
pub struct CarriedFields {
    names: Vec<&'static str>,
    values: Vec<Vec<f32>>,
    scratch: Vec<f32>,
}

impl CarriedFields {
    /// The registered names, in registration order.
    pub fn names(&self) -> &[&'static str] {
        &self.names
    }

    /// The values of field `name`, if registered.
    pub fn get(&self, name: &str) -> Option<&[f32]> {
        self.slot(name).map(|s| self.values[s].as_slice())
    }

    /// The values of field `name` for writing, if registered.
    pub fn get_mut(&mut self, name: &str) -> Option<&mut [f32]> {
        self.slot(name).map(|s| self.values[s].as_mut_slice())
    }

    /// The values of field `name`; panics if it is not registered (a solver asks only for the
    /// fields it declared, which the world registers before every step).
    pub fn expect_mut(&mut self, name: &str) -> &mut [f32] {
        match self.slot(name) {
            Some(s) => &mut self.values[s],
            None => panic!("carried field `{name}` is not registered"),
        }
    }

    fn slot(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| *n == name)
    }

    /// Registers `name` (if new: 0 for each of `len` rows) and makes sure it has `len` rows;
    /// allocation-free when the field exists with that length.
    pub(crate) fn register(&mut self, name: &'static str, len: usize) {
        let slot = match self.slot(name) {
            Some(s) => s,
            None => {
                self.names.push(name);
                self.values.push(Vec::new());
                self.names.len() - 1
            }
        };
        self.values[slot].resize(len, 0.0);
    }

    /// Drops every field whose name is not in `keep`.
    pub(crate) fn retain(&mut self, keep: &[&str]) {
        let mut k = 0;
        while k < self.names.len() {
            if keep.contains(&self.names[k]) {
                k += 1;
            } else {
                self.names.swap_remove(k);
                self.values.swap_remove(k);
            }
        }
    }

    pub(crate) fn reserve(&mut self, additional: usize) {
        self.values.iter_mut().for_each(|v| v.reserve(additional));
    }

    pub(crate) fn push_zero(&mut self) {
        self.values.iter_mut().for_each(|v| v.push(0.0));
    }

    pub(crate) fn swap_remove(&mut self, i: usize) {
        self.values.iter_mut().for_each(|v| {
            v.swap_remove(i);
        });
    }

    /// Moves row `read` to row `write` in every field.
    pub(crate) fn copy_row(&mut self, read: usize, write: usize) {
        self.values.iter_mut().for_each(|v| v[write] = v[read]);
    }

    pub(crate) fn truncate(&mut self, len: usize) {
        self.values.iter_mut().for_each(|v| v.truncate(len));
    }

    /// `field = field[order]` for every field (allocation-free once warmed up).
    pub(crate) fn permute(&mut self, order: &[u32]) {
        for v in &mut self.values {
            self.scratch.clear();
            self.scratch.extend(order.iter().map(|&i| v[i as usize]));
            std::mem::swap(v, &mut self.scratch);
        }
    }

    /// Capacity of the largest field (for allocation checks).
    pub fn capacity(&self) -> usize {
        self.values.iter().map(Vec::capacity).max().unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn register_retain_and_rows() {
        let mut c = CarriedFields::default();
        c.register("a", 3);
        c.register("b", 3);
        c.expect_mut("a").copy_from_slice(&[1.0, 2.0, 3.0]);
        c.register("a", 3);
        assert_eq!(
            c.get("a"),
            Some(&[1.0, 2.0, 3.0][..]),
            "re-registering keeps values"
        );
        c.permute(&[2, 0, 1]);
        assert_eq!(c.get("a"), Some(&[3.0, 1.0, 2.0][..]));
        c.swap_remove(0);
        assert_eq!(c.get("a"), Some(&[2.0, 1.0][..]));
        c.push_zero();
        assert_eq!(c.get("b").map(<[f32]>::len), Some(3));
        c.retain(&["b"]);
        assert_eq!(c.names(), &["b"]);
        assert!(c.get("a").is_none());
    }
}
