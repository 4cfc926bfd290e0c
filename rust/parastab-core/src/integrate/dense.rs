//! Dense output: each step's continuous extension, and the continuous solution.

use nalgebra::SVector;

use super::lanes::{array, array_mut, Lane, Stages};
use super::tableau::{D1, D3, D4, D5, D6, D7};
use crate::error::ParamError;

/// One step's continuous extension: Shampine's quartic in the form of `contd5`.
///
/// With s = (t − t_old)/h and s1 = 1 − s,
/// y(t) ≈ c0 + s (c1 + s1 (c2 + s (c3 + s1 c4))), where c0 = y_old, c1 = y_new − y_old,
/// c2 = h f_old − c1, c3 = c1 − h f_new − c2 and c4 = h Σ dᵢ kᵢ (Hairer I, §II.6).
///
/// A problem with a delay reads its history from these ([`super::OdeProblem::accepted`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DenseStep<const N: usize> {
    t_old: f64,
    h: f64,
    c: [SVector<f64, N>; 5],
}

impl<const N: usize> DenseStep<N> {
    /// The extension of lane `lane`'s step from (t_old, y_old, k1) with stages `s`, read
    /// straight from the lanes (no copy of the stages).
    pub(crate) fn new<S: Lane>(
        t_old: f64,
        h: f64,
        y_old: &SVector<S, N>,
        k1: &SVector<S, N>,
        s: &Stages<S, N>,
        lane: usize,
    ) -> Self {
        let (y_old, y_new, k1) = (array(y_old), array(&s.y_new), array(k1));
        let (k3, k4, k5, k6, k7) = (
            array(&s.k3),
            array(&s.k4),
            array(&s.k5),
            array(&s.k6),
            array(&s.k7),
        );
        let mut c = [SVector::<f64, N>::zeros(); 5];
        let [c0, c1, c2, c3, c4] = &mut c;
        let (c0, c1, c2, c3, c4) = (
            array_mut(c0),
            array_mut(c1),
            array_mut(c2),
            array_mut(c3),
            array_mut(c4),
        );
        let at = |x: &[S; N], i: usize| x[i].extract(lane);
        for i in 0..N {
            let (y_old, k1, k7) = (at(y_old, i), at(k1, i), at(k7, i));
            let ydiff = at(y_new, i) - y_old;
            let bspl = h * k1 - ydiff;
            c0[i] = y_old;
            c1[i] = ydiff;
            c2[i] = bspl;
            c3[i] = -h * k7 + ydiff - bspl;
            c4[i] = h
                * (D1 * k1
                    + D3 * at(k3, i)
                    + D4 * at(k4, i)
                    + D5 * at(k5, i)
                    + D6 * at(k6, i)
                    + D7 * k7);
        }
        Self { t_old, h, c }
    }

    /// The step's start and end, (t_old, t_old + h).
    pub fn t_span(&self) -> (f64, f64) {
        (self.t_old, self.t_old + self.h)
    }

    /// The interpolant at `t`: within the step, the dense output; outside it, the quartic
    /// extrapolated (what a delay shorter than the next step reads, as RETARD does).
    #[inline]
    pub fn eval(&self, t: f64) -> SVector<f64, N> {
        let s = (t - self.t_old) / self.h;
        let s1 = 1.0 - s;
        let [c0, c1, c2, c3, c4] = self.c.each_ref().map(array);
        let mut y = SVector::<f64, N>::zeros();
        for (i, yi) in array_mut(&mut y).iter_mut().enumerate() {
            *yi = c0[i] + s * (c1[i] + s1 * (c2[i] + s * (c3[i] + s1 * c4[i])));
        }
        y
    }
}

/// The continuous solution over [t0, t_end]: every accepted step's interpolant.
///
/// It is 4th-order accurate between step nodes and reproduces the nodes themselves.
///
/// # References
///
/// Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.6; Shampine (1986).
#[derive(Debug, Clone, PartialEq)]
pub struct DenseSolution<const N: usize> {
    steps: Vec<DenseStep<N>>,
    t_start: f64,
    t_end: f64,
}

impl<const N: usize> DenseSolution<N> {
    /// The solution made of `steps`, over [t_start, t_end].
    pub(crate) fn new(steps: Vec<DenseStep<N>>, t_start: f64, t_end: f64) -> Self {
        Self {
            steps,
            t_start,
            t_end,
        }
    }

    /// The state at `t`, or `None` if `t` is outside [t0, t_end] (or NaN).
    pub fn eval(&self, t: f64) -> Option<SVector<f64, N>> {
        if t.is_nan() || t < self.t_start || t > self.t_end {
            return None;
        }
        // The last step that starts at or before t; a node belongs to the step it starts,
        // where s = 0 reproduces it exactly.
        let i = self
            .steps
            .partition_point(|s| s.t_old <= t)
            .checked_sub(1)?;
        Some(self.steps[i].eval(t))
    }

    /// The interval [t0, t_end] it covers; t_end is the terminal event's time if one stopped
    /// the integration.
    pub fn t_span(&self) -> (f64, f64) {
        (self.t_start, self.t_end)
    }

    /// The number of steps it holds.
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    /// Whether it holds no step.
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// The step nodes: t0, then the end of every step (the last clipped to t_end).
    pub fn nodes(&self) -> impl Iterator<Item = f64> + '_ {
        std::iter::once(self.t_start)
            .chain(self.steps.iter().map(|s| (s.t_old + s.h).min(self.t_end)))
    }

    /// Everything it holds, as plain numbers to store: (t0, t_end) and per step its start,
    /// its length and the five coefficient vectors of its quartic.
    pub fn to_parts(&self) -> DenseParts<N> {
        DenseParts {
            t_span: (self.t_start, self.t_end),
            steps: self.steps.iter().map(|s| (s.t_old, s.h, s.c)).collect(),
        }
    }

    /// The solution [`DenseSolution::to_parts`] took apart, bit for bit.
    ///
    /// # Errors
    ///
    /// [`ParamError`] unless every number is finite, t0 ≤ t_end, every step is longer than
    /// zero and the steps start in increasing order from t0.
    pub fn from_parts(parts: DenseParts<N>) -> Result<Self, ParamError> {
        let (t_start, t_end) = parts.t_span;
        let bad = |name: &str, value: f64, range: &str| {
            Err(ParamError::OutOfRange {
                name: name.to_owned(),
                value,
                range: range.to_owned(),
            })
        };
        if !(t_start.is_finite() && t_end.is_finite() && t_start <= t_end) {
            return bad("t_end", t_end, "finite and >= t0");
        }
        let mut previous = f64::NEG_INFINITY;
        for (i, (t_old, h, c)) in parts.steps.iter().enumerate() {
            if !(t_old.is_finite() && *t_old > previous && *t_old >= t_start) {
                return bad(
                    &format!("steps[{i}].t_old"),
                    *t_old,
                    "finite and increasing",
                );
            }
            if !(h.is_finite() && *h > 0.0) {
                return bad(&format!("steps[{i}].h"), *h, "finite and > 0");
            }
            if let Some(x) = c.iter().flat_map(|v| v.iter()).find(|x| !x.is_finite()) {
                return bad(&format!("steps[{i}].c"), *x, "finite");
            }
            previous = *t_old;
        }
        Ok(Self {
            steps: parts
                .steps
                .into_iter()
                .map(|(t_old, h, c)| DenseStep { t_old, h, c })
                .collect(),
            t_start,
            t_end,
        })
    }
}

/// A [`DenseSolution`] as plain numbers, from [`DenseSolution::to_parts`].
#[derive(Debug, Clone, PartialEq)]
pub struct DenseParts<const N: usize> {
    /// (t0, t_end).
    pub t_span: (f64, f64),
    /// Per step: its start, its length and its quartic's coefficients c0..c4.
    pub steps: Vec<(f64, f64, [SVector<f64, N>; 5])>,
}
