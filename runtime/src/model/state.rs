//! Where each quantity sits in the plant state and in the extended state: named parts instead
//! of `2 * n + 4`-style offsets spread over the runtime.
//!
//! The plant state, length 2n + 4, is s = (x0, y0, θ_1..θ_n, ẋ0, ẏ0, θ̇_1..θ̇_n): the
//! generalised coordinates q and their rates q̇. The extended state, length 4n + 4, appends the
//! controller's state ζ_n^(0..2n−1) (paper Eqs. 41–42). Every layer that reads or writes these
//! vectors goes through [`Layout`] (index arithmetic, free on the hot path) or through the
//! checked views [`StateView`] and [`StateViewMut`].

use crate::error::InputError;
use core::ops::Range;

/// Offsets of the named parts for n passive links.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    n: usize,
}

impl Layout {
    pub const fn new(n: usize) -> Self {
        Layout { n }
    }
    /// Number of passive links.
    pub const fn n(self) -> usize {
        self.n
    }
    /// Length of q = (x0, y0, θ_1..θ_n), and of q̇.
    pub const fn q_len(self) -> usize {
        self.n + 2
    }
    /// Length of the plant state (q, q̇).
    pub const fn plant_len(self) -> usize {
        2 * self.n + 4
    }
    /// Length of the extended state (q, q̇, ζ^(0..2n−1)).
    pub const fn extended_len(self) -> usize {
        4 * self.n + 4
    }
    /// q: base position then link angles.
    pub const fn q(self) -> Range<usize> {
        0..self.n + 2
    }
    /// q̇: base velocity then link rates.
    pub const fn qd(self) -> Range<usize> {
        self.n + 2..2 * self.n + 4
    }
    /// θ_1..θ_n.
    pub const fn theta(self) -> Range<usize> {
        2..self.n + 2
    }
    /// θ̇_1..θ̇_n.
    pub const fn theta_dot(self) -> Range<usize> {
        self.n + 4..2 * self.n + 4
    }
    /// The plant part of an extended state.
    pub const fn plant(self) -> Range<usize> {
        0..2 * self.n + 4
    }
    /// ζ_n^(0..2n−1) in an extended state.
    pub const fn zeta(self) -> Range<usize> {
        2 * self.n + 4..4 * self.n + 4
    }
    /// Index of x0 (y0 follows).
    pub const BASE: usize = 0;
    /// Index of ẋ0 (ẏ0 follows).
    pub const fn base_velocity(self) -> usize {
        self.n + 2
    }
    /// Index of θ_i, i = 1..=n (1-based, as in the paper).
    pub const fn theta_at(self, i: usize) -> usize {
        1 + i
    }
    /// Index of θ̇_i, i = 1..=n.
    pub const fn theta_dot_at(self, i: usize) -> usize {
        self.n + 3 + i
    }
    /// Index of ζ_n^(k), k = 0..2n−1.
    pub const fn zeta_at(self, k: usize) -> usize {
        2 * self.n + 4 + k
    }

    /// A checked view of a plant state (length 2n + 4) or an extended state (length 4n + 4).
    pub fn view(self, s: &[f64]) -> std::result::Result<StateView<'_>, InputError> {
        self.check(s.len())?;
        Ok(StateView { layout: self, s })
    }

    /// Mutable twin of [`Layout::view`].
    pub fn view_mut(self, s: &mut [f64]) -> std::result::Result<StateViewMut<'_>, InputError> {
        self.check(s.len())?;
        Ok(StateViewMut { layout: self, s })
    }

    fn check(self, len: usize) -> std::result::Result<(), InputError> {
        if len == self.plant_len() || len == self.extended_len() {
            Ok(())
        } else {
            Err(InputError::WrongLength {
                what: "state (plant 2n+4 or extended 4n+4)",
                n: Some(self.n),
                expected: self.extended_len(),
                got: len,
            })
        }
    }
}

/// Read-only named access to a plant or extended state.
#[derive(Debug, Clone, Copy)]
pub struct StateView<'a> {
    layout: Layout,
    s: &'a [f64],
}

impl<'a> StateView<'a> {
    pub fn base(&self) -> [f64; 2] {
        [self.s[0], self.s[1]]
    }
    pub fn base_velocity(&self) -> [f64; 2] {
        let i = self.layout.base_velocity();
        [self.s[i], self.s[i + 1]]
    }
    pub fn theta(&self) -> &'a [f64] {
        &self.s[self.layout.theta()]
    }
    pub fn theta_dot(&self) -> &'a [f64] {
        &self.s[self.layout.theta_dot()]
    }
    pub fn q(&self) -> &'a [f64] {
        &self.s[self.layout.q()]
    }
    pub fn qd(&self) -> &'a [f64] {
        &self.s[self.layout.qd()]
    }
    pub fn plant(&self) -> &'a [f64] {
        &self.s[self.layout.plant()]
    }
    /// ζ_n^(0..2n−1); empty for a plant state.
    pub fn zeta(&self) -> &'a [f64] {
        self.s.get(self.layout.zeta()).unwrap_or(&[])
    }
}

/// Mutable named access to a plant or extended state.
#[derive(Debug)]
pub struct StateViewMut<'a> {
    layout: Layout,
    s: &'a mut [f64],
}

impl StateViewMut<'_> {
    pub fn q_mut(&mut self) -> &mut [f64] {
        &mut self.s[self.layout.q()]
    }
    pub fn qd_mut(&mut self) -> &mut [f64] {
        &mut self.s[self.layout.qd()]
    }
    pub fn plant_mut(&mut self) -> &mut [f64] {
        &mut self.s[self.layout.plant()]
    }
    /// ζ_n^(0..2n−1); empty for a plant state.
    pub fn zeta_mut(&mut self) -> &mut [f64] {
        let r = self.layout.zeta();
        self.s.get_mut(r).unwrap_or(&mut [])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_tile_the_extended_state_in_order() {
        for n in 1..=12 {
            let l = Layout::new(n);
            let s: Vec<f64> = (0..l.extended_len()).map(|i| i as f64).collect();
            let v = l.view(&s).unwrap();
            let joined: Vec<f64> = [v.q(), v.qd(), v.zeta()].concat();
            assert_eq!(joined, s);
            assert_eq!(v.base(), [0.0, 1.0]);
            assert_eq!(v.theta(), &s[2..n + 2]);
            assert_eq!(v.base_velocity(), [(n + 2) as f64, (n + 3) as f64]);
            assert_eq!(v.theta_dot(), &s[n + 4..2 * n + 4]);
            assert_eq!(v.theta_dot()[n - 1], s[l.theta_dot_at(n)]);
            assert_eq!(v.theta()[0], s[l.theta_at(1)]);
            assert_eq!(v.zeta()[2 * n - 1], s[l.zeta_at(2 * n - 1)]);
            assert_eq!(l.view(&s[..l.plant_len()]).unwrap().zeta(), &[] as &[f64]);
        }
    }

    #[test]
    fn a_wrong_length_names_both_layouts() {
        let l = Layout::new(3);
        let e = l.view(&[0.0; 11]).unwrap_err();
        assert_eq!(
            e,
            InputError::WrongLength {
                what: "state (plant 2n+4 or extended 4n+4)",
                n: Some(3),
                expected: 16,
                got: 11
            }
        );
        let mut s = vec![0.0; 16];
        l.view_mut(&mut s).unwrap().zeta_mut().copy_from_slice(&[1.0; 6]);
        assert_eq!(&s[10..], &[1.0; 6]);
        assert!(l.view_mut(&mut s[..9]).is_err());
    }
}
