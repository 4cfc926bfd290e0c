//! The air the bodies move through (docs/theory.md §5.1): its velocity W(t, r) in Earth
//! axes (NED, z down), dimensionless: speeds over C0, lengths over L, times over t* = L/C0.
//! Each body's aerodynamic load uses its velocity relative to the air at its own centre of
//! pressure, V − Bᵀ W(t, r_cp); the density is constant.
//!
//! The air of a system is an [`AirModel`]: still, a uniform wind (the same everywhere and
//! always), or a [`WindField`], a sum of parts ([`WindSpec`] names them) that vary with
//! altitude or time: power-law and logarithmic profiles, a sounding (PCHIP in altitude) and
//! cosine gusts (§5.1.3–§5.1.5), and continuous turbulence (§5.1.6, a
//! [`TurbulenceField`] shared by every clone of the system). A field is evaluated in the model's scalar (f64, dual
//! numbers, SIMD lanes), so its derivatives enter the exact Jacobian.

use std::collections::HashMap;
use std::sync::Arc;

use nalgebra::{convert, RealField, Vector3};
use simba::simd::{SimdBool, WideF64x4};

use super::turbulence::{TurbulenceField, TurbulenceForm, TurbulenceSpec, BAND, MAX_LINES};

use super::constants::constants;
use super::ModelScalar;
use crate::error::{finite, non_negative, positive, range_error, ParamError};

constants! {
    /// A uniform wind's velocity in Earth axes over C0, zero for still air (and for a
    /// field, whose parts are evaluated from the [`AirModel`] itself).
    pub(crate) struct WindConstants { x, y, z }
}

impl WindConstants<f64> {
    pub(crate) fn new(air: &AirModel) -> Self {
        let [x, y, z] = match air {
            AirModel::Field(_) => [0.0; 3],
            other => other.wind(),
        };
        Self { x, y, z }
    }
}

impl<T: Copy> WindConstants<T> {
    /// The uniform wind these constants describe.
    pub(crate) fn uniform(&self) -> UniformWind<T> {
        UniformWind(Vector3::new(self.x, self.y, self.z))
    }
}

/// A field of air velocity, in the scalar of evaluation.
pub trait Air<T: Copy> {
    /// Whether the air is still everywhere: the model then leaves the relative-velocity
    /// terms out, at no cost.
    const STILL: bool;

    /// Whether the velocity depends on the position: the model then evaluates it at each
    /// body's own centre of pressure, and computes those positions only then.
    fn varies_in_space(&self) -> bool;

    /// The air's velocity in Earth axes at time `t` and position `r` (in L, z down).
    fn velocity(&self, t: T, r: &Vector3<T>) -> Vector3<T>;

    /// The velocities at two positions (the two bodies'), which a field may evaluate
    /// together.
    #[inline]
    fn velocities(&self, t: T, a: &Vector3<T>, b: &Vector3<T>) -> (Vector3<T>, Vector3<T>) {
        (self.velocity(t, a), self.velocity(t, b))
    }
}

/// Air at rest: Wolf's model.
pub struct StillAir;

impl<T: ModelScalar> Air<T> for StillAir
where
    T::Element: RealField + Copy,
{
    const STILL: bool = true;

    #[inline(always)]
    fn varies_in_space(&self) -> bool {
        false
    }

    #[inline(always)]
    fn velocity(&self, _t: T, _r: &Vector3<T>) -> Vector3<T> {
        Vector3::zeros()
    }
}

/// The same wind everywhere and always.
pub struct UniformWind<T>(pub Vector3<T>);

impl<T: ModelScalar> Air<T> for UniformWind<T>
where
    T::Element: RealField + Copy,
{
    const STILL: bool = false;

    #[inline(always)]
    fn varies_in_space(&self) -> bool {
        false
    }

    #[inline(always)]
    fn velocity(&self, _t: T, _r: &Vector3<T>) -> Vector3<T> {
        self.0
    }
}

/// A [`WindField`] as the air of one evaluation.
pub struct FieldAir<'a>(pub &'a WindField);

impl<T: ModelScalar> Air<T> for FieldAir<'_>
where
    T::Element: RealField + Copy,
{
    const STILL: bool = false;

    #[inline(always)]
    fn varies_in_space(&self) -> bool {
        self.0.varies_in_space()
    }

    #[inline]
    fn velocity(&self, t: T, r: &Vector3<T>) -> Vector3<T> {
        self.0.velocity(t, r)
    }

    #[inline]
    fn velocities(&self, t: T, a: &Vector3<T>, b: &Vector3<T>) -> (Vector3<T>, Vector3<T>) {
        self.0.velocities(t, a, b)
    }
}

/// The air of a system.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum AirModel {
    /// At rest.
    #[default]
    Still,
    /// A steady wind, the same everywhere: its velocity in Earth axes over C0 (z down).
    Uniform([f64; 3]),
    /// A wind that varies with altitude or time (a sum of parts).
    Field(WindField),
}

impl AirModel {
    /// A uniform wind of velocity `w` (Earth axes, over C0).
    ///
    /// # Errors
    ///
    /// [`ParamError`] naming the component that is not finite.
    pub fn uniform(w: [f64; 3]) -> Result<Self, ParamError> {
        for (name, v) in ["wind[0]", "wind[1]", "wind[2]"].into_iter().zip(w) {
            finite(name, v)?;
        }
        // Exactly zero: still air, and the model leaves the wind terms out.
        Ok(if w.iter().all(|&x| x == 0.0) {
            Self::Still
        } else {
            Self::Uniform(w)
        })
    }

    /// The sum of `parts` (docs/theory.md §5.1.2), in the core's units: still air for no
    /// part (or uniform parts that add up to exactly zero), a uniform wind when every part
    /// is uniform, a [`WindField`] otherwise. The uniform parts are added into one
    /// velocity, in order.
    ///
    /// # Errors
    ///
    /// [`ParamError`] naming the part and the parameter (`wind[i].name`) that is not
    /// finite or out of its range (§5.1.8).
    pub fn from_parts(parts: &[WindSpec]) -> Result<Self, ParamError> {
        let mut uniform = [0.0; 3];
        let mut rest = Vec::new();
        for (i, spec) in parts.iter().enumerate() {
            match spec.prepare(i)? {
                Prepared::Uniform(w) => {
                    for k in 0..3 {
                        uniform[k] += w[k];
                    }
                }
                Prepared::Part(part) => rest.push(part),
            }
        }
        if rest.is_empty() {
            return Self::uniform(uniform);
        }
        let varies_in_space = rest.iter().any(WindPart::varies_in_space);
        Ok(Self::Field(WindField {
            uniform,
            parts: rest,
            varies_in_space,
        }))
    }

    /// The wind velocity, zero for still air; for a field, the sum of its uniform parts.
    pub fn wind(&self) -> [f64; 3] {
        match self {
            Self::Still => [0.0; 3],
            Self::Uniform(w) => *w,
            Self::Field(f) => f.uniform,
        }
    }

    /// Whether the velocity depends on the position, so that the motion depends on it
    /// too: all [`super::N_STATES`] states feed back, not only the first
    /// [`super::N_DYNAMIC`].
    pub fn varies_in_space(&self) -> bool {
        matches!(self, Self::Field(f) if f.varies_in_space())
    }

    /// Whether the air has turbulence, whose table its runs build as they go.
    pub fn has_turbulence(&self) -> bool {
        matches!(self, Self::Field(f) if f.parts.iter().any(|p| matches!(p, WindPart::Turbulence(_))))
    }

    /// The same air with tables of its own: each turbulence field replaced by an unbuilt
    /// one of the same spec (the same values: a table's values do not depend on which of
    /// its chunks are built), the one in `made` for a field met before, so airs that
    /// shared a field still share one. A batch's runs take these, a chunk of runs at a
    /// time, so that their tables are freed with the chunk.
    ///
    /// # Errors
    ///
    /// None in practice: the specs were valid when the fields were made.
    pub fn with_own_tables(
        &self,
        made: &mut HashMap<*const TurbulenceField, Arc<TurbulenceField>>,
    ) -> Result<Self, ParamError> {
        let Self::Field(field) = self else {
            return Ok(self.clone());
        };
        let mut field = field.clone();
        for part in &mut field.parts {
            if let WindPart::Turbulence(f) = part {
                let own = match made.get(&Arc::as_ptr(f)) {
                    Some(own) => Arc::clone(own),
                    None => {
                        let own = Arc::new(TurbulenceField::unbuilt(f.spec())?);
                        made.insert(Arc::as_ptr(f), Arc::clone(&own));
                        own
                    }
                };
                *f = own;
            }
        }
        Ok(Self::Field(field))
    }

    /// The velocity at time `t` and position `r`, in f64.
    #[inline]
    pub fn velocity(&self, t: f64, r: &Vector3<f64>) -> Vector3<f64> {
        match self {
            Self::Still => Vector3::zeros(),
            Self::Uniform(w) => Vector3::from(*w),
            Self::Field(f) => f.velocity(t, r),
        }
    }

    /// The velocities at time `t` and two positions (the two bodies'), in f64: a field
    /// evaluates them together ([`WindField::velocities`]), the same values as one by one.
    #[inline]
    pub fn velocities(
        &self,
        t: f64,
        a: &Vector3<f64>,
        b: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        match self {
            Self::Still => (Vector3::zeros(), Vector3::zeros()),
            Self::Uniform(w) => (Vector3::from(*w), Vector3::from(*w)),
            Self::Field(f) => f.velocities(t, a, b),
        }
    }
}

/// What starts a cosine gust (docs/theory.md §5.1.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GustTrigger {
    /// τ = t − onset: the gust is uniform in space.
    Time,
    /// τ = onset − h, the distance descended below the onset altitude: a layer frozen in
    /// time.
    Altitude,
}

/// One part of a wind, with the parameters of `parastab.wind`'s part of the same name, in
/// the core's units (speeds over C0, lengths over L, times in t*). Directions are
/// meteorological, in degrees (where the wind blows from, clockwise from north); vertical
/// speeds are positive upward (docs/theory.md §5.1.1).
#[derive(Debug, Clone, PartialEq)]
pub enum WindSpec {
    /// W = −speed (cos d, sin d, 0) − vertical e_z.
    Uniform {
        /// ≥ 0.
        speed: f64,
        /// Degrees.
        direction: f64,
        /// Positive upward.
        vertical: f64,
    },
    /// u(h) = speed_ref (h/h_ref)^exponent for h > 0, zero at and below the ground.
    PowerLaw {
        /// ≥ 0.
        speed_ref: f64,
        /// > 0.
        h_ref: f64,
        /// In [0, 1].
        exponent: f64,
        /// Degrees.
        direction: f64,
    },
    /// u(h) = w20 ln(h/z0)/ln(h20/z0) for h > z0, zero below (MIL-HDBK-1797).
    Logarithmic {
        /// ≥ 0: the speed at the reference height.
        w20: f64,
        /// z0, in (0, reference_height).
        roughness: f64,
        /// Degrees.
        direction: f64,
        /// h20, > 0.
        reference_height: f64,
    },
    /// A table of altitude (strictly increasing), speed (≥ 0) and direction, at least two
    /// rows; PCHIP on the north and east components, held outside the table.
    Sounding {
        /// h_k.
        altitude: Vec<f64>,
        /// s_k.
        speed: Vec<f64>,
        /// d_k, degrees.
        direction: Vec<f64>,
    },
    /// σ(τ)(magnitude d̂ − vertical e_z), JSBSim's 1−cosine shape.
    CosineGust {
        /// ≥ 0.
        magnitude: f64,
        /// Degrees.
        direction: f64,
        /// When (or at which altitude) it starts.
        onset: f64,
        /// ≥ 0.
        rise: f64,
        /// ≥ 0.
        hold: f64,
        /// ≥ 0.
        fall: f64,
        /// Positive upward, at the peak.
        vertical: f64,
        /// Time or altitude.
        trigger: GustTrigger,
    },
    /// Continuous turbulence, frozen in space, a function of altitude only (§5.1.6): the
    /// parameters of `parastab.wind.Dryden` / `VonKarman`.
    Turbulence {
        /// Dryden or von Kármán.
        form: TurbulenceForm,
        /// The SplitMix64 seed.
        seed: u64,
        /// M, in [1, 65536].
        lines: usize,
        /// MIL-HDBK-1797's W20, ≥ 0 (σ_w = 0.1 W20).
        w20: f64,
        /// One foot in L, > 0.
        foot: f64,
        /// Fixed σ of u, v, w (≥ 0) in place of the handbook's.
        sigma: Option<[f64; 3]>,
        /// Fixed scale lengths of u, v, w (> 0) in place of the handbook's.
        scale_length: Option<[f64; 3]>,
        /// Where the mean wind blows from (degrees): the u axis; north when `None`.
        direction: Option<f64>,
    },
}

enum Prepared {
    Uniform([f64; 3]),
    Part(WindPart),
}

/// −(cos d, sin d): the horizontal unit vector a wind from `direction` (degrees) blows along.
fn along(direction: f64) -> [f64; 2] {
    let d = direction.to_radians();
    [-d.cos(), -d.sin()]
}

impl WindSpec {
    fn prepare(&self, i: usize) -> Result<Prepared, ParamError> {
        let name = |field: &str| format!("wind[{i}].{field}");
        let finite = |field: &str, v: f64| finite(&name(field), v);
        let non_negative = |field: &str, v: f64| non_negative(&name(field), v);
        Ok(match *self {
            Self::Uniform {
                speed,
                direction,
                vertical,
            } => {
                let speed = non_negative("speed", speed)?;
                let [n, e] = along(finite("direction", direction)?);
                let vertical = finite("vertical", vertical)?;
                Prepared::Uniform([speed * n, speed * e, 0.0 - vertical])
            }
            Self::PowerLaw {
                speed_ref,
                h_ref,
                exponent,
                direction,
            } => {
                let exponent = finite("exponent", exponent)?;
                if !(0.0..=1.0).contains(&exponent) {
                    return Err(range_error(&name("exponent"), exponent, "in [0, 1]"));
                }
                Prepared::Part(WindPart::PowerLaw {
                    speed_ref: non_negative("speed_ref", speed_ref)?,
                    h_ref: positive(&name("h_ref"), h_ref)?,
                    exponent,
                    along: along(finite("direction", direction)?),
                })
            }
            Self::Logarithmic {
                w20,
                roughness,
                direction,
                reference_height,
            } => {
                let roughness = positive(&name("roughness"), roughness)?;
                let height = positive(&name("reference_height"), reference_height)?;
                if roughness >= height {
                    return Err(range_error(
                        &name("roughness"),
                        roughness,
                        &format!("> 0 and < reference_height = {height:?}"),
                    ));
                }
                Prepared::Part(WindPart::Logarithmic {
                    w20: non_negative("w20", w20)?,
                    roughness,
                    log_height: (height / roughness).ln(),
                    along: along(finite("direction", direction)?),
                })
            }
            Self::Sounding {
                ref altitude,
                ref speed,
                ref direction,
            } => Prepared::Part(WindPart::Sounding(Sounding::new(
                i, altitude, speed, direction,
            )?)),
            Self::CosineGust {
                magnitude,
                direction,
                onset,
                rise,
                hold,
                fall,
                vertical,
                trigger,
            } => {
                let magnitude = non_negative("magnitude", magnitude)?;
                let [n, e] = along(finite("direction", direction)?);
                let vertical = finite("vertical", vertical)?;
                Prepared::Part(WindPart::CosineGust(CosineGust {
                    peak: [magnitude * n, magnitude * e, 0.0 - vertical],
                    onset: finite("onset", onset)?,
                    rise: non_negative("rise", rise)?,
                    hold: non_negative("hold", hold)?,
                    fall: non_negative("fall", fall)?,
                    trigger,
                }))
            }
            Self::Turbulence {
                form,
                seed,
                lines,
                w20,
                foot,
                sigma,
                scale_length,
                direction,
            } => {
                if !(1..=MAX_LINES).contains(&lines) {
                    return Err(range_error(
                        &name("lines"),
                        lines as f64,
                        &format!("an integer in [1, {MAX_LINES}]"),
                    ));
                }
                let w20 = non_negative("w20", w20)?;
                let foot = positive(&name("foot"), foot)?;
                if let Some(s) = sigma {
                    for (k, v) in s.into_iter().enumerate() {
                        non_negative(&format!("sigma[{k}]"), v)?;
                    }
                }
                if let Some(l) = scale_length {
                    for (k, v) in l.into_iter().enumerate() {
                        positive(&name(&format!("scale_length[{k}]")), v)?;
                    }
                }
                if let Some(d) = direction {
                    finite("direction", d)?;
                }
                let spec = TurbulenceSpec {
                    form,
                    seed,
                    lines,
                    band: BAND,
                    w20,
                    foot,
                    sigma,
                    scale_length,
                    direction,
                    // Unused: a run's table is built as the bodies reach it.
                    range: (0.0, 1.0),
                };
                // Named above, but for a table that would be too large.
                let field = TurbulenceField::shared(&spec).map_err(|e| match e {
                    ParamError::Inconsistent(m) => {
                        ParamError::Inconsistent(format!("wind[{i}]: {m}"))
                    }
                    other => other,
                })?;
                Prepared::Part(WindPart::Turbulence(field))
            }
        })
    }
}

/// A wind that varies with altitude or time: the sum of a uniform velocity and parts,
/// prepared from [`WindSpec`]s by [`AirModel::from_parts`].
#[derive(Debug, Clone, PartialEq)]
pub struct WindField {
    /// The uniform parts, added.
    uniform: [f64; 3],
    /// The others, in order.
    parts: Vec<WindPart>,
    /// Whether any part depends on the position.
    varies_in_space: bool,
}

/// One prepared part of a [`WindField`].
#[derive(Debug, Clone, PartialEq)]
enum WindPart {
    PowerLaw {
        speed_ref: f64,
        h_ref: f64,
        exponent: f64,
        along: [f64; 2],
    },
    Logarithmic {
        w20: f64,
        roughness: f64,
        /// ln(h20/z0).
        log_height: f64,
        along: [f64; 2],
    },
    Sounding(Sounding),
    CosineGust(CosineGust),
    /// Shared: cloning a system (a Monte Carlo lane's) shares its table.
    Turbulence(Arc<TurbulenceField>),
}

/// A profile's argument h/scale where h is above `floor` (1 elsewhere, so its power or
/// logarithm stays finite), and that mask: the one place both profiles and both forms
/// (one altitude, two at once) take it from.
#[inline(always)]
fn above<T>(h: T, floor: T, scale: f64) -> (T, T::SimdBool)
where
    T: ModelScalar,
    T::Element: RealField + Copy,
{
    let mask = h.simd_gt(floor);
    ((h / convert::<f64, T>(scale)).select(mask, T::one()), mask)
}

impl WindPart {
    /// The part's velocity at time `t` and two altitudes: the profiles' powers and
    /// logarithms two at once ([`ModelScalar::powf2`]), the same values as one by one.
    /// Out of line, so that [`WindField::velocities`] stays small enough to inline into the
    /// lanes' per-lane calls (a seed per run: 2.4 M instructions less per run).
    #[inline(never)]
    fn velocities<T>(&self, t: T, h1: T, h3: T) -> (Vector3<T>, Vector3<T>)
    where
        T: ModelScalar,
        T::Element: RealField + Copy,
    {
        let zero = T::zero();
        let horizontal = |u: T, [n, e]: [f64; 2]| {
            Vector3::new(u * convert::<f64, T>(n), u * convert::<f64, T>(e), zero)
        };
        match self {
            Self::PowerLaw {
                speed_ref,
                h_ref,
                exponent,
                along,
            } => {
                let ((x1, a1), (x3, a3)) = (above(h1, zero, *h_ref), above(h3, zero, *h_ref));
                let (p1, p3) = T::powf2(x1, x3, *exponent);
                let s: T = convert(*speed_ref);
                (
                    horizontal((s * p1).select(a1, zero), *along),
                    horizontal((s * p3).select(a3, zero), *along),
                )
            }
            Self::Logarithmic {
                w20,
                roughness,
                log_height,
                along,
            } => {
                let z0: T = convert(*roughness);
                let ((x1, a1), (x3, a3)) = (above(h1, z0, *roughness), above(h3, z0, *roughness));
                let (l1, l3) = T::ln2(x1, x3);
                let (w, d): (T, T) = (convert(*w20), convert(*log_height));
                (
                    horizontal((w * l1 / d).select(a1, zero), *along),
                    horizontal((w * l3 / d).select(a3, zero), *along),
                )
            }
            Self::Turbulence(f) => {
                let (a, b) = T::turbulence2(f, h1, h3);
                (Vector3::from(a), Vector3::from(b))
            }
            _ => (self.velocity(t, h1), self.velocity(t, h3)),
        }
    }

    fn varies_in_space(&self) -> bool {
        match self {
            Self::CosineGust(g) => g.trigger == GustTrigger::Altitude,
            _ => true,
        }
    }

    /// The part's velocity at time `t` and altitude `h`.
    #[inline]
    fn velocity<T>(&self, t: T, h: T) -> Vector3<T>
    where
        T: ModelScalar,
        T::Element: RealField + Copy,
    {
        let zero = T::zero();
        let horizontal = |u: T, [n, e]: [f64; 2]| {
            Vector3::new(u * convert::<f64, T>(n), u * convert::<f64, T>(e), zero)
        };
        match self {
            Self::PowerLaw {
                speed_ref,
                h_ref,
                exponent,
                along,
            } => {
                let (ratio, a) = above(h, zero, *h_ref);
                let u = (convert::<f64, T>(*speed_ref) * ratio.powf(*exponent)).select(a, zero);
                horizontal(u, *along)
            }
            Self::Logarithmic {
                w20,
                roughness,
                log_height,
                along,
            } => {
                let (ratio, a) = above(h, convert(*roughness), *roughness);
                let u =
                    (convert::<f64, T>(*w20) * ratio.ln() / convert(*log_height)).select(a, zero);
                horizontal(u, *along)
            }
            Self::Sounding(s) => s.velocity(h),
            Self::CosineGust(g) => {
                let tau = match g.trigger {
                    GustTrigger::Time => t - convert(g.onset),
                    GustTrigger::Altitude => convert::<f64, T>(g.onset) - h,
                };
                let shape = g.shape(tau);
                let [n, e, z] = g.peak;
                Vector3::new(shape * convert(n), shape * convert(e), shape * convert(z))
            }
            Self::Turbulence(f) => Vector3::from(f.velocity_at(h)),
        }
    }
}

impl WindField {
    /// Whether the velocity depends on the position (any profile, sounding or
    /// altitude-triggered gust); time-triggered gusts and uniform parts do not.
    pub fn varies_in_space(&self) -> bool {
        self.varies_in_space
    }

    /// The velocity at time `t` and position `r` (Earth axes, in L; the altitude is −z):
    /// the uniform parts, then each other part in order.
    #[inline]
    pub fn velocity<T>(&self, t: T, r: &Vector3<T>) -> Vector3<T>
    where
        T: ModelScalar,
        T::Element: RealField + Copy,
    {
        let h = -r.z;
        let [x, y, z] = self.uniform;
        let mut w = Vector3::new(convert(x), convert(y), convert(z));
        for part in &self.parts {
            // Turbulence here, the others out of line: the lanes of a seed per run
            // evaluate each field in f64 through this, once per body and lane.
            w += match part {
                WindPart::Turbulence(f) => Vector3::from(f.velocity_at(h)),
                other => other.velocity(t, h),
            };
        }
        w
    }

    /// Whether the field's only parts besides the uniform ones are turbulence, which lanes
    /// evaluate lane by lane in f64: its lanes are then its f64 values, bit for bit.
    pub(crate) fn lane_by_lane(&self) -> bool {
        self.parts
            .iter()
            .all(|p| matches!(p, WindPart::Turbulence(_)))
    }

    /// [`WindField::velocity`] in lanes with the turbulence evaluated only in the lanes
    /// `wanted` (zero in the others): the wanted lanes' values are `velocity`'s, bit for
    /// bit (the turbulence goes lane by lane in f64 either way). Lanes that each have their
    /// own field (a seed per run) then cost one turbulence evaluation per lane, not four.
    #[inline]
    pub(crate) fn velocity_lanes(
        &self,
        t: WideF64x4,
        r: &Vector3<WideF64x4>,
        wanted: [bool; 4],
    ) -> Vector3<WideF64x4> {
        let h = -r.z;
        let [x, y, z] = self.uniform;
        let mut w = Vector3::new(convert(x), convert(y), convert(z));
        for part in &self.parts {
            w += match part {
                WindPart::Turbulence(f) => {
                    let hs = h.0.to_array();
                    let lanes: [[f64; 3]; 4] = std::array::from_fn(|l| {
                        if wanted[l] {
                            f.velocity_at(hs[l])
                        } else {
                            [0.0; 3]
                        }
                    });
                    Vector3::from_fn(|i, _| WideF64x4(wide::f64x4::from(lanes.map(|v| v[i]))))
                }
                other => other.velocity(t, h),
            };
        }
        w
    }

    /// [`WindField::velocity`] at two positions at once (the two bodies'), the same values.
    #[inline]
    pub fn velocities<T>(&self, t: T, a: &Vector3<T>, b: &Vector3<T>) -> (Vector3<T>, Vector3<T>)
    where
        T: ModelScalar,
        T::Element: RealField + Copy,
    {
        let [x, y, z] = self.uniform;
        let uniform = Vector3::new(convert(x), convert(y), convert(z));
        let (mut wa, mut wb) = (uniform, uniform);
        for part in &self.parts {
            // Turbulence here, the others out of line, as in `velocity`.
            let (pa, pb) = match part {
                WindPart::Turbulence(f) => {
                    let (pa, pb) = T::turbulence2(f, -a.z, -b.z);
                    (Vector3::from(pa), Vector3::from(pb))
                }
                other => other.velocities(t, -a.z, -b.z),
            };
            wa += pa;
            wb += pb;
        }
        (wa, wb)
    }
}

/// A cosine gust, prepared: its peak velocity and its shape's times (or distances).
#[derive(Debug, Clone, PartialEq)]
struct CosineGust {
    /// magnitude d̂ − vertical e_z.
    peak: [f64; 3],
    onset: f64,
    rise: f64,
    hold: f64,
    fall: f64,
    trigger: GustTrigger,
}

impl CosineGust {
    /// σ(τ) of docs/theory.md §5.1.5, its cases tested in order (as lane selects: each
    /// later case is overridden by the earlier ones). A ramp's cosine is computed only when
    /// some lane is on it: before the onset and after the end the shape is an exact zero at
    /// the cost of two comparisons.
    #[inline]
    fn shape<T>(&self, tau: T) -> T
    where
        T: ModelScalar,
        T::Element: RealField + Copy,
    {
        let (zero, one, half) = (T::zero(), T::one(), convert::<f64, T>(0.5));
        let pi = std::f64::consts::PI;
        let top = self.rise + self.hold;
        let end = top + self.fall;
        // "Otherwise" of the cases: past the hold and at or past the end.
        let before = tau.simd_le(zero);
        let after = tau.simd_ge(convert(end)) & tau.simd_gt(convert(top));
        if (before | after).all() {
            return zero;
        }
        let on_up = tau.simd_lt(convert(self.rise));
        let on_down = tau.simd_gt(convert(top));
        let ramp = |on: T::SimdBool, shift: f64, length: f64, sign: f64| {
            if (on & !before & !after).any() {
                // A zero rise (fall) is a step: its ramp is never selected.
                let length = if length > 0.0 { length } else { 1.0 };
                let (_, c) = ModelScalar::sin_cos((tau - convert(shift)) * convert(pi / length));
                half * (one + convert::<f64, T>(sign) * c)
            } else {
                one
            }
        };
        let up = ramp(on_up, 0.0, self.rise, -1.0);
        let down = ramp(on_down, top, self.fall, 1.0);
        zero.select(
            before,
            up.select(
                on_up,
                one.select(tau.simd_le(convert(top)), down.select(!after, zero)),
            ),
        )
    }
}

/// A sounding, prepared: its altitudes and, per interval, the Hermite data of the north and
/// east components (docs/theory.md §5.1.4).
#[derive(Debug, Clone, PartialEq)]
struct Sounding {
    altitude: Vec<f64>,
    /// Per interval k: [h_k, Δ_k, N_k, N_k+1, Δ_k N'_k, Δ_k N'_k+1, E_k, E_k+1, Δ_k E'_k,
    /// Δ_k E'_k+1].
    segments: Vec<[f64; SEGMENT]>,
}

/// The numbers one interval of a sounding needs.
const SEGMENT: usize = 10;

/// numpy's sign, as an integer: −1, 0 (for ±0) or 1.
fn sign(x: f64) -> i8 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

/// PCHIP's node slopes (Fritsch–Carlson with Moler's ends, as scipy's
/// `PchipInterpolator`; docs/theory.md §5.1.4) for values `y` at nodes spaced `dx`.
pub fn pchip_slopes(dx: &[f64], y: &[f64]) -> Vec<f64> {
    let n = y.len();
    let m: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / dx[k]).collect();
    if n == 2 {
        return vec![m[0], m[0]];
    }
    let edge = |h0: f64, h1: f64, m0: f64, m1: f64| {
        let d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1);
        if sign(d) != sign(m0) {
            0.0
        } else if sign(m0) != sign(m1) && d.abs() > 3.0 * m0.abs() {
            3.0 * m0
        } else {
            d
        }
    };
    let mut slopes = vec![0.0; n];
    for k in 1..n - 1 {
        let (a, b) = (m[k - 1], m[k]);
        // scipy's test: signs that differ, or an exact zero.
        let flat = sign(a) != sign(b) || sign(a) == 0 || sign(b) == 0;
        if !flat {
            let w1 = 2.0 * dx[k] + dx[k - 1];
            let w2 = dx[k] + 2.0 * dx[k - 1];
            slopes[k] = 1.0 / ((w1 / a + w2 / b) / (w1 + w2));
        }
    }
    slopes[0] = edge(dx[0], dx[1], m[0], m[1]);
    slopes[n - 1] = edge(dx[n - 2], dx[n - 3], m[n - 2], m[n - 3]);
    slopes
}

impl Sounding {
    fn new(
        i: usize,
        altitude: &[f64],
        speed: &[f64],
        direction: &[f64],
    ) -> Result<Self, ParamError> {
        let name = |field: &str, k: usize| format!("wind[{i}].{field}[{k}]");
        if altitude.len() != speed.len() || altitude.len() != direction.len() {
            return Err(ParamError::Inconsistent(format!(
                "wind[{i}]: altitude, speed and direction have lengths {}, {} and {}; they \
                 must be equal",
                altitude.len(),
                speed.len(),
                direction.len()
            )));
        }
        if altitude.len() < 2 {
            return Err(ParamError::Inconsistent(format!(
                "wind[{i}]: the sounding has {} rows; it must have at least 2",
                altitude.len()
            )));
        }
        let n = altitude.len();
        let (mut north, mut east) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for k in 0..n {
            finite(&name("altitude", k), altitude[k])?;
            if k > 0 && altitude[k] <= altitude[k - 1] {
                return Err(range_error(
                    &name("altitude", k),
                    altitude[k],
                    &format!(
                        "strictly increasing (> altitude[{}] = {:?})",
                        k - 1,
                        altitude[k - 1]
                    ),
                ));
            }
            let s = non_negative(&name("speed", k), speed[k])?;
            let [a, b] = along(finite(&name("direction", k), direction[k])?);
            north.push(s * a);
            east.push(s * b);
        }
        let dx: Vec<f64> = (0..n - 1).map(|k| altitude[k + 1] - altitude[k]).collect();
        let (dn, de) = (pchip_slopes(&dx, &north), pchip_slopes(&dx, &east));
        let segments = (0..n - 1)
            .map(|k| {
                let d = dx[k];
                [
                    altitude[k],
                    d,
                    north[k],
                    north[k + 1],
                    d * dn[k],
                    d * dn[k + 1],
                    east[k],
                    east[k + 1],
                    d * de[k],
                    d * de[k + 1],
                ]
            })
            .collect();
        Ok(Self {
            altitude: altitude.to_vec(),
            segments,
        })
    }

    /// The interval's data for an altitude within the table: the last interval that
    /// starts at or below it.
    fn segment(&self, h: f64) -> [f64; SEGMENT] {
        let k = self.altitude.partition_point(|&a| a <= h);
        self.segments[k.saturating_sub(1).min(self.segments.len() - 1)]
    }

    #[inline]
    fn velocity<T>(&self, h: T) -> Vector3<T>
    where
        T: ModelScalar,
        T::Element: RealField + Copy,
    {
        let (lo, hi): (T, T) = (
            convert(self.altitude[0]),
            convert(self.altitude[self.altitude.len() - 1]),
        );
        // Clamped: the end rows hold outside the table (with zero derivative).
        let hc = lo.select(h.simd_lt(lo), hi.select(h.simd_gt(hi), h));
        let [hk, dk, n0, n1, dn0, dn1, e0, e1, de0, de1] = hc.gather(|x| self.segment(x));
        let s = (hc - hk) / dk;
        let (one, two, three) = (T::one(), convert::<f64, T>(2.0), convert::<f64, T>(3.0));
        let (s2, s3) = (s * s, s * s * s);
        let h00 = two * s3 - three * s2 + one;
        let h10 = s3 - two * s2 + s;
        let h01 = -two * s3 + three * s2;
        let h11 = s3 - s2;
        Vector3::new(
            h00 * n0 + h10 * dn0 + h01 * n1 + h11 * dn1,
            h00 * e0 + h10 * de0 + h01 * e1 + h11 * de1,
            T::zero(),
        )
    }
}

#[cfg(test)]
// The values compared exactly are exact by construction: table rows, the gust's plateaus,
// the slopes' formulas evaluated in the same order.
#[allow(clippy::float_cmp)]
mod tests {
    use super::*;
    use num_dual::Dual64;

    fn sounding() -> WindSpec {
        WindSpec::Sounding {
            altitude: vec![0.0, 1.0, 3.0, 4.0, 7.0],
            speed: vec![0.0, 0.2, 0.2, 0.5, 0.1],
            direction: vec![270.0, 250.0, 200.0, 190.0, 180.0],
        }
    }

    fn field(specs: &[WindSpec]) -> WindField {
        match AirModel::from_parts(specs).unwrap() {
            AirModel::Field(f) => f,
            other => panic!("{other:?}"),
        }
    }

    fn turbulence(seed: u64) -> WindSpec {
        WindSpec::Turbulence {
            form: TurbulenceForm::Dryden,
            seed,
            lines: 128,
            w20: 0.1,
            foot: 0.3048 / 3.9,
            sigma: None,
            scale_length: None,
            direction: Some(180.0),
        }
    }

    /// Tables of their own give the same field bit for bit, and airs that shared a field
    /// share their own one: one table per field, as before.
    #[test]
    fn own_tables_give_the_same_field() {
        let a = AirModel::from_parts(&[turbulence(1), sounding()]).unwrap();
        let b = AirModel::from_parts(&[turbulence(2)]).unwrap();
        assert!(a.has_turbulence() && b.has_turbulence());
        assert!(!AirModel::from_parts(&[sounding()])
            .unwrap()
            .has_turbulence());
        let mut made = HashMap::new();
        let own = [&a, &b, &a].map(|air| air.with_own_tables(&mut made).unwrap());
        assert_eq!(made.len(), 2);
        let table = |air: &AirModel| match air {
            AirModel::Field(f) => match &f.parts[0] {
                WindPart::Turbulence(t) => Arc::clone(t),
                other => panic!("{other:?}"),
            },
            other => panic!("{other:?}"),
        };
        assert!(Arc::ptr_eq(&table(&own[0]), &table(&own[2])));
        assert!(!Arc::ptr_eq(&table(&own[0]), &table(&a)));
        for (air, mine) in [(&a, &own[0]), (&b, &own[1])] {
            for k in 0..400 {
                let r = Vector3::new(0.0, 0.0, -(0.37 * k as f64 - 10.0));
                let (w, v) = (air.velocity(0.0, &r), mine.velocity(0.0, &r));
                assert_eq!(w.map(f64::to_bits), v.map(f64::to_bits), "{r:?}");
            }
        }
    }

    #[test]
    fn uniform_parts_add_into_a_uniform_wind() {
        let u = |speed, direction| WindSpec::Uniform {
            speed,
            direction,
            vertical: 0.0,
        };
        let air = AirModel::from_parts(&[u(1.0, 0.0), u(2.0, 0.0)]).unwrap();
        assert_eq!(air, AirModel::Uniform([-3.0, -0.0, 0.0]));
        assert_eq!(AirModel::from_parts(&[]).unwrap(), AirModel::Still);
        assert!(!air.varies_in_space());
    }

    #[test]
    fn the_sounding_passes_its_rows_and_holds_outside() {
        let f = field(&[sounding()]);
        let at = |h: f64| f.velocity(0.0, &Vector3::new(0.0, 0.0, -h));
        // A row: exact, since the Hermite basis is (1, 0, 0, 0) there.
        let w = at(3.0);
        let d = 200f64.to_radians();
        assert_eq!(w.x, -0.2 * d.cos());
        assert_eq!(at(-5.0), at(0.0));
        assert_eq!(at(70.0), at(7.0));
        assert!(f.varies_in_space());
    }

    #[test]
    fn pchip_slopes_follow_fritsch_carlson() {
        // Monotone data: interior slopes are weighted harmonic means; a local extremum
        // gets a zero slope; the ends follow the three-point rule with its limits.
        let dx = [1.0, 2.0, 1.0];
        let y = [0.0, 1.0, 3.0, 2.0];
        let s = pchip_slopes(&dx, &y);
        let (m0, m1) = (1.0, 1.0);
        let w1 = 2.0 * 2.0 + 1.0;
        let w2 = 2.0 + 2.0 * 1.0;
        assert_eq!(s[1], 1.0 / ((w1 / m0 + w2 / m1) / (w1 + w2)));
        assert_eq!(s[2], 0.0);
        assert_eq!(s[0], ((2.0 * 1.0 + 2.0) * 1.0 - 1.0 * 1.0) / 3.0);
        assert_eq!(pchip_slopes(&[2.0], &[1.0, 3.0]), vec![1.0, 1.0]);
    }

    #[test]
    fn the_gust_shape_rises_holds_and_falls() {
        let g = CosineGust {
            peak: [1.0, 0.0, 0.0],
            onset: 0.0,
            rise: 2.0,
            hold: 1.0,
            fall: 2.0,
            trigger: GustTrigger::Time,
        };
        let s = |tau: f64| g.shape(tau);
        assert_eq!(s(-1.0), 0.0);
        assert_eq!(s(0.0), 0.0);
        assert!((s(1.0) - 0.5).abs() < 1e-15);
        assert_eq!(s(2.0), 1.0);
        assert_eq!(s(3.0), 1.0);
        assert!((s(4.0) - 0.5).abs() < 1e-15);
        assert_eq!(s(5.0), 0.0);
        let step = CosineGust {
            rise: 0.0,
            fall: 0.0,
            ..g
        };
        assert_eq!(step.shape(0.0), 0.0);
        assert_eq!(step.shape(1e-9), 1.0);
        assert_eq!(step.shape(1.0), 1.0);
        assert_eq!(step.shape(1.0 + 1e-9), 0.0);
    }

    /// Dual numbers give the field's derivative in altitude, against central differences.
    #[test]
    fn duals_differentiate_every_part() {
        let specs = [
            WindSpec::PowerLaw {
                speed_ref: 0.3,
                h_ref: 2.0,
                exponent: 0.3,
                direction: 45.0,
            },
            WindSpec::Logarithmic {
                w20: 0.2,
                roughness: 0.01,
                direction: 100.0,
                reference_height: 0.5,
            },
            sounding(),
            WindSpec::CosineGust {
                magnitude: 0.1,
                direction: 10.0,
                onset: 6.0,
                rise: 1.0,
                hold: 0.5,
                fall: 2.0,
                vertical: 0.05,
                trigger: GustTrigger::Altitude,
            },
        ];
        let f = field(&specs);
        for h in [0.3, 1.7, 3.4, 5.2, 5.8] {
            let dual = f.velocity(
                Dual64::from(0.0),
                &Vector3::new(0.0.into(), 0.0.into(), Dual64::from(-h).derivative()),
            );
            let step = 1e-6;
            // d/dz, z = −h.
            let up = f.velocity(0.0, &Vector3::new(0.0, 0.0, -h + step));
            let down = f.velocity(0.0, &Vector3::new(0.0, 0.0, -h - step));
            for k in 0..3 {
                let fd = (up[k] - down[k]) / (2.0 * step);
                // Central differences: truncation h² W''' ~ 1e-12, rounding 1e-16/h = 1e-10.
                assert!((dual[k].eps - fd).abs() < 1e-8, "h = {h}, {k}");
            }
        }
    }

    #[test]
    fn bad_parts_name_their_parameter() {
        let e = AirModel::from_parts(&[WindSpec::PowerLaw {
            speed_ref: 1.0,
            h_ref: 1.0,
            exponent: 1.5,
            direction: 0.0,
        }])
        .unwrap_err();
        assert!(e.to_string().contains("wind[0].exponent"), "{e}");
        let e = AirModel::from_parts(&[
            sounding(),
            WindSpec::Sounding {
                altitude: vec![0.0, 2.0, 1.0],
                speed: vec![1.0; 3],
                direction: vec![0.0; 3],
            },
        ])
        .unwrap_err();
        assert!(e.to_string().contains("wind[1].altitude[2]"), "{e}");
        let e = AirModel::from_parts(&[WindSpec::Uniform {
            speed: f64::NAN,
            direction: 0.0,
            vertical: 0.0,
        }])
        .unwrap_err();
        assert!(e.to_string().contains("wind[0].speed"), "{e}");
    }
}
