//! Bit-for-bit comparison of results in tests: every f64 by [`f64::to_bits`], so that NaN
//! equals NaN of the same payload and +0 differs from −0, where `==` and `{:?}` strings
//! would not say (or would say only through formatting).

use crate::batch::{RunStatus, RunSummary};
use crate::model::State;

/// A value's bits, in a fixed order of its fields.
pub(crate) trait Bits {
    /// Append this value's bits to `out`.
    fn push_bits(&self, out: &mut Vec<u64>);

    /// This value's bits.
    fn bits(&self) -> Vec<u64> {
        let mut out = Vec::new();
        self.push_bits(&mut out);
        out
    }
}

impl Bits for f64 {
    fn push_bits(&self, out: &mut Vec<u64>) {
        out.push(self.to_bits());
    }
}

impl Bits for bool {
    fn push_bits(&self, out: &mut Vec<u64>) {
        out.push(u64::from(*self));
    }
}

impl Bits for i32 {
    fn push_bits(&self, out: &mut Vec<u64>) {
        // Sign-extended, then reinterpreted: distinct for distinct values.
        out.push(i64::from(*self) as u64);
    }
}

impl Bits for RunStatus {
    fn push_bits(&self, out: &mut Vec<u64>) {
        self.code().push_bits(out);
    }
}

impl Bits for usize {
    fn push_bits(&self, out: &mut Vec<u64>) {
        out.push(*self as u64);
    }
}

impl<T: Bits, const N: usize> Bits for [T; N] {
    fn push_bits(&self, out: &mut Vec<u64>) {
        self.as_slice().push_bits(out);
    }
}

impl<T: Bits> Bits for [T] {
    fn push_bits(&self, out: &mut Vec<u64>) {
        // The length first, so that [a, b] + [c] and [a] + [b, c] differ.
        out.push(self.len() as u64);
        for x in self {
            x.push_bits(out);
        }
    }
}

impl<T: Bits> Bits for Vec<T> {
    fn push_bits(&self, out: &mut Vec<u64>) {
        self.as_slice().push_bits(out);
    }
}

impl<A: Bits, B: Bits> Bits for (A, B) {
    fn push_bits(&self, out: &mut Vec<u64>) {
        self.0.push_bits(out);
        self.1.push_bits(out);
    }
}

impl Bits for State<f64> {
    fn push_bits(&self, out: &mut Vec<u64>) {
        out.extend(self.iter().map(|x| x.to_bits()));
    }
}

impl Bits for RunSummary {
    fn push_bits(&self, out: &mut Vec<u64>) {
        // Every field named, so that a new one cannot be left out.
        let RunSummary {
            status,
            diverged,
            t_divergence,
            max_theta1,
            max_theta3,
            final_theta,
            t_final,
            min_riser_force,
            slack,
            landed,
            final_payload,
            drift,
            final_tilt3,
            final_rates,
            nfev,
        } = self;
        status.push_bits(out);
        diverged.push_bits(out);
        t_divergence.push_bits(out);
        max_theta1.push_bits(out);
        max_theta3.push_bits(out);
        final_theta.push_bits(out);
        t_final.push_bits(out);
        min_riser_force.push_bits(out);
        slack.push_bits(out);
        landed.push_bits(out);
        final_payload.push_bits(out);
        drift.push_bits(out);
        final_tilt3.push_bits(out);
        final_rates.push_bits(out);
        nfev.push_bits(out);
    }
}

/// Assert that two values are equal bit for bit.
macro_rules! assert_bits_eq {
    ($a:expr, $b:expr $(, $($msg:tt)+)?) => {{
        use $crate::bits::Bits as _;
        let (a, b) = (&$a, &$b);
        let message: String = [String::new() $(, format!($($msg)+))?].concat();
        assert!(a.bits() == b.bits(), "not bit-identical ({}): {:?} vs {:?}", message, a, b);
    }};
}
pub(crate) use assert_bits_eq;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_tell_what_equality_and_formatting_do_not() {
        assert_bits_eq!(f64::NAN, f64::NAN);
        assert_ne!(0.0f64.bits(), (-0.0f64).bits());
        // Two NaNs with different payloads print alike but differ.
        let other_nan = f64::from_bits(f64::NAN.to_bits() ^ 1);
        assert_eq!(format!("{other_nan:?}"), format!("{:?}", f64::NAN));
        assert_ne!(other_nan.bits(), f64::NAN.bits());
        assert_ne!(
            vec![vec![1.0], vec![]].bits(),
            vec![vec![], vec![1.0]].bits()
        );
    }
}
