//! Continuous turbulence (docs/theory.md §5.1.6, §5.1.7): the field of a `Dryden` or
//! `VonKarman` part, a table that evaluates in a few tens of nanoseconds, built lazily as
//! the bodies reach its altitudes. A run's wind holds it as `air::WindPart::Turbulence`.
//!
//! **The field.** Per component i ∈ {u, v, w} (u along the mean wind, v to its right, w
//! down), at altitude h,
//!
//! W_i(h) = σ_i(h) ξ_i(s_i(h)),  ξ_i(s) = Σ_n â_i,n cos(Ω̂_n s + φ_i,n),
//!
//! with s_i(h) = ∫_{h0}^{h} dh'/L_i(h') the altitude counted in local scale lengths
//! (h0 = 10 ft for MIL-HDBK-1797's scale lengths, 0 for fixed ones) and ξ_i a stationary,
//! unit-variance, unit-scale field: M lines Ω̂_n log-spaced with one jitter each over
//! [Ω̂_min, Ω̂_max] = [1e-2, 1e2] rad per scale length, amplitudes
//! â_i,n ∝ √(2 Φ̂_i(Ω̂_n) ΔΩ̂_n) from the unit-scale Dryden or von Kármán spectrum, normalised
//! to Σ_n â_i,n²/2 = 1, and the phases and jitters of SplitMix64 in the documented order.
//! [`TurbulenceField::direct`] evaluates this sum; `parastab.reference.wind.turbulence` is
//! the independent implementation it is checked against (golden values in the tests).
//!
//! **The table.** For each distinct s_i(h) (one grid for u and v, one for w with the
//! handbook's scale lengths), a lattice of nodes uniform in s, s_k = S_1 + k Δs for every
//! integer k, so their spacing in h follows the local scale. At each node the direct sum
//! gives ξ and its first three derivatives (the angles advance by the angle-addition
//! recurrence from node to node, not a sincos per line per node), hence W and its first
//! three h-derivatives exactly, and each interval holds the degree-7 Hermite polynomial
//! through them. Its error is at most Δs⁸ max|ξ⁽⁸⁾|/(8!·4⁴) ≤ Δs⁸ Σ_n |â_n| Ω̂_n⁸/10 321 920:
//! with Ω̂_max Δs ≤ [`STEP_PHASE`] = 1.5 that is below 4.1e-7 σ for every form and
//! component at M = 128: far below the integrator's own tolerance, and a statistical field
//! known to ±20 % needs no more (the step 0.75 gave 1.6e-9 σ for twice the nodes, twice the
//! build and twice the memory per seed). A cubic Hermite would need Ω̂_max Δs ≤ 0.14 for the
//! same bound, 11 times the nodes. The handbook's σ_i(h) and L_i(h) have kinks at 10 ft and 1000 ft; nodes
//! sit exactly there and each interval uses its own side's derivatives, so the table keeps
//! the kinks.
//!
//! The lattice is built in chunks of [`CHUNK`] intervals aligned on k, each the first time
//! it is reached (a `OnceLock` per chunk, so threads and lanes share it): a chunk's sums
//! start from a sincos at its own first node, so its values depend on the spec and its
//! index only, and the field is one fixed function of h whatever the order or range the
//! chunks are built in. Locating the interval is O(1): the index is closed-form in h where
//! s is linear (below 10 ft, above 1000 ft, fixed scale lengths) and in ln h for L_w = h;
//! for the handbook's L_u between 10 ft and 1000 ft a bucket table in ln h gives it to
//! within one node. A grid's components are evaluated together, one per SIMD lane. Beyond
//! a grid's window of 2²¹ intervals the direct sum is used.
//!
//! Costs (criterion, `benches/core.rs`, group `turbulence`, measured at Ω̂_max Δs = 1.5,
//! with half the nodes): the table of a 1000 m release of moderate handbook turbulence
//! builds in ~0.1 ms per 800 nodes (≈ 1900 intervals now, 128 lines); one body's velocity
//! costs ~25 ns.

use std::sync::{Arc, Mutex, OnceLock};

use num_dual::Dual64;
use simba::simd::WideF64x4;
use wide::{f64x2, f64x4};

use crate::error::{finite, non_negative, positive, range_error, ParamError};

/// How many recently used fields [`TurbulenceField::shared`] keeps.
pub const SHARED: usize = 16;
/// One foot in metres (exact).
pub const FOOT: f64 = 0.3048;
/// The band of the lines, [Ω̂_min, Ω̂_max], in rad per scale length: two decades either side
/// of the spectra's knee at Ω̂ ≈ 1.
pub const BAND: (f64, f64) = (1e-2, 1e2);
/// The default number of lines M: 32 per decade of [`BAND`].
pub const DEFAULT_LINES: usize = 128;
/// The largest number of lines a part may have.
pub const MAX_LINES: usize = 65536;
/// The von Kármán constant a = Γ(1/3)/(√π Γ(5/6)), the one that makes ∫Φ dΩ = σ².
pub const VON_KARMAN_A: f64 = 1.338_985_279_065_280_3;
/// The table's node spacing in phase of the top line: Ω̂_max Δs ≤ 1.5 (see the module
/// documentation for the error bound it gives).
pub const STEP_PHASE: f64 = 1.5;
/// The most nodes one grid of a table may have (a fixed scale length far shorter than the
/// range would need more; about 70 MB of table at this size).
pub const MAX_NODES: usize = 1 << 20;

/// MIL-HDBK-1797's low-altitude formulas hold between these altitudes (ft); outside, the
/// values at the nearer end.
const LOW_FT: f64 = 10.0;
const HIGH_FT: f64 = 1000.0;
/// The bracket 0.177 + 0.000823 h (h in ft) of the handbook's σ_u and L_u.
const BASE: f64 = 0.177;
const SLOPE_FT: f64 = 0.000823;

/// The form of the spectra.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TurbulenceForm {
    /// Dryden's rational spectra.
    Dryden,
    /// Von Kármán's, with the Ω^(-5/3) inertial range.
    VonKarman,
}

/// The unit-scale one-sided spectrum Φ̂_i(Ω̂) (σ = L = 1) of component `i` (0 = u, the
/// longitudinal form; 1, 2 = v, w, the lateral form); ∫₀^∞ Φ̂ dΩ̂ = 1.
pub fn unit_spectrum(form: TurbulenceForm, i: usize, omega: f64) -> f64 {
    use std::f64::consts::PI;
    match form {
        TurbulenceForm::Dryden => {
            let x2 = omega * omega;
            if i == 0 {
                (2.0 / PI) / (1.0 + x2)
            } else {
                (1.0 / PI) * (1.0 + 3.0 * x2) / ((1.0 + x2) * (1.0 + x2))
            }
        }
        TurbulenceForm::VonKarman => {
            let x = VON_KARMAN_A * omega;
            let x2 = x * x;
            if i == 0 {
                (2.0 / PI) / (1.0 + x2).powf(5.0 / 6.0)
            } else {
                (1.0 / PI) * (1.0 + (8.0 / 3.0) * x2) / (1.0 + x2).powf(11.0 / 6.0)
            }
        }
    }
}

/// SplitMix64 (Steele, Lea & Flood 2014, Stafford's mix 13), as §5.1.7 defines it.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// The generator whose state starts at `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next output.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// The next output mapped to [0, 1) as (x >> 11)·2⁻⁵³, exactly.
    pub fn next_uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }
}

/// The M lines of a seed: unit-scale frequencies Ω̂_n, bin widths ΔΩ̂_n and the phases
/// φ_i,n of u, v and w (§5.1.6, in the draw order of §5.1.7).
#[derive(Debug, Clone, PartialEq)]
pub struct Lines {
    /// Ω̂_n = exp(λ + (n − 1 + ξ_n) Δλ), n = 1…M, λ = ln Ω̂_min, Δλ = ln(Ω̂_max/Ω̂_min)/M.
    pub omega: Vec<f64>,
    /// ΔΩ̂_n = e_n − e_(n−1), e_k = exp(λ + k Δλ).
    pub domega: Vec<f64>,
    /// φ_i,n = 2π U for u, v, w.
    pub phase: [Vec<f64>; 3],
}

impl Lines {
    /// The lines of `seed`: M = `lines` over `band` = (Ω̂_min, Ω̂_max). Draws 4M uniforms: the
    /// jitters ξ_1…ξ_M, then the M phases of u, of v and of w.
    pub fn new(seed: u64, lines: usize, band: (f64, f64)) -> Self {
        let mut rng = SplitMix64::new(seed);
        let lam = band.0.ln();
        let dlam = (band.1.ln() - lam) / lines as f64;
        let omega = (0..lines)
            .map(|n| (lam + (n as f64 + rng.next_uniform()) * dlam).exp())
            .collect();
        let edges: Vec<f64> = (0..=lines).map(|k| (lam + k as f64 * dlam).exp()).collect();
        let domega = edges.windows(2).map(|e| e[1] - e[0]).collect();
        let phase = [(); 3].map(|()| {
            (0..lines)
                .map(|_| 2.0 * std::f64::consts::PI * rng.next_uniform())
                .collect()
        });
        Self {
            omega,
            domega,
            phase,
        }
    }

    /// The unit amplitudes â_i,n = √(2 Φ̂_i(Ω̂_n) ΔΩ̂_n / V_i), V_i = Σ_n Φ̂_i(Ω̂_n) ΔΩ̂_n, so
    /// that Σ_n â_i,n²/2 = 1 exactly (ξ_i has unit variance).
    pub fn unit_amplitudes(&self, form: TurbulenceForm) -> [Vec<f64>; 3] {
        [0, 1, 2].map(|i| {
            let power: Vec<f64> = self
                .omega
                .iter()
                .zip(&self.domega)
                .map(|(&w, &dw)| unit_spectrum(form, i, w) * dw)
                .collect();
            let total: f64 = power.iter().sum();
            power.iter().map(|p| (2.0 * p / total).sqrt()).collect()
        })
    }
}

/// What a turbulence part is, in its own units (SI, or dimensionless with `foot` = one foot
/// over the reference length), and the altitudes its run can reach.
#[derive(Debug, Clone, PartialEq)]
pub struct TurbulenceSpec {
    /// Dryden or von Kármán.
    pub form: TurbulenceForm,
    /// The SplitMix64 seed.
    pub seed: u64,
    /// M, the number of lines, in [1, 65536].
    pub lines: usize,
    /// [Ω̂_min, Ω̂_max] in rad per scale length, 0 < Ω̂_min < Ω̂_max ([`BAND`]).
    pub band: (f64, f64),
    /// MIL-HDBK-1797's wind speed at 20 ft, W20 >= 0: σ_w = 0.1 W20.
    pub w20: f64,
    /// One foot in the length unit (> 0).
    pub foot: f64,
    /// Fixed σ of u, v, w (>= 0) in place of the handbook's.
    pub sigma: Option<[f64; 3]>,
    /// Fixed scale lengths of u, v, w (> 0) in place of the handbook's.
    pub scale_length: Option<[f64; 3]>,
    /// Where the mean wind blows from, degrees clockwise from north (u axis); north when
    /// `None`.
    pub direction: Option<f64>,
    /// Altitudes [h_lo, h_hi] (h_lo < h_hi) whose table [`TurbulenceField::new`] builds at
    /// once; the rest is built as it is reached, with the same values.
    pub range: (f64, f64),
}

impl TurbulenceSpec {
    /// The handbook's intensities and scale lengths for `w20`, M = 128 lines over
    /// [`BAND`], u along north.
    pub fn handbook(
        form: TurbulenceForm,
        seed: u64,
        w20: f64,
        foot: f64,
        range: (f64, f64),
    ) -> Self {
        Self {
            form,
            seed,
            lines: DEFAULT_LINES,
            band: BAND,
            w20,
            foot,
            sigma: None,
            scale_length: None,
            direction: None,
            range,
        }
    }

    fn validate(&self) -> Result<(), ParamError> {
        self.validate_part()?;
        finite("range[0]", self.range.0)?;
        finite("range[1]", self.range.1)?;
        if self.range.1 <= self.range.0 {
            return Err(range_error("range[1]", self.range.1, "> range[0]"));
        }
        Ok(())
    }

    /// Every parameter but the range.
    pub(crate) fn validate_part(&self) -> Result<(), ParamError> {
        if !(1..=MAX_LINES).contains(&self.lines) {
            return Err(range_error(
                "lines",
                self.lines as f64,
                "an integer in [1, 65536]",
            ));
        }
        positive("band[0]", self.band.0)?;
        positive("band[1]", self.band.1)?;
        if self.band.1 <= self.band.0 {
            return Err(range_error("band[1]", self.band.1, "> band[0]"));
        }
        non_negative("w20", self.w20)?;
        positive("foot", self.foot)?;
        if let Some(s) = self.sigma {
            for (name, v) in ["sigma[0]", "sigma[1]", "sigma[2]"].into_iter().zip(s) {
                non_negative(name, v)?;
            }
        }
        if let Some(l) = self.scale_length {
            for (name, v) in ["scale_length[0]", "scale_length[1]", "scale_length[2]"]
                .into_iter()
                .zip(l)
            {
                positive(name, v)?;
            }
        }
        if let Some(d) = self.direction {
            finite("direction", d)?;
        }
        Ok(())
    }
}

// --- the altitude dependence -------------------------------------------------------------

/// How a component's scale length, and so its stretched coordinate, depends on altitude.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Scale {
    /// A fixed L: s = h/L.
    Fixed(f64),
    /// The handbook's L_u = L_v (`uv`) or L_w = h.
    Handbook { uv: bool },
}

/// Which side of the handbook's kinks at 10 ft and 1000 ft a formula is taken on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Region {
    Below,
    Middle,
    Above,
}

/// σ_i(h)/σ0 and s_i(h) with their derivatives in h at one altitude, on one side of a kink.
#[derive(Debug, Clone, Copy)]
struct Geometry {
    /// σ/σ0 and its first three derivatives: σ0 is σ_w for the handbook's, the fixed σ
    /// otherwise.
    r: [f64; 4],
    /// ds/dh = 1/L, d²s/dh², d³s/dh³.
    s: [f64; 3],
}

impl Geometry {
    /// W/σ0 = r ξ(s(h)) and its first three h-derivatives from ξ and its s-derivatives
    /// (Faà di Bruno for ξ∘s, then Leibniz for the product).
    fn field(&self, xi: &[f64; 4]) -> [f64; 4] {
        let [r0, r1, r2, r3] = self.r;
        let [s1, s2, s3] = self.s;
        let [x0, x1, x2, x3] = *xi;
        let g1 = x1 * s1;
        let g2 = x2 * s1 * s1 + x1 * s2;
        let g3 = x3 * s1 * s1 * s1 + 3.0 * x2 * s1 * s2 + x1 * s3;
        [
            r0 * x0,
            r1 * x0 + r0 * g1,
            r2 * x0 + 2.0 * r1 * g1 + r0 * g2,
            r3 * x0 + 3.0 * r2 * g1 + 3.0 * r1 * g2 + r0 * g3,
        ]
    }
}

/// One component's altitude dependence: σ_i(h) = σ0 r(h) and s_i(h).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Profile {
    scale: Scale,
    /// Whether σ follows the handbook's u/v ratio 1/(0.177 + 0.000823 h)^0.4 (else r = 1).
    ratio_uv: bool,
    /// Whether anything follows the handbook (the kinks then matter).
    handbook: bool,
    foot: f64,
}

/// ∫₀^τ (0.177 + 0.00823 e^t)^1.2 dt, s_u between 10 ft and 1000 ft with τ = ln(h/10 ft).
fn g(tau: f64) -> f64 {
    (BASE + SLOPE_FT * LOW_FT * tau.exp()).powf(1.2)
}

/// Gauss–Legendre nodes and weights on [−1, 1], by Newton's method on P_n (to rounding).
fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n.div_ceil(2) {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let kf = k as f64;
                let p2 = ((2.0 * kf - 1.0) * z * p1 - (kf - 1.0) * p0) / kf;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (z * p1 - p0) / (z * z - 1.0);
            let step = p1 / dp;
            z -= step;
            if step.abs() <= 1e-16 {
                break;
            }
        }
        x[i] = -z;
        x[n - 1 - i] = z;
        let wi = 2.0 / ((1.0 - z * z) * dp * dp);
        w[i] = wi;
        w[n - 1 - i] = wi;
    }
    (x, w)
}

/// ∫_a^b g by Gauss–Legendre with `n` points.
fn integrate_g(a: f64, b: f64, rule: &(Vec<f64>, Vec<f64>)) -> f64 {
    let (half, mid) = (0.5 * (b - a), 0.5 * (b + a));
    half * rule
        .0
        .iter()
        .zip(&rule.1)
        .map(|(&x, &w)| w * g(mid + half * x))
        .sum::<f64>()
}

/// The 24-point rule for s_u from 10 ft: g is analytic but for branch points at Im τ = ±π,
/// so over τ ∈ [0, ln 100] (half-length 2.30) the error is ~ρ⁻⁴⁸ with ρ = 3.06, about
/// 1e-23: exact to rounding.
fn rule24() -> &'static (Vec<f64>, Vec<f64>) {
    static RULE: OnceLock<(Vec<f64>, Vec<f64>)> = OnceLock::new();
    RULE.get_or_init(|| gauss_legendre(24))
}

/// An 8-point rule for one node interval (length ≤ 0.06 in τ: exact to rounding).
fn rule8() -> &'static (Vec<f64>, Vec<f64>) {
    static RULE: OnceLock<(Vec<f64>, Vec<f64>)> = OnceLock::new();
    RULE.get_or_init(|| gauss_legendre(8))
}

/// ln(1000 ft / 10 ft).
fn ln100() -> f64 {
    (HIGH_FT / LOW_FT).ln()
}

/// s_u = s_v at 1000 ft, from 0 at 10 ft (1.37109…).
fn s_uv_top() -> f64 {
    static TOP: OnceLock<f64> = OnceLock::new();
    *TOP.get_or_init(|| integrate_g(0.0, ln100(), rule24()))
}

impl Profile {
    fn h_ft(&self, h: f64) -> f64 {
        h / self.foot
    }

    /// The handbook's bracket at h_ft clamped to [10, 1000].
    fn base(h_ft: f64) -> f64 {
        BASE + SLOPE_FT * h_ft.clamp(LOW_FT, HIGH_FT)
    }

    /// The scale length at 10 ft and at 1000 ft, in the part's length unit.
    fn scale_at(&self, h_ft: f64) -> f64 {
        match self.scale {
            Scale::Fixed(l) => l,
            Scale::Handbook { uv: false } => h_ft * self.foot,
            Scale::Handbook { uv: true } => h_ft * self.foot / Self::base(h_ft).powf(1.2),
        }
    }

    /// The region of an altitude (Middle for a profile without kinks).
    fn region(&self, h: f64) -> Region {
        if !self.handbook {
            return Region::Middle;
        }
        let h_ft = self.h_ft(h);
        if h_ft < LOW_FT {
            Region::Below
        } else if h_ft > HIGH_FT {
            Region::Above
        } else {
            Region::Middle
        }
    }

    /// s_i(h), directly (§5.1.6).
    fn stretched(&self, h: f64) -> f64 {
        match self.scale {
            Scale::Fixed(l) => h / l,
            Scale::Handbook { uv } => {
                let h_ft = self.h_ft(h);
                let below = (h_ft - LOW_FT).min(0.0);
                let above = (h_ft - HIGH_FT).max(0.0);
                let tau = (h_ft.clamp(LOW_FT, HIGH_FT) / LOW_FT).ln();
                if uv {
                    let l10 = LOW_FT / Self::base(LOW_FT).powf(1.2);
                    below / l10 + integrate_g(0.0, tau, rule24()) + above / HIGH_FT
                } else {
                    below / LOW_FT + tau + above / HIGH_FT
                }
            }
        }
    }

    /// σ/σ0 and s with their h-derivatives at `h`, with the formulas of `region`.
    fn geometry(&self, h: f64, region: Region) -> Geometry {
        let per_ft = 1.0 / self.foot;
        let h_ft = self.h_ft(h);
        let r = if !self.ratio_uv {
            [1.0, 0.0, 0.0, 0.0]
        } else if region == Region::Middle {
            // r = b^−0.4 with b = 0.177 + m h: r' = −0.4 r k, r'' = 0.56 r k² and
            // r''' = −1.344 r k³, with k = m/b (dk/dh = −k²).
            let base = Self::base(h_ft);
            let r = base.powf(-0.4);
            let k = SLOPE_FT * per_ft / base;
            [r, -0.4 * r * k, 0.56 * r * k * k, -1.344 * r * k * k * k]
        } else {
            let edge = if region == Region::Below {
                LOW_FT
            } else {
                HIGH_FT
            };
            [Self::base(edge).powf(-0.4), 0.0, 0.0, 0.0]
        };
        let s = match (self.scale, region) {
            (Scale::Fixed(l), _) => [1.0 / l, 0.0, 0.0],
            (Scale::Handbook { .. }, Region::Above) => [per_ft / HIGH_FT, 0.0, 0.0],
            (Scale::Handbook { uv: false }, Region::Below) => [per_ft / LOW_FT, 0.0, 0.0],
            (Scale::Handbook { uv: true }, Region::Below) => {
                [1.0 / self.scale_at(LOW_FT), 0.0, 0.0]
            }
            (Scale::Handbook { uv: false }, Region::Middle) => {
                let inv = 1.0 / h;
                [inv, -inv * inv, 2.0 * inv * inv * inv]
            }
            (Scale::Handbook { uv: true }, Region::Middle) => {
                // In feet: s' = B/h with B = b^1.2 (B' = 1.2 B k), so
                // s'' = B (1.2 k/h − 1/h²) and s''' = B (0.24 k²/h − 2.4 k/h² + 2/h³).
                let base = Self::base(h_ft);
                // b^1.2 = r^−3 when r = b^−0.4 is at hand (one pow per node, not two).
                let b12 = if self.ratio_uv {
                    1.0 / (r[0] * r[0] * r[0])
                } else {
                    base.powf(1.2)
                };
                let k = SLOPE_FT / base;
                let inv = 1.0 / h_ft;
                let d3 = 0.24 * k * k * inv - 2.4 * k * inv * inv + 2.0 * inv * inv * inv;
                [
                    b12 * inv * per_ft,
                    b12 * (1.2 * k * inv - inv * inv) * per_ft * per_ft,
                    b12 * d3 * per_ft * per_ft * per_ft,
                ]
            }
        };
        Geometry { r, s }
    }
}

// --- the lattice of nodes ----------------------------------------------------------------

/// The node altitudes of the handbook's s_u between 10 ft and 1000 ft for `n` intervals:
/// τ_k = ln(h_k/10 ft) with s_u(h_k) = k S/n, and buckets in τ that locate an interval to
/// within one node. The same for every part (the handbook's s is a pure number), so it is
/// computed once per process and `n`.
#[derive(Debug)]
struct UvNodes {
    n: usize,
    tau: Vec<f64>,
    inv_width: f64,
    buckets: Vec<u32>,
}

impl UvNodes {
    fn new(n: usize) -> Self {
        let total = s_uv_top();
        let ds = total / n as f64;
        let mut tau = Vec::with_capacity(n + 1);
        tau.push(0.0);
        // March node to node: τ_(k+1) solves ∫_(τ_k)^(τ) g = (k+1) Δs − (the integral so
        // far), by Newton's method (g > 0 is the derivative), so the rounding does not add up.
        let mut reached = 0.0;
        for k in 1..n {
            let prev = tau[k - 1];
            let need = k as f64 * ds - reached;
            let mut t = prev + need / g(prev);
            for _ in 0..8 {
                let step = (integrate_g(prev, t, rule8()) - need) / g(t);
                t -= step;
                if step.abs() <= 1e-16 * t.abs() {
                    break;
                }
            }
            reached += integrate_g(prev, t, rule8());
            tau.push(t);
        }
        tau.push(ln100());
        // Buckets narrower than the narrowest node interval: each holds at most one node, so
        // the last node at or below a bucket's start is the interval or the one before it.
        let narrowest = tau
            .windows(2)
            .map(|p| p[1] - p[0])
            .fold(f64::INFINITY, f64::min);
        let width = 0.999 * narrowest;
        let count = (ln100() / width).ceil() as usize + 1;
        let mut buckets = Vec::with_capacity(count);
        let mut k = 0;
        for b in 0..count {
            let start = b as f64 * width;
            while k < n && tau[k + 1] <= start {
                k += 1;
            }
            buckets.push(k as u32);
        }
        Self {
            n,
            tau,
            inv_width: 1.0 / width,
            buckets,
        }
    }

    /// The nodes for `n` intervals, computed once per process.
    fn shared(n: usize) -> Arc<Self> {
        static CACHE: OnceLock<Mutex<Vec<Arc<UvNodes>>>> = OnceLock::new();
        let cache = CACHE.get_or_init(|| Mutex::new(Vec::new()));
        let mut list = cache
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(found) = list.iter().find(|u| u.n == n) {
            return Arc::clone(found);
        }
        let made = Arc::new(Self::new(n));
        list.push(Arc::clone(&made));
        made
    }
}

/// How the nodes between 10 ft and 1000 ft are placed.
#[derive(Debug, Clone)]
enum Middle {
    /// s linear in h (a fixed scale length): h_k = b1 + k Δs L.
    Linear,
    /// L_w = h: h_k = b1 e^(k Δs).
    Log,
    /// The handbook's L_u: h_k = b1 e^(τ_k).
    LogUv(Arc<UvNodes>),
}

/// The nodes s_k = s1 + k Δs (k any integer) of one stretched coordinate, and their
/// altitudes. Without kinks (fixed σ and L) one linear piece, h_k = k Δs L; with the
/// handbook's, three pieces split at b1 = 10 ft (k = 0) and b2 = 1000 ft (k = n_mid).
#[derive(Debug, Clone)]
struct Lattice {
    kinks: bool,
    s1: f64,
    ds: f64,
    n_mid: i64,
    b1: f64,
    b2: f64,
    /// The altitude per node below b1, in the middle (linear), above b2.
    dh_below: f64,
    dh_middle: f64,
    dh_above: f64,
    /// Their reciprocals and 1/Δs, for [`Self::guess`] (a product costs less than a
    /// quotient, and the guess need not be exact).
    per_dh: [f64; 3],
    per_ds: f64,
    middle: Middle,
}

impl Lattice {
    fn new(profile: &Profile, ds_max: f64) -> Result<Self, ParamError> {
        let foot = profile.foot;
        let (b1, b2) = (LOW_FT * foot, HIGH_FT * foot);
        if !profile.handbook {
            let Scale::Fixed(l) = profile.scale else {
                unreachable!("a profile without the handbook has a fixed scale length")
            };
            let dh = ds_max * l;
            return Ok(Self {
                kinks: false,
                s1: 0.0,
                ds: ds_max,
                n_mid: 0,
                b1: 0.0,
                b2: 0.0,
                dh_below: dh,
                dh_middle: dh,
                dh_above: dh,
                per_dh: [1.0 / dh; 3],
                per_ds: 1.0 / ds_max,
                middle: Middle::Linear,
            });
        }
        let (s1, s2) = (profile.stretched(b1), profile.stretched(b2));
        let n = ((s2 - s1) / ds_max).ceil().max(1.0);
        if n > MAX_NODES as f64 {
            return Err(too_many(n));
        }
        let ds = (s2 - s1) / n;
        let middle = match profile.scale {
            Scale::Fixed(_) => Middle::Linear,
            Scale::Handbook { uv: false } => Middle::Log,
            Scale::Handbook { uv: true } => Middle::LogUv(UvNodes::shared(n as usize)),
        };
        let (dh_low, dh_high) = (
            ds * profile.scale_at(LOW_FT),
            ds * profile.scale_at(HIGH_FT),
        );
        Ok(Self {
            kinks: true,
            s1,
            ds,
            n_mid: n as i64,
            b1,
            b2,
            dh_below: dh_low,
            dh_middle: dh_low,
            dh_above: dh_high,
            per_dh: [1.0 / dh_low, 1.0 / dh_low, 1.0 / dh_high],
            per_ds: 1.0 / ds,
            middle,
        })
    }

    /// The altitude of node k.
    fn altitude(&self, k: i64) -> f64 {
        if !self.kinks {
            return k as f64 * self.dh_middle;
        }
        if k <= 0 {
            self.b1 + k as f64 * self.dh_below
        } else if k >= self.n_mid {
            self.b2 + (k - self.n_mid) as f64 * self.dh_above
        } else {
            match &self.middle {
                Middle::Linear => self.b1 + k as f64 * self.dh_middle,
                Middle::Log => self.b1 * (k as f64 * self.ds).exp(),
                Middle::LogUv(nodes) => self.b1 * nodes.tau[k as usize].exp(),
            }
        }
    }

    /// The region an interval [k, k + 1] lies in.
    fn region(&self, k: i64) -> Region {
        if !self.kinks || (0..self.n_mid).contains(&k) {
            Region::Middle
        } else if k < 0 {
            Region::Below
        } else {
            Region::Above
        }
    }

    /// About the node at or below `h` (exact up to one node either way); `tau` is ln(h/b1)
    /// when b1 <= h < b2 and a log middle needs it.
    #[inline(always)]
    fn guess(&self, h: f64, tau: f64) -> i64 {
        let [below, middle, above] = self.per_dh;
        if !self.kinks {
            return floor(h * middle);
        }
        if h < self.b1 {
            floor((h - self.b1) * below)
        } else if h >= self.b2 {
            self.n_mid + ((h - self.b2) * above) as i64
        } else {
            match &self.middle {
                Middle::Linear => ((h - self.b1) * middle).floor() as i64,
                Middle::Log => (tau * self.per_ds) as i64,
                Middle::LogUv(nodes) => {
                    let b = ((tau * nodes.inv_width) as usize).min(nodes.buckets.len() - 1);
                    i64::from(nodes.buckets[b])
                }
            }
        }
    }

    fn needs_tau(&self) -> bool {
        self.kinks && !matches!(self.middle, Middle::Linear)
    }

    /// ln(h/b1) where [`Self::guess`] uses it.
    fn tau(&self, h: f64) -> f64 {
        if self.needs_tau() && h >= self.b1 && h < self.b2 {
            (h / self.b1).ln()
        } else {
            0.0
        }
    }
}

/// ⌊x⌋ as an integer (saturating, NaN to 0, as `as`): a truncation and a compare, where
/// `f64::floor` is a library call on the baseline x86-64 the wheels are built for.
#[inline(always)]
fn floor(x: f64) -> i64 {
    let t = x as i64;
    t - i64::from(x < t as f64)
}

fn too_many(n: f64) -> ParamError {
    ParamError::Inconsistent(format!(
        "the turbulence table would need {n:.0} nodes for one component, more than \
         {MAX_NODES}: the range spans too many scale lengths (a fixed scale length far \
         shorter than the altitudes the run can reach)"
    ))
}

// --- the sums at the nodes ---------------------------------------------------------------

/// A chunk of four lines' (cos, sin): of their angles, or of their step Ω̂Δs.
#[derive(Debug, Clone, Copy)]
struct Rotation {
    cos: f64x4,
    sin: f64x4,
}

/// A chunk of four lines' weights â, âΩ̂, âΩ̂², âΩ̂³ (zero for padding).
#[derive(Debug, Clone, Copy)]
struct Weights([f64x4; 4]);

/// One component's lines in lanes of four, padded with zero lines to an even number of
/// lanes (for the pairs of [`node_sums`]): what every chunk's sums start from, packed
/// once per field instead of once per chunk.
#[derive(Debug, Clone)]
struct Packed {
    /// Ω̂_n.
    omega: Vec<f64x4>,
    /// φ_i,n.
    phase: Vec<f64x4>,
    /// â, âΩ̂, âΩ̂², âΩ̂³.
    weights: Vec<Weights>,
}

/// How many lanes of four `lines` lines take, padded to an even number.
fn padded_lanes(lines: usize) -> usize {
    let chunks = lines.div_ceil(4);
    chunks + chunks % 2
}

/// Lane group `j` of `v` (zero past its end).
fn lane(v: &[f64], j: usize) -> f64x4 {
    f64x4::from([0, 1, 2, 3].map(|l| v.get(4 * j + l).copied().unwrap_or(0.0)))
}

impl Packed {
    fn new(omega: &[f64], amp: &[f64], phase: &[f64]) -> Self {
        let padded = padded_lanes(omega.len());
        let omega_lanes: Vec<f64x4> = (0..padded).map(|j| lane(omega, j)).collect();
        let weights = omega_lanes
            .iter()
            .enumerate()
            .map(|(j, &w)| {
                let a = lane(amp, j);
                Weights([a, a * w, a * w * w, a * w * w * w])
            })
            .collect();
        Self {
            phase: (0..padded).map(|j| lane(phase, j)).collect(),
            omega: omega_lanes,
            weights,
        }
    }
}

/// ξ, ξ', ξ'' and ξ''' of one component at `count` nodes s_0 + j Δs, j = 0…count−1, from
/// its packed `lines` and their steps `rotation` ([`rotations`]).
///
/// Each line's angle starts at Ω̂ s_0 + φ (one sincos) and advances by the angle-addition
/// recurrence (cos, sin)(θ + Ω̂Δs) = (c cδ − s sδ, s cδ + c sδ), four lanes at a time. Each
/// step rounds the rotation by ~1 ulp, so after K nodes the angle and the amplitude are off
/// by ~K ε (K = 10⁴: 2e-12), far below the interpolation error; the tests check it.
fn node_sums(lines: &Packed, rotation: &[Rotation], s0: f64, count: usize) -> Vec<[f64; 4]> {
    // Agner Fog's vectorised sincos (wide): within a few ulps for the angles here
    // (|Ω̂ s0| < 1e8, where its three-part reduction is exact).
    let mut angles: Vec<Rotation> = lines
        .omega
        .iter()
        .zip(&lines.phase)
        .map(|(&w, &phi)| {
            let (sin, cos) = w.mul_add(f64x4::splat(s0), phi).sin_cos();
            Rotation { cos, sin }
        })
        .collect();
    #[inline(always)]
    fn advance(z: Rotation, r: Rotation) -> Rotation {
        Rotation {
            cos: z.cos.mul_sub(r.cos, z.sin * r.sin),
            sin: z.sin.mul_add(r.cos, z.cos * r.sin),
        }
    }
    let weights = &lines.weights[..];
    let step = &rotation[..weights.len()];
    let mut out = Vec::with_capacity(count);
    for _ in 0..count {
        // Two sets of accumulators, in registers: the additions into one set are a chain
        // of dependent FMAs.
        let mut even = [f64x4::ZERO; 4];
        let mut odd = [f64x4::ZERO; 4];
        for ((w, z), r) in weights
            .chunks_exact(2)
            .zip(angles.chunks_exact_mut(2))
            .zip(step.chunks_exact(2))
        {
            let (z0, z1) = (z[0], z[1]);
            even[0] = w[0].0[0].mul_add(z0.cos, even[0]);
            even[1] = w[0].0[1].mul_add(z0.sin, even[1]);
            even[2] = w[0].0[2].mul_add(z0.cos, even[2]);
            even[3] = w[0].0[3].mul_add(z0.sin, even[3]);
            odd[0] = w[1].0[0].mul_add(z1.cos, odd[0]);
            odd[1] = w[1].0[1].mul_add(z1.sin, odd[1]);
            odd[2] = w[1].0[2].mul_add(z1.cos, odd[2]);
            odd[3] = w[1].0[3].mul_add(z1.sin, odd[3]);
            z[0] = advance(z0, r[0]);
            z[1] = advance(z1, r[1]);
        }
        // ξ = Σ â cos, ξ' = −Σ âΩ̂ sin, ξ'' = −Σ âΩ̂² cos, ξ''' = Σ âΩ̂³ sin.
        out.push([
            (even[0] + odd[0]).reduce_add(),
            -(even[1] + odd[1]).reduce_add(),
            -(even[2] + odd[2]).reduce_add(),
            (even[3] + odd[3]).reduce_add(),
        ]);
    }
    out
}

/// (cos, sin)(Ω̂_n Δs) in lanes of four, as many as [`Packed`] has: a padding lane's
/// lines do not rotate.
fn rotations(omega: &[f64], ds: f64) -> Vec<Rotation> {
    let chunks = omega.len().div_ceil(4);
    (0..padded_lanes(omega.len()))
        .map(|j| {
            if j >= chunks {
                return Rotation {
                    cos: f64x4::ONE,
                    sin: f64x4::ZERO,
                };
            }
            let (sin, cos) = (lane(omega, j) * f64x4::splat(ds)).sin_cos();
            Rotation { cos, sin }
        })
        .collect()
}

/// The degree-7 Hermite polynomial in x ∈ [0, 1] through f, f', f'', f''' at x = 0 (`a`)
/// and x = 1 (`b`), the derivatives already times Δh, Δh², Δh³: its coefficients c_0…c_7.
fn septic(a: [f64; 4], b: [f64; 4]) -> [f64; 8] {
    let (c0, c1, c2, c3) = (a[0], a[1], 0.5 * a[2], a[3] / 6.0);
    // What the cubic part leaves at x = 1, for each derivative; the top coefficients solve
    // [1 1 1 1; 4 5 6 7; 12 20 30 42; 24 60 120 210] c = (A, B, C, D).
    let big_a = b[0] - (c0 + c1 + c2 + c3);
    let big_b = b[1] - (c1 + 2.0 * c2 + 3.0 * c3);
    let big_c = b[2] - (2.0 * c2 + 6.0 * c3);
    let big_d = b[3] - 6.0 * c3;
    [
        c0,
        c1,
        c2,
        c3,
        35.0 * big_a - 15.0 * big_b + 2.5 * big_c - big_d / 6.0,
        -84.0 * big_a + 39.0 * big_b - 7.0 * big_c + 0.5 * big_d,
        70.0 * big_a - 34.0 * big_b + 6.5 * big_c - 0.5 * big_d,
        -20.0 * big_a + 10.0 * big_b - 2.0 * big_c + big_d / 6.0,
    ]
}

/// The polynomial's value at x, by Estrin's scheme: a dependency chain of three levels
/// instead of Horner's seven (the evaluation is latency-bound). The table evaluates four
/// at once ([`estrin`]); this is the one-lane form for the tests.
#[cfg(test)]
fn horner(c: &[f64; 8], x: f64) -> f64 {
    let x2 = x * x;
    let x4 = x2 * x2;
    let low = (c[0] + c[1] * x) + (c[2] + c[3] * x) * x2;
    let high = (c[4] + c[5] * x) + (c[6] + c[7] * x) * x2;
    low + high * x4
}

/// The polynomial's derivative in x (Estrin's scheme), the one-lane form of
/// [`estrin_slope`].
#[cfg(test)]
fn horner_slope(c: &[f64; 8], x: f64) -> f64 {
    let x2 = x * x;
    let x4 = x2 * x2;
    let low = (c[1] + 2.0 * c[2] * x) + (3.0 * c[3] + 4.0 * c[4] * x) * x2;
    let high = (5.0 * c[5] + 6.0 * c[6] * x) + 7.0 * c[7] * x2;
    low + high * x4
}

/// The value at x of degree-7 polynomials, one per lane of `T` (f64, f64x2, f64x4), by
/// Estrin's scheme: a dependency chain of three levels instead of Horner's seven (the
/// evaluation is latency-bound). The same operations in every lane width.
#[inline(always)]
fn estrin<T: Lane>(c: &[T; 8], x: f64) -> T {
    let x = T::splat(x);
    let x2 = x * x;
    let x4 = x2 * x2;
    let low = (c[0] + c[1] * x) + (c[2] + c[3] * x) * x2;
    let high = (c[4] + c[5] * x) + (c[6] + c[7] * x) * x2;
    low + high * x4
}

/// Their derivatives in x (Estrin's scheme).
#[inline(always)]
fn estrin_slope<T: Lane>(c: &[T; 8], x: f64) -> T {
    let x = T::splat(x);
    let x2 = x * x;
    let x4 = x2 * x2;
    let k = T::splat;
    let low = (c[1] + k(2.0) * c[2] * x) + (k(3.0) * c[3] + k(4.0) * c[4] * x) * x2;
    let high = (k(5.0) * c[5] + k(6.0) * c[6] * x) + k(7.0) * c[7] * x2;
    low + high * x4
}

/// A lane width the table's polynomials are stored and evaluated in: as many lanes as the
/// grid has components, so that no storage goes to padding.
trait Lane: Copy + std::ops::Add<Output = Self> + std::ops::Mul<Output = Self> {
    fn splat(x: f64) -> Self;
}

impl Lane for f64 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
}

impl Lane for f64x2 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        f64x2::splat(x)
    }
}

impl Lane for f64x4 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        f64x4::splat(x)
    }
}

/// A chunk's polynomials, per interval, coefficient by coefficient, lane l = the grid's
/// l-th component.
enum Coef {
    One(Box<[[f64; 8]; CHUNK]>),
    Two(Box<[[f64x2; 8]; CHUNK]>),
    /// Three components (a last lane of zeros).
    Four(Box<[[f64x4; 8]; CHUNK]>),
}

impl std::fmt::Debug for Coef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Coef")
    }
}

// --- the field ---------------------------------------------------------------------------

/// Intervals per chunk of a grid: the unit in which the table is built.
pub const CHUNK: usize = 32;
/// Chunks per block, and blocks per grid: a grid spans `CHUNK · BLOCK · BLOCKS` = 2²¹
/// intervals centred on its lattice's node 0, built as the bodies reach them.
const BLOCK: usize = 256;
const BLOCKS: usize = 256;
/// The chunk index of lattice node 0's chunk within a grid's window.
const HALF: i64 = (BLOCK * BLOCKS / 2) as i64;

/// CHUNK intervals of one grid, lattice nodes k0 … k0 + CHUNK.
#[derive(Debug)]
struct Chunk {
    nodes: [f64; CHUNK + 1],
    inv_dh: [f64; CHUNK],
    /// Per interval: the degree-7 Hermite polynomials in x = (h − h_j)/(h_(j+1) − h_j) of
    /// the grid's components, one per lane: one evaluation gives them all.
    coef: Coef,
}

/// A block of chunk slots, each filled once, on first use (fixed sizes: the lookups need
/// no bounds checks).
type Block = Box<[OnceLock<Box<Chunk>>; BLOCK]>;

/// `n` empty slots, boxed as an array.
fn slots<T, const N: usize>() -> Box<[OnceLock<T>; N]> {
    let slots: Box<[OnceLock<T>]> = (0..N).map(|_| OnceLock::new()).collect();
    match slots.try_into() {
        Ok(array) => array,
        Err(_) => unreachable!("N slots were made"),
    }
}

/// The table of the components that share one stretched coordinate: chunks of the lattice,
/// built on first use. A chunk's values depend only on the spec and its index (its node
/// sums start from a sincos at its own first node), so the field does not depend on the
/// order in which a run, its lanes or other threads reach the chunks.
struct Grid {
    lattice: Lattice,
    /// The components (0 = u, 1 = v, 2 = w) it holds, in order.
    components: Vec<usize>,
    /// The same, as a fixed array (the first `components.len()` entries): the evaluation's
    /// lane-to-component map, without bounds checks.
    slots: [usize; 3],
    blocks: Box<[OnceLock<Block>; BLOCKS]>,
}

impl std::fmt::Debug for Grid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Grid")
            .field("components", &self.components)
            .field("chunks", &self.chunks())
            .finish_non_exhaustive()
    }
}

impl Grid {
    fn new(lattice: Lattice, component: usize) -> Self {
        Self {
            lattice,
            components: vec![component],
            slots: [component; 3],
            blocks: slots(),
        }
    }

    /// The number of chunks built.
    fn chunks(&self) -> usize {
        self.blocks
            .iter()
            .filter_map(OnceLock::get)
            .map(|b| b.iter().filter(|c| c.get().is_some()).count())
            .sum()
    }

    /// The slot of chunk `c` (lattice intervals c·CHUNK …), None outside the window.
    #[inline(always)]
    fn slot(&self, c: i64) -> Option<&OnceLock<Box<Chunk>>> {
        // Below the window the sum wraps to above it: one comparison for both ends.
        let index = c.wrapping_add(HALF) as u64;
        if index >= (BLOCK * BLOCKS) as u64 {
            return None;
        }
        let index = index as usize;
        let block = &self.blocks[index / BLOCK];
        let block = match block.get() {
            Some(block) => block,
            None => new_block(block),
        };
        Some(&block[index % BLOCK])
    }
}

/// A block's slots, made the first time one of its chunks is reached (out of line: the
/// lookups' fast path stays short).
#[cold]
#[inline(never)]
fn new_block(block: &OnceLock<Block>) -> &Block {
    block.get_or_init(slots)
}

/// A turbulence part's field: the lines, the altitude dependence, and the table that
/// evaluates it (see the module documentation).
pub struct TurbulenceField {
    spec: TurbulenceSpec,
    /// The lines and what the table's sums take from them, made at the first evaluation
    /// (in the thread of the run that needs it, not in the one that prepares the runs).
    waves: OnceLock<Waves>,
    profiles: [Profile; 3],
    /// σ0 of u, v, w: σ_w for the handbook's intensities, the fixed σ otherwise.
    sigma0: [f64; 3],
    /// e_u in Earth axes (north, east); e_v = (−e_u.y, e_u.x), e_w = down.
    axis: [f64; 2],
    grids: Vec<Grid>,
    /// Whether some grid locates in ln h between 10 ft and 1000 ft.
    tau_b1: Option<f64>,
    tau_b2: f64,
}

/// A field's lines, their unit amplitudes, each component's packed for the node sums, and
/// each grid's steps (cos, sin)(Ω̂_n Δs).
#[derive(Debug)]
struct Waves {
    lines: Lines,
    amplitudes: [Vec<f64>; 3],
    packed: [Packed; 3],
    rotation: Vec<Vec<Rotation>>,
}

impl std::fmt::Debug for TurbulenceField {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TurbulenceField")
            .field("spec", &self.spec)
            .field("grids", &self.grids)
            .finish_non_exhaustive()
    }
}

/// Two fields are equal when their specs are, the range aside: the range only says which
/// chunks are built at once, and the values do not depend on it.
impl PartialEq for TurbulenceField {
    fn eq(&self, other: &Self) -> bool {
        same_field(&self.spec, &other.spec)
    }
}

/// Whether two specs give the same field: all equal but the range.
fn same_field(a: &TurbulenceSpec, b: &TurbulenceSpec) -> bool {
    (a.form, a.seed, a.lines, a.band, a.w20, a.foot)
        == (b.form, b.seed, b.lines, b.band, b.w20, b.foot)
        && (a.sigma, a.scale_length, a.direction) == (b.sigma, b.scale_length, b.direction)
}

impl TurbulenceField {
    /// The field of `spec`, its table built at once over `spec.range` (and, elsewhere, as
    /// it is evaluated).
    ///
    /// # Errors
    ///
    /// [`ParamError`] naming a parameter out of range, or for a range that would need
    /// more than [`MAX_NODES`] nodes.
    pub fn new(spec: &TurbulenceSpec) -> Result<Self, ParamError> {
        spec.validate()?;
        let field = Self::unbuilt(spec)?;
        field.build(spec.range)?;
        Ok(field)
    }

    /// The field of `spec` with no chunk built yet: each is built the first time a body
    /// reaches it (`spec.range` is not used). What a run's wind holds: the altitudes it
    /// will reach are not known in advance.
    ///
    /// # Errors
    ///
    /// [`ParamError`] naming a parameter out of range (the range aside).
    pub fn unbuilt(spec: &TurbulenceSpec) -> Result<Self, ParamError> {
        spec.validate_part()?;
        let handbook = spec.sigma.is_none() || spec.scale_length.is_none();
        let profiles = [0, 1, 2].map(|i| Profile {
            scale: match spec.scale_length {
                Some(l) => Scale::Fixed(l[i]),
                None => Scale::Handbook { uv: i < 2 },
            },
            ratio_uv: spec.sigma.is_none() && i < 2,
            handbook,
            foot: spec.foot,
        });
        let sigma0 = spec.sigma.unwrap_or([0.1 * spec.w20; 3]);
        let axis = match spec.direction {
            None => [1.0, 0.0],
            Some(d) => {
                let d = d.to_radians();
                [-d.cos(), -d.sin()]
            }
        };
        let ds_max = STEP_PHASE / spec.band.1;
        let mut grids: Vec<Grid> = Vec::new();
        let mut tau_b1 = None;
        for i in 0..3 {
            if let Some(grid) = grids
                .iter_mut()
                .find(|g| profiles[g.components[0]] == profiles[i])
            {
                grid.components.push(i);
                continue;
            }
            let lattice = Lattice::new(&profiles[i], ds_max)?;
            if lattice.needs_tau() {
                tau_b1 = Some(lattice.b1);
            }
            grids.push(Grid::new(lattice, i));
        }
        for grid in &mut grids {
            for (l, &i) in grid.components.iter().enumerate() {
                grid.slots[l] = i;
            }
        }
        Ok(Self {
            spec: spec.clone(),
            waves: OnceLock::new(),
            profiles,
            sigma0,
            axis,
            grids,
            tau_b1,
            tau_b2: HIGH_FT * spec.foot,
        })
    }

    /// [`Self::unbuilt`], shared: the field of a spec equal to one of the last
    /// [`SHARED`] asked for is that one (with the chunks it has built), so repeated runs
    /// in the same turbulence build its table once. The values do not depend on which
    /// chunks are built, so sharing changes no result.
    ///
    /// # Errors
    ///
    /// As [`Self::unbuilt`].
    pub fn shared(spec: &TurbulenceSpec) -> Result<Arc<Self>, ParamError> {
        static RECENT: Mutex<Vec<Arc<TurbulenceField>>> = Mutex::new(Vec::new());
        let lock = || {
            RECENT
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner)
        };
        // Looked up by spec first: a field found costs no preparation. Only valid specs
        // are kept, and one with a NaN equals none.
        let found = |recent: &mut Vec<Arc<TurbulenceField>>| {
            let k = recent.iter().position(|f| same_field(&f.spec, spec))?;
            let found = recent.remove(k);
            recent.push(Arc::clone(&found));
            Some(found)
        };
        if let Some(field) = found(&mut lock()) {
            return Ok(field);
        }
        let probe = Self::unbuilt(spec)?;
        let mut recent = lock();
        // Another thread may have made it meanwhile.
        if let Some(field) = found(&mut recent) {
            return Ok(field);
        }
        let made = Arc::new(probe);
        if recent.len() == SHARED {
            recent.remove(0);
        }
        recent.push(Arc::clone(&made));
        Ok(made)
    }

    /// Build the chunks that cover the altitudes [lo, hi].
    fn build(&self, (lo, hi): (f64, f64)) -> Result<(), ParamError> {
        for (g, grid) in self.grids.iter().enumerate() {
            let lat = &grid.lattice;
            let k_lo = lat.guess(lo, lat.tau(lo)) - 1;
            let k_hi = lat.guess(hi, lat.tau(hi)) + 1;
            let count = k_hi.saturating_sub(k_lo);
            if count > MAX_NODES as i64 {
                return Err(too_many(count as f64));
            }
            let chunk = CHUNK as i64;
            for c in k_lo.div_euclid(chunk)..=k_hi.div_euclid(chunk) {
                let _ = self.chunk(g, c);
            }
        }
        Ok(())
    }

    /// Chunk `c` of grid `g`, built on first use; None outside the grid's window.
    #[inline(always)]
    fn chunk(&self, g: usize, c: i64) -> Option<&Chunk> {
        let slot = self.grids[g].slot(c)?;
        Some(slot.get_or_init(|| Box::new(self.tabulate(g, c))))
    }

    /// Chunk `c` of grid `g` in its `slot`, built the first time it is reached (out of
    /// line: the lookups' fast path stays short).
    #[cold]
    #[inline(never)]
    fn new_chunk<'a>(&'a self, slot: &'a OnceLock<Box<Chunk>>, g: usize, c: i64) -> &'a Chunk {
        slot.get_or_init(|| Box::new(self.tabulate(g, c)))
    }

    /// Chunk `c` of grid `g`: its nodes and polynomials.
    fn tabulate(&self, g: usize, c: i64) -> Chunk {
        let grid = &self.grids[g];
        let lat = &grid.lattice;
        let k0 = c * CHUNK as i64;
        let nodes: [f64; CHUNK + 1] = std::array::from_fn(|m| lat.altitude(k0 + m as i64));
        // The geometry at each node on the side of the interval that starts there (the
        // last node: of the one that ends there); the other side differs only at a kink.
        let region_of = |m: usize| lat.region(k0 + m as i64);
        let profile = &self.profiles[grid.components[0]];
        let geo: [Geometry; CHUNK + 1] =
            std::array::from_fn(|m| profile.geometry(nodes[m], region_of(m.min(CHUNK - 1))));
        let s0 = lat.s1 + k0 as f64 * lat.ds;
        let waves = self.waves();
        let sums: Vec<Vec<[f64; 4]>> = grid
            .components
            .iter()
            .map(|&i| node_sums(&waves.packed[i], &waves.rotation[g], s0, CHUNK + 1))
            .collect();
        let mut inv_dh = [0.0; CHUNK];
        let mut coef: Vec<[[f64; 4]; 8]> = Vec::with_capacity(CHUNK);
        // W and its derivatives at a node, the derivatives times Δh^k for x = (h − h_j)/Δh.
        let scaled = |sigma0: f64, xi: &[f64; 4], geo: &Geometry, dh: f64| {
            let w = geo.field(xi);
            [
                sigma0 * w[0],
                sigma0 * w[1] * dh,
                sigma0 * w[2] * dh * dh,
                sigma0 * w[3] * dh * dh * dh,
            ]
        };
        for m in 0..CHUNK {
            let dh = nodes[m + 1] - nodes[m];
            inv_dh[m] = 1.0 / dh;
            let region = region_of(m);
            let kink;
            let end = if m + 1 < CHUNK && region_of(m + 1) != region {
                kink = profile.geometry(nodes[m + 1], region);
                &kink
            } else {
                &geo[m + 1]
            };
            let mut lanes = [[0.0; 4]; 8];
            for (k, &i) in grid.components.iter().enumerate() {
                let a = scaled(self.sigma0[i], &sums[k][m], &geo[m], dh);
                let b = scaled(self.sigma0[i], &sums[k][m + 1], end, dh);
                for (d, c) in septic(a, b).into_iter().enumerate() {
                    lanes[d][k] = c;
                }
            }
            coef.push(lanes);
        }
        let coef = match grid.components.len() {
            1 => Coef::One(Box::new(std::array::from_fn(|m| coef[m].map(|c| c[0])))),
            2 => Coef::Two(Box::new(std::array::from_fn(|m| {
                coef[m].map(|c| f64x2::from([c[0], c[1]]))
            }))),
            _ => Coef::Four(Box::new(std::array::from_fn(|m| coef[m].map(f64x4::from)))),
        };
        Chunk {
            nodes,
            inv_dh,
            coef,
        }
    }

    /// The chunk and interval of grid `g` that hold `h` (`tau` = ln(h/b1) where a log
    /// lattice needs it), None outside the window (or where the guess is off by more than
    /// it can be, which it cannot for a finite h).
    #[inline(always)]
    fn locate(&self, g: usize, h: f64, tau: f64) -> Option<(&Chunk, usize)> {
        self.locate_in(g, &self.grids[g], h, tau)
    }

    /// [`Self::locate`] in `grid`, grid `g`.
    #[inline(always)]
    fn locate_in<'a>(
        &'a self,
        g: usize,
        grid: &'a Grid,
        h: f64,
        tau: f64,
    ) -> Option<(&'a Chunk, usize)> {
        let mut k = grid.lattice.guess(h, tau);
        // The guess is exact up to one node either way (two where it multiplies by a
        // rounded reciprocal at a node, within ulps of it).
        for _ in 0..4 {
            let c = k.div_euclid(CHUNK as i64);
            let slot = grid.slot(c)?;
            let chunk = match slot.get() {
                Some(chunk) => chunk,
                None => self.new_chunk(slot, g, c),
            };
            let m = k.rem_euclid(CHUNK as i64) as usize;
            if h < chunk.nodes[m] {
                k -= 1;
            } else if h >= chunk.nodes[m + 1] {
                k += 1;
            } else {
                // Also a NaN: every comparison fails, and the polynomial gives NaN.
                return Some((chunk, m));
            }
        }
        None
    }

    /// The spec the field was built from.
    pub fn spec(&self) -> &TurbulenceSpec {
        &self.spec
    }

    /// The lines of the seed.
    pub fn lines(&self) -> &Lines {
        &self.waves().lines
    }

    /// The lines and what the sums take from them, made on first use.
    fn waves(&self) -> &Waves {
        self.waves.get_or_init(|| {
            let spec = &self.spec;
            let lines = Lines::new(spec.seed, spec.lines, spec.band);
            let amplitudes = lines.unit_amplitudes(spec.form);
            let packed =
                [0, 1, 2].map(|i| Packed::new(&lines.omega, &amplitudes[i], &lines.phase[i]));
            let rotation = self
                .grids
                .iter()
                .map(|g| rotations(&lines.omega, g.lattice.ds))
                .collect();
            Waves {
                lines,
                amplitudes,
                packed,
                rotation,
            }
        })
    }

    /// The number of table intervals built so far, over all grids.
    pub fn node_count(&self) -> usize {
        self.grids.iter().map(|g| g.chunks() * CHUNK).sum()
    }

    /// The stretched coordinates s_u, s_v, s_w at altitude `h` (§5.1.6), directly.
    pub fn stretched(&self, h: f64) -> [f64; 3] {
        [0, 1, 2].map(|i| self.profiles[i].stretched(h))
    }

    /// σ_u, σ_v, σ_w at altitude `h`.
    pub fn sigma(&self, h: f64) -> [f64; 3] {
        [0, 1, 2].map(|i| {
            let p = &self.profiles[i];
            self.sigma0[i] * p.geometry(h, p.region(h)).r[0]
        })
    }

    /// The components W_u, W_v, W_w along the turbulence axes and their derivatives in h,
    /// by the direct sum over the lines (the definition; ~3M cosines).
    pub fn direct(&self, h: f64) -> ([f64; 3], [f64; 3]) {
        let mut value = [0.0; 3];
        let mut slope = [0.0; 3];
        for i in 0..3 {
            let p = &self.profiles[i];
            let s = p.stretched(h);
            let geo = p.geometry(h, p.region(h));
            let (mut x, mut x1) = (0.0, 0.0);
            let waves = self.waves();
            let lines = waves.lines.omega.iter().zip(&waves.lines.phase[i]);
            for ((&w, &phi), &a) in lines.zip(&waves.amplitudes[i]) {
                let (sin, cos) = libm::sincos(w * s + phi);
                x += a * cos;
                x1 -= a * w * sin;
            }
            let w = geo.field(&[x, x1, 0.0, 0.0]);
            value[i] = self.sigma0[i] * w[0];
            slope[i] = self.sigma0[i] * w[1];
        }
        (value, slope)
    }

    /// ln(h/b1) where a log lattice locates by it (0 elsewhere).
    #[inline(always)]
    fn tau(&self, h: f64) -> f64 {
        match self.tau_b1 {
            Some(b1) if h >= b1 && h < self.tau_b2 => (h / b1).ln(),
            _ => 0.0,
        }
    }

    /// The components along the turbulence axes and their h-derivatives, from the table
    /// (from the direct sum outside its window).
    #[inline]
    pub fn components(&self, h: f64) -> ([f64; 3], [f64; 3]) {
        let tau = self.tau(h);
        let (mut value, mut slope) = ([0.0; 3], [0.0; 3]);
        for (g, grid) in self.grids.iter().enumerate() {
            let Some((chunk, j)) = self.locate(g, h, tau) else {
                return self.direct(h);
            };
            let x = (h - chunk.nodes[j]) * chunk.inv_dh[j];
            let scale = chunk.inv_dh[j];
            let c = &grid.slots;
            match &chunk.coef {
                Coef::One(p) => {
                    value[c[0]] = estrin(&p[j], x);
                    slope[c[0]] = scale * estrin_slope(&p[j], x);
                }
                Coef::Two(p) => {
                    let (v, d) = (
                        estrin(&p[j], x).to_array(),
                        estrin_slope(&p[j], x).to_array(),
                    );
                    for l in 0..2 {
                        value[c[l]] = v[l];
                        slope[c[l]] = scale * d[l];
                    }
                }
                Coef::Four(p) => {
                    let (v, d) = (
                        estrin(&p[j], x).to_array(),
                        estrin_slope(&p[j], x).to_array(),
                    );
                    for l in 0..3 {
                        value[c[l]] = v[l];
                        slope[c[l]] = scale * d[l];
                    }
                }
            }
        }
        (value, slope)
    }

    /// The components along the turbulence axes, from the table: the value only.
    #[inline]
    pub fn components_value(&self, h: f64) -> [f64; 3] {
        let tau = self.tau(h);
        // Written at `slot & 3` (a slot is 0, 1 or 2): no bounds checks.
        let mut value = [0.0; 4];
        for (g, grid) in self.grids.iter().enumerate() {
            let Some((chunk, j)) = self.locate_in(g, grid, h, tau) else {
                return self.direct(h).0;
            };
            evaluate_in(grid, chunk, j, h, &mut value);
        }
        [value[0], value[1], value[2]]
    }

    /// [`Self::components_value`] at two altitudes, the two bodies' (about L apart, within
    /// one node interval or two): each grid's interval for `h3` is found from `h1`'s by a
    /// step or two within its chunk, where the chunk holds `h3`. The same values bit for bit.
    #[inline]
    pub fn components_value2(&self, h1: f64, h3: f64) -> ([f64; 3], [f64; 3]) {
        let tau = self.tau(h1);
        let (mut v1, mut v3) = ([0.0; 4], [0.0; 4]);
        for (g, grid) in self.grids.iter().enumerate() {
            let Some((chunk, j)) = self.locate_in(g, grid, h1, tau) else {
                return (self.direct(h1).0, self.components_value(h3));
            };
            evaluate_in(grid, chunk, j, h1, &mut v1);
            match nearby(chunk, j, h3) {
                Some(m) => evaluate_in(grid, chunk, m, h3, &mut v3),
                None => match self.locate_in(g, grid, h3, self.tau(h3)) {
                    Some((other, m)) => evaluate_in(grid, other, m, h3, &mut v3),
                    None => return (self.components_value(h1), self.direct(h3).0),
                },
            }
        }
        ([v1[0], v1[1], v1[2]], [v3[0], v3[1], v3[2]])
    }

    /// Turbulence-axes components to Earth axes (north, east, down).
    #[inline]
    fn to_earth(&self, w: [f64; 3]) -> [f64; 3] {
        let [eu_x, eu_y] = self.axis;
        [w[0] * eu_x - w[1] * eu_y, w[0] * eu_y + w[1] * eu_x, w[2]]
    }

    /// The field's velocity in Earth axes (NED, the part's units) at altitude `h`.
    #[inline]
    pub fn velocity(&self, h: f64) -> [f64; 3] {
        self.to_earth(self.components_value(h))
    }

    /// [`Self::velocity`] at two altitudes, the two bodies'.
    #[inline]
    pub fn velocity2(&self, h1: f64, h3: f64) -> ([f64; 3], [f64; 3]) {
        let (a, b) = self.components_value2(h1, h3);
        (self.to_earth(a), self.to_earth(b))
    }

    /// The velocity in Earth axes and its derivative in altitude, dW/dh.
    #[inline]
    pub fn velocity_and_slope(&self, h: f64) -> ([f64; 3], [f64; 3]) {
        let (v, d) = self.components(h);
        (self.to_earth(v), self.to_earth(d))
    }

    /// The velocity in Earth axes at altitude `h` in any scalar the model runs on.
    #[inline]
    pub fn velocity_at<T: TurbulenceScalar>(&self, h: T) -> [T; 3] {
        T::turbulence(self, h)
    }
}

/// The scalars a [`TurbulenceField`] evaluates in: f64, dual numbers (the derivative goes
/// through the interpolating polynomial) and SIMD lanes (lane by lane).
pub trait TurbulenceScalar: Copy {
    /// The field's Earth-axes velocity at altitude `h`.
    fn turbulence(field: &TurbulenceField, h: Self) -> [Self; 3];

    /// The velocities at the two bodies' altitudes, which f64 and lanes look up together.
    #[inline]
    fn turbulence2(field: &TurbulenceField, h1: Self, h3: Self) -> ([Self; 3], [Self; 3]) {
        (Self::turbulence(field, h1), Self::turbulence(field, h3))
    }
}

impl TurbulenceScalar for f64 {
    #[inline]
    fn turbulence(field: &TurbulenceField, h: f64) -> [f64; 3] {
        field.velocity(h)
    }

    #[inline]
    fn turbulence2(field: &TurbulenceField, h1: f64, h3: f64) -> ([f64; 3], [f64; 3]) {
        field.velocity2(h1, h3)
    }
}

impl TurbulenceScalar for Dual64 {
    #[inline]
    fn turbulence(field: &TurbulenceField, h: Dual64) -> [Dual64; 3] {
        let (v, d) = field.velocity_and_slope(h.re);
        [0, 1, 2].map(|i| Dual64::new(v[i], d[i] * h.eps))
    }
}

impl TurbulenceScalar for WideF64x4 {
    #[inline]
    fn turbulence(field: &TurbulenceField, h: WideF64x4) -> [WideF64x4; 3] {
        let lanes = h.0.to_array().map(|x| field.velocity(x));
        [0, 1, 2].map(|i| WideF64x4(f64x4::from(lanes.map(|v| v[i]))))
    }

    #[inline]
    fn turbulence2(
        field: &TurbulenceField,
        h1: WideF64x4,
        h3: WideF64x4,
    ) -> ([WideF64x4; 3], [WideF64x4; 3]) {
        let (a, b) = (h1.0.to_array(), h3.0.to_array());
        let lanes: [([f64; 3], [f64; 3]); 4] = std::array::from_fn(|l| field.velocity2(a[l], b[l]));
        let pack = |v: [[f64; 3]; 4]| [0, 1, 2].map(|i| WideF64x4(f64x4::from(v.map(|w| w[i]))));
        (pack(lanes.map(|v| v.0)), pack(lanes.map(|v| v.1)))
    }
}

/// The grid's components at `h` in interval `j` of `chunk`, written into `value` at the
/// grid's slots (`slot & 3`: no bounds checks).
#[inline(always)]
fn evaluate_in(grid: &Grid, chunk: &Chunk, j: usize, h: f64, value: &mut [f64; 4]) {
    let x = (h - chunk.nodes[j]) * chunk.inv_dh[j];
    let c = grid.slots.map(|i| i & 3);
    match &chunk.coef {
        Coef::One(p) => value[c[0]] = estrin(&p[j], x),
        Coef::Two(p) => {
            let v = estrin(&p[j], x).to_array();
            value[c[0]] = v[0];
            value[c[1]] = v[1];
        }
        Coef::Four(p) => {
            let v = estrin(&p[j], x).to_array();
            value[c[0]] = v[0];
            value[c[1]] = v[1];
            value[c[2]] = v[2];
        }
    }
}

/// The interval of `chunk` that holds `h`, searched from interval `j` by at most two steps
/// either way; None if it is farther or outside the chunk (or `h` is NaN). The interval is
/// the one [`TurbulenceField::locate`] finds: nodes[m] <= h < nodes[m + 1].
#[inline(always)]
fn nearby(chunk: &Chunk, j: usize, h: f64) -> Option<usize> {
    let mut m = j;
    for _ in 0..3 {
        if h < chunk.nodes[m] {
            m = m.checked_sub(1)?;
        } else if h >= chunk.nodes[m + 1] {
            m += 1;
            if m >= CHUNK {
                return None;
            }
        } else {
            return Some(m);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    const FT: f64 = FOOT;

    /// A deterministic spread of points in [0, 1): the additive (golden-ratio) recurrence.
    fn spread(n: usize) -> impl Iterator<Item = f64> {
        (0..n).map(|i| (0.5 + i as f64 * 0.618_033_988_749_894_9).fract())
    }

    /// The golden cases' specs (the same parts as the Python that printed the values).
    fn dryden_handbook(range: (f64, f64)) -> TurbulenceSpec {
        TurbulenceSpec {
            direction: Some(250.0),
            ..TurbulenceSpec::handbook(TurbulenceForm::Dryden, 20_240_615, 50.0 * FT, FT, range)
        }
    }

    fn von_karman_fixed(range: (f64, f64)) -> TurbulenceSpec {
        TurbulenceSpec {
            sigma: Some([1.0, 0.8, 0.5]),
            scale_length: Some([30.0, 30.0, 12.0]),
            ..TurbulenceSpec::handbook(TurbulenceForm::VonKarman, u64::MAX - 4, 0.0, FT, range)
        }
    }

    fn von_karman_sigma_fixed(range: (f64, f64)) -> TurbulenceSpec {
        TurbulenceSpec {
            sigma: Some([0.6; 3]),
            ..TurbulenceSpec::handbook(TurbulenceForm::VonKarman, 14, 75.0 * FT, FT / 3.9, range)
        }
    }

    fn dryden_scale_fixed(range: (f64, f64)) -> TurbulenceSpec {
        TurbulenceSpec {
            scale_length: Some([50.0; 3]),
            direction: Some(30.0),
            ..TurbulenceSpec::handbook(TurbulenceForm::Dryden, 7, 25.0 * FT, FT, range)
        }
    }

    type Golden = &'static [(f64, [f64; 3])];

    // Printed by `parastab.reference.wind` (Python, numpy) with full precision: the parts
    // Dryden(50 ft/s, seed=20240615, direction=250), VonKarman(seed=2**64-5,
    // sigma=(1, .8, .5), scale_length=(30, 30, 12)), VonKarman("severe", seed=14,
    // sigma=0.6, foot=0.3048/3.9) and Dryden("light", seed=7, scale_length=50,
    // direction=30), velocity(0, (0, 0, -h)) in Earth axes.
    #[rustfmt::skip]
    const DRYDEN_HANDBOOK: Golden = &[
        (-2.0, [-0.7050025065659645, 5.410768569047514, 0.31588945540764285]),
        (0.5, [0.0403281665324224, 5.171003609862926, -1.9480975057745664]),
        (3.048, [-0.5240695207171752, 4.689725148124409, 0.8820868667756255]),
        (12.0, [-2.265112861324758, 3.7320884333682245, 1.7608510187315933]),
        (150.0, [-1.7271393909866761, 3.630100896208041, 0.7026387311418602]),
        (304.8, [-3.406959128984637, 1.9227342777867102, 0.6484405202759725]),
        (700.0, [0.6312501607193073, -1.4154661149733172, -0.546432253573075]),
        (1000.0, [-0.3498684601366062, -1.916764163324859, -0.8618775878543877]),
    ];
    #[rustfmt::skip]
    const VON_KARMAN_FIXED: Golden = &[
        (0.0, [-0.5267341268289072, -0.3759708894953117, -0.15662428608722173]),
        (7.3, [-1.0805721049840615, -0.37064066183296734, -0.36163850455330376]),
        (88.0, [1.0846750220946721, 0.07636588640229487, 0.24010268354182782]),
        (400.0, [1.2523077562168434, 0.1814671886351905, -0.432866895995757]),
        (1003.0, [-1.3450540449354182, -0.29404041851960727, 0.4476670723382974]),
    ];
    #[rustfmt::skip]
    const VON_KARMAN_SIGMA_FIXED: Golden = &[
        (0.1, [0.03158894590903977, 0.24633553008550924, 0.15154940885336532]),
        (0.5, [0.5133262467872516, 0.4532977735158797, 0.693199229522302]),
        (0.9, [0.5170019078490367, 0.6890602286776456, 0.5626189902256485]),
        (30.0, [0.1516131131070975, 0.13770176171071127, -0.2174989929828103]),
        (78.0, [-0.21636508867124393, -0.1184158505388382, -1.2080608208994297]),
        (80.0, [-0.20823573125887207, -0.16135206283072262, -1.3706300119425425]),
        (260.0, [0.03111232442105049, 0.7381831326876546, -0.03724754522257636]),
    ];
    #[rustfmt::skip]
    const DRYDEN_SCALE_FIXED: Golden = &[
        (1.0, [0.7312646847548967, 1.7525974152082977, 0.5099238500220872]),
        (3.0, [0.32774298762529847, 1.1546290566227935, 0.4586797075155146]),
        (3.1, [0.3176708527648141, 1.123451514552772, 0.43644794051753794]),
        (250.0, [1.2641160130081146, -0.4712193393607794, 1.1932135107283057]),
        (304.0, [0.9073342852899339, 0.45135439328527693, 0.7977600960053423]),
        (305.0, [0.8653265527379052, 0.507482573063307, 0.6898287219680737]),
        (900.0, [1.1689013668910662, -1.1797492462971502, -0.7143202291621474]),
    ];

    fn golden_cases() -> Vec<(&'static str, TurbulenceSpec, Golden)> {
        vec![
            (
                "dryden_handbook",
                dryden_handbook((-5.0, 1010.0)),
                DRYDEN_HANDBOOK,
            ),
            (
                "von_karman_fixed",
                von_karman_fixed((0.0, 1010.0)),
                VON_KARMAN_FIXED,
            ),
            (
                "von_karman_sigma_fixed",
                von_karman_sigma_fixed((0.0, 270.0)),
                VON_KARMAN_SIGMA_FIXED,
            ),
            (
                "dryden_scale_fixed",
                dryden_scale_fixed((0.0, 1000.0)),
                DRYDEN_SCALE_FIXED,
            ),
        ]
    }

    fn max_sigma(field: &TurbulenceField, h: f64) -> f64 {
        field.sigma(h).into_iter().fold(0.0, f64::max)
    }

    #[test]
    fn splitmix64_known_answers() {
        // Vigna's splitmix64.c from state 0 (as the Python reference's test).
        let mut rng = SplitMix64::new(0);
        let first = [
            0xE220_A839_7B1D_CDAF,
            0x6E78_9E6A_A1B9_65F4,
            0x06C4_5D18_8009_454F,
        ];
        for x in first {
            assert_eq!(rng.next_u64(), x);
        }
        let mut rng = SplitMix64::new(1_234_567);
        assert_eq!(rng.next_u64(), 6_457_827_717_110_365_317);
        let mut rng = SplitMix64::new(u64::MAX);
        assert!((0..100).all(|_| (0.0..1.0).contains(&rng.next_uniform())));
    }

    #[test]
    fn lines_and_unit_amplitudes() {
        let m = 128;
        let lines = Lines::new(99, m, BAND);
        let mut rng = SplitMix64::new(99);
        let u: Vec<f64> = (0..4 * m).map(|_| rng.next_uniform()).collect();
        let dlam = (BAND.1 / BAND.0).ln() / m as f64;
        for n in 0..m {
            let lo = (BAND.0.ln() + n as f64 * dlam).exp();
            let hi = (BAND.0.ln() + (n + 1) as f64 * dlam).exp();
            assert!(lines.omega[n] >= lo && lines.omega[n] < hi);
            // Bit for bit: the phases are 2π U in the documented order.
            for i in 0..3 {
                let phase = 2.0 * std::f64::consts::PI * u[(i + 1) * m + n];
                assert_eq!(lines.phase[i][n].to_bits(), phase.to_bits());
            }
        }
        // Σ â²/2 = 1 to the rounding of 128 terms (1e-14).
        for form in [TurbulenceForm::Dryden, TurbulenceForm::VonKarman] {
            for a in lines.unit_amplitudes(form) {
                let var: f64 = a.iter().map(|x| 0.5 * x * x).sum();
                assert!((var - 1.0).abs() < 1e-14, "{var}");
            }
        }
    }

    #[test]
    fn gauss_legendre_is_exact_for_degree_2n_minus_1() {
        // ∫_{-1}^{1} x^k = 2/(k+1) for even k, to the rounding of the rule (1e-14).
        for n in [8, 24] {
            let (x, w) = gauss_legendre(n);
            for k in 0..2 * n {
                let exact = if k % 2 == 0 {
                    2.0 / (k + 1) as f64
                } else {
                    0.0
                };
                let got: f64 = x.iter().zip(&w).map(|(&x, &w)| w * x.powi(k as i32)).sum();
                assert!((got - exact).abs() < 1e-14, "n = {n}, k = {k}: {got}");
            }
        }
        // s_u at 1000 ft, against the Python reference's 32-point rule: each sums 24 or 32
        // terms, so each is within ~10 ulps (2e-15) of the integral, and 5e-15 of each other.
        let top = s_uv_top();
        assert!((top - 1.371_088_799_113_986_6).abs() < 5e-15, "{top:?}");
    }

    #[test]
    fn septic_reproduces_a_septic() {
        // p(x) = 1 − 2x + 3x² − x³ + 0.5x⁴ + 0.25x⁵ − 0.75x⁶ + 0.125x⁷ from f, f', f'', f'''
        // at 0 and 1: the coefficients come back to rounding (1e-13 on sums of ~100 terms
        // of order 10).
        let c = [1.0, -2.0, 3.0, -1.0, 0.5, 0.25, -0.75, 0.125];
        let derivative = |order: usize, x: f64| -> f64 {
            (order..8)
                .map(|k| {
                    let falling: usize = (k + 1 - order..=k).product();
                    falling as f64 * c[k] * x.powi((k - order) as i32)
                })
                .sum()
        };
        let at = |x: f64| [0, 1, 2, 3].map(|o| derivative(o, x));
        let got = septic(at(0.0), at(1.0));
        for (g, e) in got.iter().zip(c) {
            assert!((g - e).abs() < 1e-13, "{got:?}");
        }
        for x in [0.0, 0.3, 1.0] {
            assert!((horner(&got, x) - derivative(0, x)).abs() < 1e-13);
            assert!((horner_slope(&got, x) - derivative(1, x)).abs() < 1e-13);
        }
    }

    /// The Rust direct sum against the Python reference: two independent implementations of
    /// §5.1.6. Both sum 128 terms of size ≤ 0.1σ with angles Ω̂s + φ up to ~1e3 rad, whose
    /// rounding is ~1e-13 rad each, and exp/log/pow/cos may differ by an ulp between libm
    /// and numpy: 1e-12 σ bounds the difference (relative to σ, since a value itself can be
    /// near zero).
    #[test]
    fn the_direct_sum_matches_the_python_reference() {
        for (name, spec, golden) in golden_cases() {
            let field = TurbulenceField::new(&spec).unwrap();
            for &(h, expected) in golden {
                let (w, _) = field.direct(h);
                let got = field.to_earth(w);
                let scale = max_sigma(&field, h);
                for i in 0..3 {
                    let err = (got[i] - expected[i]).abs() / scale;
                    assert!(err <= 1e-12, "{name} at h = {h}, component {i}: {err:e}");
                }
                // The table, to its own accuracy (5e-7 σ, below).
                let table = field.velocity(h);
                for i in 0..3 {
                    let err = (table[i] - expected[i]).abs() / scale;
                    assert!(
                        err <= 5e-7,
                        "{name} table at h = {h}, component {i}: {err:e}"
                    );
                }
            }
        }
    }

    /// Specs over a 1000 m release and more, for the table tests.
    fn table_cases() -> Vec<(&'static str, TurbulenceSpec)> {
        let mut cases: Vec<_> = golden_cases().into_iter().map(|(n, s, _)| (n, s)).collect();
        cases.push((
            "von_karman_handbook_dimensionless",
            TurbulenceSpec {
                direction: Some(100.0),
                ..TurbulenceSpec::handbook(
                    TurbulenceForm::VonKarman,
                    3,
                    15.24 / 8.0,
                    FT / 3.9,
                    (-1.0, 1500.0),
                )
            },
        ));
        cases.push((
            "dryden_stationary_unit",
            TurbulenceSpec {
                sigma: Some([1.0, 0.8, 0.5]),
                scale_length: Some([1.0; 3]),
                ..TurbulenceSpec::handbook(TurbulenceForm::Dryden, 2024, 0.0, FT, (-3.0, 40.0))
            },
        ));
        cases
    }

    /// The local scale length L_i(h) = 1/(ds/dh).
    fn scale_length(field: &TurbulenceField, i: usize, h: f64) -> f64 {
        let p = &field.profiles[i];
        1.0 / p.geometry(h, p.region(h)).s[0]
    }

    /// The table against the direct sum at 4000 spread altitudes per case. Values: the
    /// degree-7 Hermite bound Δs⁸ Σ|â|Ω̂⁸/(8!·4⁴) is ≤ 4.1e-7 σ with Ω̂_max Δs = 1.5
    /// (module documentation); 5e-7 σ is asserted. Slopes: to leading order the error of p′
    /// is Δs⁷ max|ξ⁽⁸⁾| max|ω′|/8! per unit s, with max|ω′| = 0.01488 for ω = x⁴(x − 1)⁴
    /// against max|ω| = 4⁻⁴: 3.81/Δs = 254 times the value's bound per scale length,
    /// ≤ 1.1e-4 σ/L; 2e-4 σ/L is asserted.
    #[test]
    fn the_table_matches_the_direct_sum() {
        for (name, spec) in table_cases() {
            let field = TurbulenceField::new(&spec).unwrap();
            let (lo, hi) = spec.range;
            let (mut worst, mut worst_slope) = (0.0f64, 0.0f64);
            for x in spread(4000) {
                let h = lo + x * (hi - lo);
                let (value, slope) = field.components(h);
                let (dv, ds) = field.direct(h);
                let sigma = field.sigma(h);
                for i in 0..3 {
                    if sigma[i] == 0.0 {
                        continue;
                    }
                    worst = worst.max((value[i] - dv[i]).abs() / sigma[i]);
                    let unit = sigma[i] / scale_length(&field, i, h);
                    worst_slope = worst_slope.max((slope[i] - ds[i]).abs() / unit);
                }
            }
            assert!(worst <= 5e-7, "{name}: {worst:e}");
            assert!(worst_slope <= 2e-4, "{name}: slope {worst_slope:e}");
            println!(
                "{name}: value {worst:.2e} σ, slope {worst_slope:.2e} σ/L, {} nodes",
                field.node_count()
            );
        }
    }

    /// At the handbook's kinks (10 ft, 1000 ft) the table keeps them: nodes sit there, the
    /// value is continuous and each side's slope is its own side's, as the direct sum's
    /// one-sided slopes (same tolerance as above).
    #[test]
    fn the_table_keeps_the_kinks() {
        let field = TurbulenceField::new(&dryden_handbook((0.0, 500.0))).unwrap();
        for edge in [10.0 * FT, 1000.0 * FT] {
            for grid in &field.grids {
                let lat = &grid.lattice;
                let on = |k: i64| (lat.altitude(k) - edge).abs() <= 1e-12 * edge;
                assert!(on(0) || on(lat.n_mid));
            }
            let eps = 1e-9 * edge;
            let (below, slope_below) = field.components(edge - eps);
            let (above, slope_above) = field.components(edge + eps);
            let (_, direct_below) = field.direct(edge - eps);
            let (_, direct_above) = field.direct(edge + eps);
            for i in 0..3 {
                let sigma = field.sigma(edge)[i];
                let unit = sigma / scale_length(&field, i, edge - eps);
                assert!((below[i] - above[i]).abs() <= 1e-6 * sigma);
                assert!((slope_below[i] - direct_below[i]).abs() <= 1e-4 * unit);
                assert!((slope_above[i] - direct_above[i]).abs() <= 1e-4 * unit);
            }
        }
        // The kinks are real: σ_u' jumps at both edges (σ_u is constant outside; s' = 1/L
        // is continuous), so W_u's slope jumps by σ0 Δr' ξ_u, and the table's jump is that
        // (2e-4 σ/L: the slope tolerance above, on each side).
        for (edge, outside) in [(10.0 * FT, Region::Below), (1000.0 * FT, Region::Above)] {
            let profile = &field.profiles[0];
            let inside = profile.geometry(edge, Region::Middle);
            let jump = field.sigma0[0] * (inside.r[1] - profile.geometry(edge, outside).r[1]);
            let xi = field.direct(edge).0[0] / (field.sigma0[0] * inside.r[0]);
            let eps = 1e-9 * edge;
            let sign = if outside == Region::Below { 1.0 } else { -1.0 };
            let table =
                sign * (field.components(edge + eps).1[0] - field.components(edge - eps).1[0]);
            let unit = field.sigma(edge)[0] / scale_length(&field, 0, edge);
            assert!(jump.abs() > 0.1 * unit, "{jump} against {unit}");
            assert!(
                (table - jump * xi).abs() <= 2e-4 * unit,
                "{table} against {}",
                jump * xi
            );
        }
    }

    /// The recurrence's drift: the node sums at the end of a long table (20 000 nodes)
    /// against a sincos per line there. Each rotation rounds by ~1 ulp, so after K nodes
    /// the sums are off by ~K·1e-16 (2e-12); 1e-11 bounds it, 1e5 below the table's error.
    #[test]
    fn the_recurrence_does_not_drift() {
        let lines = Lines::new(5, 128, BAND);
        let amp = lines.unit_amplitudes(TurbulenceForm::VonKarman);
        let ds = STEP_PHASE / BAND.1;
        let rotation = rotations(&lines.omega, ds);
        let (s0, count) = (-3.25, 20_000);
        let packed = Packed::new(&lines.omega, &amp[2], &lines.phase[2]);
        let sums = node_sums(&packed, &rotation, s0, count);
        for k in [0, 1, count / 2, count - 1] {
            let s = s0 + k as f64 * ds;
            let mut exact = [0.0; 4];
            for ((&w, &a), &phi) in lines.omega.iter().zip(&amp[2]).zip(&lines.phase[2]) {
                let (sin, cos) = libm::sincos(w * s + phi);
                exact[0] += a * cos;
                exact[1] -= a * w * sin;
                exact[2] -= a * w * w * cos;
                exact[3] += a * w * w * w * sin;
            }
            // ξ', ξ'' and ξ''' scale with Ω̂_max, its square and cube.
            let top = BAND.1;
            for (j, unit) in [1.0, top, top * top, top * top * top]
                .into_iter()
                .enumerate()
            {
                let err = (sums[k][j] - exact[j]).abs() / unit;
                assert!(err <= 1e-11, "node {k}, derivative {j}: {err:e}");
            }
        }
    }

    /// The handbook's u nodes lie on the lattice: s_u(h_k) (24-point rule from 10 ft) is
    /// k Δs to rounding (1e-13: the march's Newton residuals and τ's rounding, ~1e-16 per
    /// node over ~200 nodes), and the buckets locate every interval.
    #[test]
    fn the_uv_nodes_are_on_the_lattice() {
        let field = TurbulenceField::new(&dryden_handbook((0.0, 1000.0))).unwrap();
        let grid = &field.grids[0];
        assert_eq!(grid.components, vec![0, 1]);
        let profile = &field.profiles[0];
        let lat = &grid.lattice;
        for k in -40..lat.n_mid + 40 {
            let h = lat.altitude(k);
            let s = lat.s1 + k as f64 * lat.ds;
            assert!((profile.stretched(h) - s).abs() <= 1e-13, "node {k}");
            let next = lat.altitude(k + 1);
            for x in [0.0, 0.3, 0.999_999] {
                let at = h + x * (next - h);
                let (chunk, m) = field.locate(0, at, field.tau(at)).unwrap();
                assert_eq!(chunk.nodes[m].to_bits(), h.to_bits(), "node {k}");
            }
        }
    }

    /// The table is the same whatever range it is built for and in whatever order its
    /// chunks are reached: each chunk depends on the spec and its index only.
    #[test]
    fn the_table_does_not_depend_on_its_range() {
        let wide = TurbulenceField::new(&dryden_handbook((0.0, 1000.0))).unwrap();
        let narrow = TurbulenceField::new(&dryden_handbook((400.0, 401.0))).unwrap();
        let lazy = TurbulenceField::unbuilt(&dryden_handbook((0.0, 1.0))).unwrap();
        assert_eq!(lazy.node_count(), 0);
        for x in spread(300).collect::<Vec<_>>().into_iter().rev() {
            let h = -3.0 + 1010.0 * x;
            let (v, d) = wide.components(h);
            for other in [&narrow, &lazy] {
                let (w, e) = other.components(h);
                for i in 0..3 {
                    assert_eq!(v[i].to_bits(), w[i].to_bits(), "h = {h}");
                    assert_eq!(d[i].to_bits(), e[i].to_bits(), "h = {h}");
                }
            }
        }
        assert!(lazy.node_count() > 0 && lazy == wide);
    }

    #[test]
    fn scalars_see_the_same_field() {
        let field = TurbulenceField::new(&dryden_handbook((0.0, 1000.0))).unwrap();
        let hs = [2.0, 55.5, 304.8, 812.25];
        // Dual numbers carry dW/dh through the polynomial.
        for &h in &hs {
            let w = field.velocity_at(Dual64::new(h, 1.0));
            let (v, d) = field.velocity_and_slope(h);
            for i in 0..3 {
                assert_eq!(w[i].re.to_bits(), v[i].to_bits());
                assert_eq!(w[i].eps.to_bits(), d[i].to_bits());
            }
        }
        // Lanes: each lane is the f64 field, bit for bit.
        let lanes = field.velocity_at(WideF64x4(f64x4::from(hs)));
        for (l, &h) in hs.iter().enumerate() {
            let v = field.velocity(h);
            for i in 0..3 {
                assert_eq!(lanes[i].0.to_array()[l].to_bits(), v[i].to_bits());
            }
        }
    }

    /// Two altitudes at once are each altitude's value bit for bit: near each other (the
    /// same interval, the next, across chunks and the handbook's kinks), far apart, outside
    /// the window, and NaN, in f64 and in lanes.
    #[test]
    fn two_altitudes_at_once_are_each_ones_value() {
        let field = TurbulenceField::new(&dryden_handbook((0.0, 1000.0))).unwrap();
        let offsets = [0.0, 0.3, -0.3, 1.0, 2.5, -7.0, 40.0, -300.0, 1e9, f64::NAN];
        let bits = |v: [f64; 3]| v.map(f64::to_bits);
        for x in spread(400) {
            let h1 = 1000.0 * x;
            for &d in &offsets {
                let h3 = h1 + d;
                let (a, b) = field.velocity2(h1, h3);
                assert_eq!(bits(a), bits(field.velocity(h1)), "h1 = {h1}, h3 = {h3}");
                assert_eq!(bits(b), bits(field.velocity(h3)), "h1 = {h1}, h3 = {h3}");
                let (b, a) = field.velocity2(h3, h1);
                assert_eq!(bits(a), bits(field.velocity(h1)), "h1 = {h1}, h3 = {h3}");
                assert_eq!(bits(b), bits(field.velocity(h3)), "h1 = {h1}, h3 = {h3}");
            }
        }
        for h in [3.048, 304.8, 0.0] {
            let (a, b) = field.velocity2(h, h - 1e-12);
            assert_eq!(bits(a), bits(field.velocity(h)));
            assert_eq!(bits(b), bits(field.velocity(h - 1e-12)));
        }
        let (h1, h3) = ([2.0, 55.5, 304.8, 812.25], [2.9, 54.0, 305.1, 1e9]);
        let (a, b) = <WideF64x4 as TurbulenceScalar>::turbulence2(
            &field,
            WideF64x4(f64x4::from(h1)),
            WideF64x4(f64x4::from(h3)),
        );
        for l in 0..4 {
            let (v1, v3) = (field.velocity(h1[l]), field.velocity(h3[l]));
            for i in 0..3 {
                assert_eq!(a[i].0.to_array()[l].to_bits(), v1[i].to_bits());
                assert_eq!(b[i].0.to_array()[l].to_bits(), v3[i].to_bits());
            }
        }
    }

    #[test]
    fn a_seed_gives_the_same_field_and_another_a_different_one() {
        let a = TurbulenceField::new(&dryden_handbook((0.0, 1000.0))).unwrap();
        let b = TurbulenceField::new(&dryden_handbook((0.0, 1000.0))).unwrap();
        let c = TurbulenceField::new(&TurbulenceSpec {
            seed: 20_240_616,
            ..dryden_handbook((0.0, 1000.0))
        })
        .unwrap();
        let mut differ = 0.0f64;
        for x in spread(500) {
            let h = 1000.0 * x;
            let (va, vb, vc) = (a.velocity(h), b.velocity(h), c.velocity(h));
            for i in 0..3 {
                assert_eq!(va[i].to_bits(), vb[i].to_bits());
                differ = differ.max((va[i] - vc[i]).abs());
            }
        }
        // Independent fields differ by about σ (~1.5-2.6 m/s here), not by rounding.
        assert!(differ > 1.0);
    }

    /// Beyond a grid's window (2²¹ intervals, here a fixed scale length far below the
    /// altitudes) the direct sum is used: no silent clamp.
    #[test]
    fn outside_the_window_the_direct_sum_is_used() {
        let spec = TurbulenceSpec {
            sigma: Some([1.0; 3]),
            scale_length: Some([1e-3; 3]),
            ..dryden_handbook((0.0, 1.0))
        };
        let field = TurbulenceField::unbuilt(&spec).unwrap();
        for h in [-50.0, 50.0, 1e9] {
            let (v, d) = field.components(h);
            let (dv, dd) = field.direct(h);
            for i in 0..3 {
                assert_eq!(v[i].to_bits(), dv[i].to_bits());
                assert_eq!(d[i].to_bits(), dd[i].to_bits());
            }
        }
        assert_eq!(field.node_count(), 0);
        // Inside it, the table.
        let (v, _) = field.components(1e-3);
        assert_ne!(v[0].to_bits(), field.direct(1e-3).0[0].to_bits());
    }

    #[test]
    fn bad_specs_are_named() {
        let good = dryden_handbook((0.0, 100.0));
        let cases: Vec<(TurbulenceSpec, &str)> = vec![
            (
                TurbulenceSpec {
                    lines: 0,
                    ..good.clone()
                },
                "lines",
            ),
            (
                TurbulenceSpec {
                    band: (1.0, 1.0),
                    ..good.clone()
                },
                "band[1]",
            ),
            (
                TurbulenceSpec {
                    w20: -1.0,
                    ..good.clone()
                },
                "w20",
            ),
            (
                TurbulenceSpec {
                    foot: 0.0,
                    ..good.clone()
                },
                "foot",
            ),
            (
                TurbulenceSpec {
                    sigma: Some([1.0, f64::NAN, 1.0]),
                    ..good.clone()
                },
                "sigma[1]",
            ),
            (
                TurbulenceSpec {
                    scale_length: Some([1.0, 1.0, 0.0]),
                    ..good.clone()
                },
                "scale_length[2]",
            ),
            (
                TurbulenceSpec {
                    direction: Some(f64::INFINITY),
                    ..good.clone()
                },
                "direction",
            ),
            (
                TurbulenceSpec {
                    range: (5.0, 5.0),
                    ..good.clone()
                },
                "range[1]",
            ),
            (
                TurbulenceSpec {
                    range: (f64::NAN, 5.0),
                    ..good.clone()
                },
                "range[0]",
            ),
        ];
        for (spec, name) in cases {
            let message = TurbulenceField::new(&spec).unwrap_err().to_string();
            assert!(message.starts_with(&format!("{name} = ")), "{message}");
        }
        // A fixed scale length far below the range: too many nodes, said so.
        let tiny = TurbulenceSpec {
            sigma: Some([1.0; 3]),
            scale_length: Some([1e-3; 3]),
            ..good
        };
        let message = TurbulenceField::new(&tiny).unwrap_err().to_string();
        assert!(message.contains("nodes"), "{message}");
    }
}
