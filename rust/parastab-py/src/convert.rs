//! Typed conversion at the boundary: each Python argument becomes a Rust type field by
//! field, and a malformed one is a ParameterError naming the field.

use parastab_core::model::air::{AirModel, GustTrigger, WindSpec};
use parastab_core::model::turbulence::TurbulenceForm;
use parastab_core::simulate::{EventKind, EventSpec};
use parastab_core::{AeroModel, Dimensionless};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::error::{parameter_error, CoreError};
use parastab_core::integrate::Direction;

/// Extract `T` from `obj`, turning pyo3's message into a ParameterError about `what`.
fn typed<'py, T: FromPyObjectOwned<'py>>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<T> {
    obj.extract::<T>().map_err(|e| {
        let e: PyErr = e.into();
        parameter_error(format!("{what} is malformed: {e}"))
    })
}

/// The dimensionless set (docs/theory.md §1.4), keyed by the paper's symbols.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct DimensionlessArg {
    k1: f64,
    i1: f64,
    k3: f64,
    i3: f64,
    r1: f64,
    r2: f64,
    r3: f64,
    r4: f64,
    #[pyo3(item("rA"))]
    r_a: f64,
    r1g: f64,
    r3g: f64,
    #[pyo3(item("CT0"))]
    ct0: f64,
}

/// The dimensionless set from its dict.
pub(crate) fn dimensionless(obj: &Bound<'_, PyAny>) -> PyResult<Dimensionless> {
    let d: DimensionlessArg = typed(obj, "the dimensionless set")?;
    Ok(Dimensionless {
        k1: d.k1,
        i1: d.i1,
        k3: d.k3,
        i3: d.i3,
        r1: d.r1,
        r2: d.r2,
        r3: d.r3,
        r4: d.r4,
        r_a: d.r_a,
        r1g: d.r1g,
        r3g: d.r3g,
        ct0: d.ct0,
    })
}

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct LinearArg {
    cn_alpha: f64,
    ct: f64,
}

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct PolynomialArg {
    cn: Vec<f64>,
    ct: Vec<f64>,
}

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct TableArg {
    alpha: Vec<f64>,
    cn: Vec<f64>,
    ct: Vec<f64>,
}

/// An aerodynamic model from the dict of `parastab.aero`'s `to_dict`: its `kind` says
/// which fields it has.
pub(crate) fn aero_model(data: &Bound<'_, PyDict>) -> PyResult<AeroModel> {
    let kind: String = match data.get_item("kind")? {
        Some(kind) => typed(&kind, "an aerodynamic model's kind")?,
        None => return Err(crate::error::missing("kind")),
    };
    let model = match kind.as_str() {
        "linear" => {
            let m: LinearArg = typed(data, "a linear aerodynamic model")?;
            AeroModel::linear(m.cn_alpha, m.ct)
        }
        "polynomial" => {
            let m: PolynomialArg = typed(data, "a polynomial aerodynamic model")?;
            AeroModel::polynomial(&m.cn, &m.ct)
        }
        "table" => {
            let m: TableArg = typed(data, "a tabulated aerodynamic model")?;
            AeroModel::table(&m.alpha, &m.cn, &m.ct)
        }
        other => {
            return Err(parameter_error(format!(
                "kind = {other:?} is not an aerodynamic model; expected linear, polynomial or table"
            )))
        }
    };
    Ok(model.map_err(CoreError::from)?)
}

/// A built-in event, from `parastab.events.Event.as_core()`.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct EventArg {
    kind: String,
    value: f64,
    state: i64,
    terminal: bool,
    direction: i32,
}

/// A built-in event from its dict.
pub(crate) fn event(obj: &Bound<'_, PyAny>) -> PyResult<EventSpec> {
    let e: EventArg = typed(obj, "an event")?;
    let kind = match e.kind.as_str() {
        "angle" => EventKind::Angle {
            state: usize::try_from(e.state).unwrap_or(usize::MAX),
            limit: e.value,
        },
        "divergence" => EventKind::Divergence { limit: e.value },
        "riser_slack" => EventKind::RiserSlack,
        "ground" => EventKind::Ground { altitude: e.value },
        other => {
            return Err(parameter_error(format!(
                "event kind {other:?} is not one of angle, divergence, riser_slack, ground"
            )))
        }
    };
    Ok(EventSpec {
        kind,
        direction: Direction::from_sign(e.direction),
        terminal: e.terminal,
    })
}

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct UniformArg {
    speed: f64,
    direction: f64,
    vertical: f64,
}

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct PowerLawArg {
    speed_ref: f64,
    h_ref: f64,
    exponent: f64,
    direction: f64,
}

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct LogarithmicArg {
    w20: f64,
    roughness: f64,
    direction: f64,
    reference_height: f64,
}

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct SoundingArg {
    altitude: Vec<f64>,
    speed: Vec<f64>,
    direction: Vec<f64>,
}

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct CosineGustArg {
    magnitude: f64,
    direction: f64,
    onset: f64,
    rise: f64,
    hold: f64,
    fall: f64,
    vertical: f64,
    trigger: String,
}

#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct TurbulenceArg {
    seed: u64,
    lines: usize,
    w20: f64,
    foot: f64,
    sigma: Option<[f64; 3]>,
    scale_length: Option<[f64; 3]>,
    direction: Option<f64>,
}

/// One wind part from the dict of `parastab.wind`'s `_core_spec()`, in the core's units:
/// its `kind` says which fields it has.
fn wind_part(i: usize, data: &Bound<'_, PyDict>) -> PyResult<WindSpec> {
    let kind: String = match data.get_item("kind")? {
        Some(kind) => typed(&kind, &format!("wind part {i}'s kind"))?,
        None => return Err(crate::error::missing(&format!("wind[{i}].kind"))),
    };
    let what = |name: &str| format!("wind part {i} ({name})");
    Ok(match kind.as_str() {
        "uniform" => {
            let a: UniformArg = typed(data, &what("uniform"))?;
            WindSpec::Uniform {
                speed: a.speed,
                direction: a.direction,
                vertical: a.vertical,
            }
        }
        "power_law" => {
            let a: PowerLawArg = typed(data, &what("power_law"))?;
            WindSpec::PowerLaw {
                speed_ref: a.speed_ref,
                h_ref: a.h_ref,
                exponent: a.exponent,
                direction: a.direction,
            }
        }
        "logarithmic" => {
            let a: LogarithmicArg = typed(data, &what("logarithmic"))?;
            WindSpec::Logarithmic {
                w20: a.w20,
                roughness: a.roughness,
                direction: a.direction,
                reference_height: a.reference_height,
            }
        }
        "sounding" => {
            let a: SoundingArg = typed(data, &what("sounding"))?;
            WindSpec::Sounding {
                altitude: a.altitude,
                speed: a.speed,
                direction: a.direction,
            }
        }
        "cosine_gust" => {
            let a: CosineGustArg = typed(data, &what("cosine_gust"))?;
            let trigger = match a.trigger.as_str() {
                "time" => GustTrigger::Time,
                "altitude" => GustTrigger::Altitude,
                other => {
                    return Err(parameter_error(format!(
                        "wind[{i}].trigger = {other:?} is out of range; it must be \"time\" or \
                         \"altitude\""
                    )))
                }
            };
            WindSpec::CosineGust {
                magnitude: a.magnitude,
                direction: a.direction,
                onset: a.onset,
                rise: a.rise,
                hold: a.hold,
                fall: a.fall,
                vertical: a.vertical,
                trigger,
            }
        }
        "dryden" | "von_karman" => {
            let a: TurbulenceArg = typed(data, &what(&kind))?;
            WindSpec::Turbulence {
                form: if kind == "dryden" {
                    TurbulenceForm::Dryden
                } else {
                    TurbulenceForm::VonKarman
                },
                seed: a.seed,
                lines: a.lines,
                w20: a.w20,
                foot: a.foot,
                sigma: a.sigma,
                scale_length: a.scale_length,
                direction: a.direction,
            }
        }
        other => {
            return Err(parameter_error(format!(
                "wind[{i}].kind = {other:?} is not a wind part the core runs; expected uniform, \
                 power_law, logarithmic, sounding, cosine_gust, dryden or von_karman"
            )))
        }
    })
}

/// The air of a run from its parts' dicts (a sum; none is still air), validated by the
/// core.
pub(crate) fn wind(parts: &[Bound<'_, PyDict>]) -> PyResult<AirModel> {
    let specs = parts
        .iter()
        .enumerate()
        .map(|(i, d)| wind_part(i, d))
        .collect::<PyResult<Vec<_>>>()?;
    Ok(AirModel::from_parts(&specs).map_err(CoreError::from)?)
}
