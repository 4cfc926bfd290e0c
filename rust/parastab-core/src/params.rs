//! System parameters (docs/theory.md §1.4; Eqs. 14, 18–25).
//!
//! Three ways in, one way out: the paper's convenient ratios ([`Ratios`], Eq. 22), physical
//! SI quantities ([`Physical`], Eq. 14 with C0 from the equilibrium), or the dimensionless
//! set itself. All become a validated [`Dimensionless`] set.

use std::f64::consts::PI;

use crate::aero::AeroModel;
use crate::error::{finite, non_negative, positive, range_error, unit_open, ParamError};
use crate::model::air::AirModel;

/// Which form of the parachute's dimensionless inertia i1 to use (docs/theory.md §3.6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum I1Convention {
    /// The printed Eq. 22: C_I1 CT0 Fr² r1g rD1 / r1 + 2 Bi rD1³/15. Reproduces Eq. 34.
    Paper,
    /// Eq. 14 with I1 = C_I1 m1 D1² (Eq. 20): the rD1 factor is squared.
    Consistent,
}

/// How the descent Froude number Fr = C0/√(gL) is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Froude {
    /// Fr itself.
    Value(f64),
    /// Fr/Fr_m, with Fr_m from Eq. 25.
    Ratio(f64),
}

/// The form of an equivalent time lag (Ericsson and Reding; model.md §8).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LagForm {
    /// τ a' = x − a: one state per lagged body and plane.
    FirstOrder,
    /// a(t) = x(t − τ): a pure delay.
    Delay,
}

/// How the nonlinear model carries each body's attitude (model.md §8).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AttitudeForm {
    /// Euler angles ψ, θ, φ (Eqs. 2, 3): singular at θ = ±90°, where runs stop at the guard.
    #[default]
    Euler,
    /// A unit quaternion per body: no singularity; the Euler angles are derived.
    Quaternion,
}

impl AttitudeForm {
    /// The form called `name`: "euler" or "quaternion".
    ///
    /// # Errors
    ///
    /// [`ParamError`] naming `attitude`, the value and the allowed values.
    pub fn parse(name: &str) -> Result<Self, ParamError> {
        match name {
            "euler" => Ok(Self::Euler),
            "quaternion" => Ok(Self::Quaternion),
            other => Err(ParamError::Inconsistent(format!(
                "attitude = {other:?} is out of range; it must be \"euler\" or \"quaternion\""
            ))),
        }
    }
}

/// The equivalent time lags of the parachute (τ1) and the payload (τ3) on their crossflow
/// (model.md §8), dimensionless in t* = C0 t / L. Zero is no lag, the quasi-steady model.
///
/// Only the linear analysis uses it so far (first order and delay); the nonlinear model is
/// quasi-steady and ignores it, and the Python entry points refuse a lagged system there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lag {
    /// τ1, the parachute's lag, ≥ 0.
    pub tau1: f64,
    /// τ3, the payload's lag, ≥ 0.
    pub tau3: f64,
    /// The form, for both bodies.
    pub form: LagForm,
}

impl Lag {
    /// No lag: the quasi-steady model of the paper.
    pub const NONE: Self = Self {
        tau1: 0.0,
        tau3: 0.0,
        form: LagForm::FirstOrder,
    };

    /// A validated lag: each τ finite and ≥ 0.
    ///
    /// # Errors
    ///
    /// [`ParamError`] naming `tau1` or `tau3`.
    pub fn new(tau1: f64, tau3: f64, form: LagForm) -> Result<Self, ParamError> {
        let lag = Self { tau1, tau3, form };
        lag.validate()?;
        Ok(lag)
    }

    /// Check that each τ is finite and ≥ 0.
    ///
    /// # Errors
    ///
    /// [`ParamError`] naming `tau1` or `tau3`.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (name, tau) in [("tau1", self.tau1), ("tau3", self.tau3)] {
            if !tau.is_finite() {
                return Err(ParamError::NotFinite {
                    name: name.to_owned(),
                    value: tau,
                });
            }
            if tau < 0.0 {
                return Err(range_error(name, tau, ">= 0 (a time lag in t*)"));
            }
        }
        Ok(())
    }

    /// Whether there is no lag at all (both τ are 0): the quasi-steady model, exactly.
    pub fn is_none(&self) -> bool {
        self.tau1 == 0.0 && self.tau3 == 0.0
    }

    /// The number of lagged bodies n (τ > 0), so the linear polynomial has degree 7 + n.
    pub fn count(&self) -> usize {
        usize::from(self.tau1 > 0.0) + usize::from(self.tau3 > 0.0)
    }
}

/// The paper's convenient parameters (Eqs. 18–22), with C_T1 and C_T3 at α = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ratios {
    /// Parachute tangent-force coefficient at α = 0.
    pub ct1: f64,
    /// Payload tangent-force coefficient at α = 0.
    pub ct3: f64,
    /// Area ratio A3/A1.
    pub r_a: f64,
    /// Apparent-mass coefficient Bm = 6 ma/(π ρ D1³) (Eq. 19).
    pub bm: f64,
    /// Apparent-inertia coefficient Bi = 60 Ia/(π ρ D1⁵) (Eq. 19).
    pub bi: f64,
    /// Parachute mass fraction m1/(m1+m3).
    pub r1g: f64,
    /// D1/L1.
    pub rd1: f64,
    /// L2/L1.
    pub r21: f64,
    /// Parachute inertia coefficient, I1 = C_I1 m1 D1² (Eq. 20).
    pub ci1: f64,
    /// L4/L3T; negative puts the payload's centre of pressure behind its CG.
    pub r4t: f64,
    /// L3/L3T.
    pub r3t: f64,
    /// D3/L3T.
    pub rd3: f64,
    /// Payload inertia coefficient, I3 = C_I3 m3 L3T² (Eq. 20).
    pub ci3: f64,
    /// The Froude number, directly or as Fr/Fr_m.
    pub froude: Froude,
    /// The form of i1.
    pub i1_convention: I1Convention,
}

/// Physical inputs in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Physical {
    /// Parachute mass m1, kg.
    pub m1: f64,
    /// Payload mass m3, kg.
    pub m3: f64,
    /// Parachute transverse moment of inertia about its CG, kg m².
    pub i1: f64,
    /// Payload transverse moment of inertia about its CG, kg m².
    pub i3: f64,
    /// Parachute apparent mass, kg.
    pub ma: f64,
    /// Parachute apparent moment of inertia, kg m².
    pub ia: f64,
    /// Parachute reference diameter, m.
    pub d1: f64,
    /// Payload reference diameter, m.
    pub d3: f64,
    /// Parachute CG to riser attachment, m.
    pub l1: f64,
    /// Riser length, m.
    pub l2: f64,
    /// Payload riser attachment to payload CG, m.
    pub l3: f64,
    /// Payload CG to its centre of pressure, positive ahead of the CG, m.
    pub l4: f64,
    /// Air density, kg/m³.
    pub rho: f64,
    /// Gravitational acceleration, m/s².
    pub g: f64,
    /// Parachute tangent-force coefficient at α = 0.
    pub ct1: f64,
    /// Payload tangent-force coefficient at α = 0.
    pub ct3: f64,
}

/// The dimensionless parameters of the equations of motion (Eq. 14).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dimensionless {
    /// 2(m1+ma)/(ρ A1 L1).
    pub k1: f64,
    /// 2(I1+Ia)/(ρ A1 L1³).
    pub i1: f64,
    /// 2 m3/(ρ A3 L3).
    pub k3: f64,
    /// 2 I3/(ρ A3 L3³).
    pub i3: f64,
    /// L1/L.
    pub r1: f64,
    /// L2/L.
    pub r2: f64,
    /// L3/L.
    pub r3: f64,
    /// L4/L.
    pub r4: f64,
    /// A3/A1.
    pub r_a: f64,
    /// m1/(m1+m3).
    pub r1g: f64,
    /// m3/(m1+m3) = 1 − r1g.
    pub r3g: f64,
    /// (m1+m3) g/(½ ρ C0² A1) = C_T1 + rA C_T3 in steady descent.
    pub ct0: f64,
}

/// Tolerance on identities that users compute by hand (r1 + r2 + r3 = 1, CT0 = ...).
const IDENTITY_TOLERANCE: f64 = 1e-9;

impl Ratios {
    /// Validate the ratios and compute the dimensionless set (Eq. 22, corrected Eq. 28).
    pub fn dimensionless(&self) -> Result<Dimensionless, ParamError> {
        let ct1 = finite("CT1", self.ct1)?;
        let ct3 = finite("CT3", self.ct3)?;
        let r_a = positive("rA", self.r_a)?;
        let bm = non_negative("Bm", self.bm)?;
        let bi = non_negative("Bi", self.bi)?;
        let r1g = unit_open("r1g", self.r1g)?;
        let rd1 = positive("rD1", self.rd1)?;
        let r21 = positive("r21", self.r21)?;
        let ci1 = positive("CI1", self.ci1)?;
        let r4t = finite("r4T", self.r4t)?;
        let r3t = positive("r3T", self.r3t)?;
        let rd3 = positive("rD3", self.rd3)?;
        let ci3 = positive("CI3", self.ci3)?;
        let ct0 = steady_tangent_force(ct1, ct3, r_a)?;

        let r1 = 1.0 / (rd1 * r3t * r_a.sqrt() / rd3 + r21 + 1.0);
        let r2 = r21 * r1;
        let r3 = 1.0 - r1 - r2;
        let r4 = r4t * r3 / r3t;
        let r3g = 1.0 - r1g;
        let fr = match self.froude {
            Froude::Value(fr) => positive("Fr", fr)?,
            Froude::Ratio(ratio) => {
                positive("Fr_ratio", ratio)? * froude_min(r_a, r3, r3g, ct0).sqrt()
            }
        };
        let fr2 = fr * fr;
        let rd1_i1 = match self.i1_convention {
            I1Convention::Paper => rd1,
            I1Convention::Consistent => rd1 * rd1,
        };
        let d = Dimensionless {
            k1: ct0 * fr2 * r1g / r1 + 4.0 * bm * rd1 / 3.0,
            i1: ci1 * ct0 * fr2 * r1g * rd1_i1 / r1 + 2.0 * bi * rd1.powi(3) / 15.0,
            k3: ct0 * fr2 * r3g / (r3 * r_a),
            i3: ci3 * ct0 * fr2 * r3g / (r3t * r3t * r3 * r_a),
            r1,
            r2,
            r3,
            r4,
            r_a,
            r1g,
            r3g,
            ct0,
        };
        d.validate()?;
        Ok(d)
    }
}

impl Physical {
    /// Validate the physical inputs; return the dimensionless set (Eq. 14) and the steady
    /// descent speed C0 in m/s, from (m1+m3) g = ½ ρ C0² (A1 C_T1 + A3 C_T3).
    pub fn dimensionless(&self) -> Result<(Dimensionless, f64), ParamError> {
        let m1 = positive("m1", self.m1)?;
        let m3 = positive("m3", self.m3)?;
        let i1 = positive("I1", self.i1)?;
        let i3 = positive("I3", self.i3)?;
        let ma = non_negative("ma", self.ma)?;
        let ia = non_negative("Ia", self.ia)?;
        let d1 = positive("D1", self.d1)?;
        let d3 = positive("D3", self.d3)?;
        let l1 = positive("L1", self.l1)?;
        let l2 = positive("L2", self.l2)?;
        let l3 = positive("L3", self.l3)?;
        let l4 = finite("L4", self.l4)?;
        let rho = positive("rho", self.rho)?;
        let g = positive("g", self.g)?;
        let ct1 = finite("CT1", self.ct1)?;
        let ct3 = finite("CT3", self.ct3)?;

        let a1 = PI * d1 * d1 / 4.0;
        let a3 = PI * d3 * d3 / 4.0;
        steady_tangent_force(ct1, ct3, a3 / a1)?;
        let length = l1 + l2 + l3;
        let c0 = ((m1 + m3) * g / (0.5 * rho * (a1 * ct1 + a3 * ct3))).sqrt();
        let d = Dimensionless {
            k1: 2.0 * (m1 + ma) / (rho * a1 * l1),
            i1: 2.0 * (i1 + ia) / (rho * a1 * l1.powi(3)),
            k3: 2.0 * m3 / (rho * a3 * l3),
            i3: 2.0 * i3 / (rho * a3 * l3.powi(3)),
            r1: l1 / length,
            r2: l2 / length,
            r3: l3 / length,
            r4: l4 / length,
            r_a: a3 / a1,
            r1g: m1 / (m1 + m3),
            r3g: m3 / (m1 + m3),
            ct0: (m1 + m3) * g / (0.5 * rho * c0 * c0 * a1),
        };
        d.validate()?;
        Ok((d, c0))
    }
}

/// The disturbed state at which [`System::new`] checks that the right-hand side is
/// finite: every body pitched 10° (velocity still vertical), lateral velocities 0.02,
/// every angular rate 0.05 and every heading and roll angle 0.1 rad (so that no term
/// vanishes by symmetry), in the units of the dimensionless equations.
pub fn disturbed_state() -> crate::model::State<f64> {
    let mut y = crate::model::pitched_state(10f64.to_radians());
    for k in [1, 4] {
        y[k] = 0.02;
    }
    for k in 6..12 {
        y[k] = 0.05;
    }
    for k in crate::model::EULER {
        y[k] = 0.1;
        y[k + 2] = 0.1;
    }
    y
}

/// A derived size: finite, a normal positive number, with a finite reciprocal.
fn derived_size(name: &str, inputs: &str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value >= f64::MIN_POSITIVE && (1.0 / value).is_finite() {
        Ok(())
    } else {
        Err(derived_error(
            name,
            inputs,
            value,
            "a finite, normal number > 0",
        ))
    }
}

/// The largest parachute m1 r1²/I1 = k1 r1/i1 accepted; see `Dimensionless::validate`.
pub const MAX_PARACHUTE_INERTIA_RATIO: f64 = 1e7;

/// A derived value that must be finite.
fn derived_finite(name: &str, inputs: &str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(derived_error(name, inputs, value, "finite"))
    }
}

/// The error for a derived value out of its range: names it and the inputs that drive it.
pub(crate) fn derived_error(name: &str, inputs: &str, value: f64, range: &str) -> ParamError {
    ParamError::Inconsistent(format!(
        "the derived value {name} = {value:?} is out of range; it must be {range} \
         (it is computed from {inputs}: bring those into a less extreme range)"
    ))
}

/// CT0 = C_T1 + rA C_T3, which must be positive for a steady descent to exist.
fn steady_tangent_force(ct1: f64, ct3: f64, r_a: f64) -> Result<f64, ParamError> {
    let ct0 = ct1 + r_a * ct3;
    if ct0 > 0.0 {
        Ok(ct0)
    } else {
        Err(ParamError::Inconsistent(format!(
            "CT1 + rA*CT3 = {ct1} + {r_a}*{ct3} = {ct0} is out of range; it must be > 0 \
             for a steady vertical descent to exist"
        )))
    }
}

/// Fr_m² = 1000 rA r3 / (r3g CT0) (Eq. 25).
fn froude_min(r_a: f64, r3: f64, r3g: f64, ct0: f64) -> f64 {
    1000.0 * r_a * r3 / (r3g * ct0)
}

impl Dimensionless {
    /// Check every member: positive sizes, 0 < r1g < 1, r3g = 1 − r1g, r1 + r2 + r3 = 1.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("k1", self.k1)?;
        positive("i1", self.i1)?;
        positive("k3", self.k3)?;
        positive("i3", self.i3)?;
        positive("r1", self.r1)?;
        positive("r2", self.r2)?;
        positive("r3", self.r3)?;
        finite("r4", self.r4)?;
        positive("rA", self.r_a)?;
        unit_open("r1g", self.r1g)?;
        unit_open("r3g", self.r3g)?;
        positive("CT0", self.ct0)?;
        let mass = self.r1g + self.r3g;
        if (mass - 1.0).abs() > IDENTITY_TOLERANCE {
            return Err(range_error("r1g + r3g", mass, "1 (within 1e-9)"));
        }
        let sum = self.r1 + self.r2 + self.r3;
        if (sum - 1.0).abs() > IDENTITY_TOLERANCE {
            return Err(range_error("r1 + r2 + r3", sum, "1 (within 1e-9)"));
        }
        self.validate_derived()
    }

    /// Check the quantities the equations of motion and the linear analysis derive from the
    /// set: each must be finite, and each mass or inertia term a normal positive number
    /// with a finite reciprocal, so that individually valid but extreme inputs (k1 = 1e-308,
    /// rA = 1e308) cannot make the right-hand side NaN or Fr infinite. The error names the
    /// derived value and the inputs it comes from.
    fn validate_derived(&self) -> Result<(), ParamError> {
        let d = self;
        let sizes = [
            ("k1*r1 (parachute mass term)", "k1, r1", d.k1 * d.r1),
            (
                "i1*r1^2 (parachute inertia term)",
                "i1, r1",
                d.i1 * d.r1 * d.r1,
            ),
            (
                "k3*r3*rA (payload mass term)",
                "k3, r3, rA",
                d.k3 * d.r3 * d.r_a,
            ),
            ("k3*r3 (payload mass term)", "k3, r3", d.k3 * d.r3),
            (
                "i3*r3^3*rA (payload inertia term)",
                "i3, r3, rA",
                d.i3 * d.r3.powi(3) * d.r_a,
            ),
            (
                "i3*r3^3 (payload inertia term)",
                "i3, r3",
                d.i3 * d.r3.powi(3),
            ),
            ("r2 (riser length)", "r2", d.r2),
            ("r1g*CT0 (parachute weight)", "r1g, CT0", d.r1g * d.ct0),
            ("r3g*CT0 (payload weight)", "r1g, CT0", d.r3g * d.ct0),
            (
                "k1*r1 + k3*r3*rA (axial mass term)",
                "k1, r1, k3, r3, rA",
                d.k1 * d.r1 + d.k3 * d.r3 * d.r_a,
            ),
        ];
        for (name, inputs, value) in sizes {
            derived_size(name, inputs, value)?;
        }
        // The right-hand side eliminates the riser force through the parachute's rotation,
        // dividing by its inertia, so its rounding grows as m1 r1²/I1 = k1 r1/i1: about
        // 2e-17 of the rates per unit against an exact solve of the 13 equations (i1 = 1e-30
        // gave q1' = -1.4e14 for -22.6). Up to 1e7 they stay within about 2e-10.
        let ratio = d.k1 * d.r1 / d.i1;
        if ratio > MAX_PARACHUTE_INERTIA_RATIO {
            return Err(derived_error(
                "k1*r1/i1 (the parachute's m1*r1^2/I1)",
                "k1, r1, i1",
                ratio,
                "at most 1e7, for a right-hand side accurate to about 2e-10",
            ));
        }
        derived_size("Fr", "k3, r3, rA, r1g, CT0", self.froude())?;
        derived_size("Fr_m", "rA, r3, r1g, CT0", self.froude_min())?;
        derived_finite("r4*rA", "r4, rA", d.r4 * d.r_a)?;
        derived_finite("r4^2", "r4", d.r4 * d.r4)?;
        Ok(())
    }

    /// The descent Froude number: Fr² = k3 r3 rA/(r3g CT0), Eq. 22 solved for Fr.
    pub fn froude(&self) -> f64 {
        (self.k3 * self.r3 * self.r_a / (self.r3g * self.ct0)).sqrt()
    }

    /// The minimum Froude number Fr_m of Eq. 25.
    pub fn froude_min(&self) -> f64 {
        froude_min(self.r_a, self.r3, self.r3g, self.ct0).sqrt()
    }
}

/// A complete system: the dimensionless set and both bodies' aerodynamics.
#[derive(Debug, Clone, PartialEq)]
pub struct System {
    /// The dimensionless parameters.
    pub params: Dimensionless,
    /// The parachute's coefficients, C_N1 and C_T1.
    pub parachute: AeroModel,
    /// The payload's coefficients, C_N3 and C_T3.
    pub payload: AeroModel,
    /// The air it descends through; still air unless [`System::with_air`] sets another.
    pub air: AirModel,
    /// The bodies' equivalent time lags; none unless [`System::with_lag`] sets them.
    pub lag: Lag,
    /// How the nonlinear runs carry the attitudes: Euler angles unless
    /// [`System::with_attitude`] sets another form.
    pub attitude: AttitudeForm,
}

impl System {
    /// A validated system. The reference state is an equilibrium only when
    /// CT0 = C_T1(0) + rA C_T3(0), so that identity is checked.
    pub fn new(
        params: Dimensionless,
        parachute: AeroModel,
        payload: AeroModel,
    ) -> Result<Self, ParamError> {
        params.validate()?;
        let ct0 = parachute.ct0() + params.r_a * payload.ct0();
        if (params.ct0 - ct0).abs() > IDENTITY_TOLERANCE * ct0.abs().max(1.0) {
            return Err(ParamError::Inconsistent(format!(
                "CT0 = {} is out of range; steady vertical descent needs CT0 = CT1(0) + rA*CT3(0) \
                 = {ct0} (within 1e-9)",
                params.ct0
            )));
        }
        let system = Self {
            params,
            parachute,
            payload,
            air: AirModel::Still,
            lag: Lag::NONE,
            attitude: AttitudeForm::Euler,
        };
        system.validate_derived()?;
        Ok(system)
    }

    /// Check what the system derives beyond its dimensionless set: the reference riser force
    /// f0, the G coefficients of the linear analysis, and the right-hand side and riser
    /// force at the reference state and at a disturbed one ([`disturbed_state`]); each must
    /// be finite. That rejects inputs such as r4 = 1e114, whose payload moment overflows as
    /// soon as the payload rotates.
    fn validate_derived(&self) -> Result<(), ParamError> {
        derived_finite(
            "f0 = CT1(0) - r1g*CT0",
            "CT1, r1g, CT0",
            self.reference_riser_force(),
        )?;
        let g = crate::linear::g_coefficients(self);
        for (k, &x) in g.iter().enumerate() {
            derived_finite(
                &format!("G{}", k + 1),
                "the dimensionless set and the C_N slopes at 0 (CNa1, CNa3)",
                x,
            )?;
        }
        let model = crate::model::Model::new(self);
        for (state, y) in [
            ("reference state", crate::model::reference_state()),
            ("disturbed state", disturbed_state()),
        ] {
            let d = model.rhs(&y);
            let bad =
                d.dy.iter()
                    .chain([&d.riser_force])
                    .copied()
                    .find(|x| !x.is_finite());
            if let Some(x) = bad {
                return Err(derived_error(
                    &format!("right-hand side at the {state}"),
                    "the dimensionless set and the aerodynamic models",
                    x,
                    "finite",
                ));
            }
        }
        Ok(())
    }

    /// A system whose steady vertical descent need not be an equilibrium (CT0 free), for
    /// studies away from it such as free fall. The parameters are still validated.
    pub fn without_equilibrium(
        params: Dimensionless,
        parachute: AeroModel,
        payload: AeroModel,
    ) -> Result<Self, ParamError> {
        params.validate()?;
        let system = Self {
            params,
            parachute,
            payload,
            air: AirModel::Still,
            lag: Lag::NONE,
            attitude: AttitudeForm::Euler,
        };
        system.validate_derived()?;
        Ok(system)
    }

    /// The same system in `air`.
    pub fn with_air(self, air: AirModel) -> Self {
        Self { air, ..self }
    }

    /// The same system with the lags `lag`.
    ///
    /// # Errors
    ///
    /// [`ParamError`] naming `tau1` or `tau3` if one is negative or not finite.
    pub fn with_lag(self, lag: Lag) -> Result<Self, ParamError> {
        lag.validate()?;
        Ok(Self { lag, ..self })
    }

    /// The same system with its nonlinear runs carrying the attitudes as `attitude`.
    pub fn with_attitude(self, attitude: AttitudeForm) -> Self {
        Self { attitude, ..self }
    }

    /// The riser force f0 = C_T1 − r1g CT0 in the reference state.
    pub fn reference_riser_force(&self) -> f64 {
        self.parachute.ct0() - self.params.r1g * self.params.ct0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Ratios {
        crate::samples::paper_ratios()
    }

    #[test]
    fn sample_geometry_and_froude() {
        let d = sample().dimensionless().unwrap();
        // r1 = 1/(0.5·0.5/0.33 + 6) by Eq. 22.
        let r1 = 1.0 / (0.25 / 0.33 + 6.0);
        assert!((d.r1 - r1).abs() < 1e-15);
        assert!((d.r1 + d.r2 + d.r3 - 1.0).abs() < 1e-15);
        assert!((d.froude() - 19.7).abs() < 1e-12);
        // docs/theory.md §2.6: Fr/Fr_m ≈ 2.22 for the sample.
        assert!((d.froude() / d.froude_min() - 2.22).abs() < 0.005);
        let ratio = Ratios {
            froude: Froude::Ratio(d.froude() / d.froude_min()),
            ..sample()
        };
        let e = ratio.dimensionless().unwrap();
        assert!((e.k1 / d.k1 - 1.0).abs() < 1e-14);
    }

    #[test]
    fn physical_matches_consistent_ratios() {
        let r = Ratios {
            i1_convention: I1Convention::Consistent,
            ..sample()
        };
        let d = r.dimensionless().unwrap();
        // Build the same system in SI: L1 = 1 m, rho = 1.2, g = 9.81, m3 from Fr.
        let (l1, rho, g) = (1.0, 1.2, 9.81);
        let d1 = r.rd1 * l1;
        let l2 = r.r21 * l1;
        let a1 = PI * d1 * d1 / 4.0;
        let d3 = d1 * r.r_a.sqrt();
        let l3t = d3 / r.rd3;
        let l3 = r.r3t * l3t;
        let length = l1 + l2 + l3;
        let Froude::Value(fr) = r.froude else {
            unreachable!()
        };
        let c0 = fr * (g * length).sqrt();
        let total = 0.5 * rho * c0 * c0 * a1 * d.ct0 / g;
        let (m1, m3) = (r.r1g * total, (1.0 - r.r1g) * total);
        let p = Physical {
            m1,
            m3,
            i1: r.ci1 * m1 * d1 * d1,
            i3: r.ci3 * m3 * l3t * l3t,
            ma: r.bm * PI * rho * d1.powi(3) / 6.0,
            ia: r.bi * PI * rho * d1.powi(5) / 60.0,
            d1,
            d3,
            l1,
            l2,
            l3,
            l4: r.r4t * l3t,
            rho,
            g,
            ct1: r.ct1,
            ct3: r.ct3,
        };
        let (q, c0q) = p.dimensionless().unwrap();
        assert!((c0q / c0 - 1.0).abs() < 1e-13);
        for (a, b) in [
            (q.k1, d.k1),
            (q.i1, d.i1),
            (q.k3, d.k3),
            (q.i3, d.i3),
            (q.r1, d.r1),
            (q.r2, d.r2),
            (q.r3, d.r3),
            (q.r4, d.r4),
            (q.r_a, d.r_a),
            (q.r1g, d.r1g),
            (q.ct0, d.ct0),
        ] {
            assert!((a / b - 1.0).abs() < 1e-12, "{a} vs {b}");
        }
    }

    #[test]
    fn bad_inputs_name_the_parameter() {
        let cases: [(Ratios, &str); 5] = [
            (
                Ratios {
                    r1g: 1.0,
                    ..sample()
                },
                "r1g = 1.0 is out of range; it must be in (0, 1)",
            ),
            (
                Ratios {
                    rd1: -0.5,
                    ..sample()
                },
                "rD1 = -0.5 is out of range; it must be > 0",
            ),
            (
                Ratios {
                    ct1: f64::NAN,
                    ..sample()
                },
                "CT1 = NaN is not finite",
            ),
            (
                Ratios {
                    froude: Froude::Value(0.0),
                    ..sample()
                },
                "Fr = 0.0 is out of range",
            ),
            (
                Ratios {
                    ct1: -2.0,
                    ..sample()
                },
                "CT1 + rA*CT3",
            ),
        ];
        for (r, want) in cases {
            let e = r.dimensionless().unwrap_err().to_string();
            assert!(e.contains(want), "{e:?} lacks {want:?}");
        }
        let stable = Ratios {
            r4t: -0.4,
            ..sample()
        }
        .dimensionless()
        .unwrap();
        assert!(stable.r4 < 0.0, "a statically stable payload is valid");
    }

    #[test]
    fn system_checks_the_equilibrium_identity() {
        let d = sample().dimensionless().unwrap();
        let chute = AeroModel::linear(0.1, 1.0).unwrap();
        let payload = AeroModel::linear(1.0, 0.5).unwrap();
        let s = System::new(d, chute.clone(), payload.clone()).unwrap();
        assert!((s.reference_riser_force() - 0.925).abs() < 1e-15);
        let bad = Dimensionless { ct0: 2.0, ..d };
        let e = System::new(bad, chute, payload).unwrap_err().to_string();
        assert!(e.contains("CT0 = 2"), "{e}");
    }
}
