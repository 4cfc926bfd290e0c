"""Monte Carlo dispersion studies: the probability that the system diverges.

Samples are drawn in Python (random, Latin hypercube or Sobol, through scipy.stats.qmc),
and the runs go to :func:`parastab.simulate_batch` in chunks, in Rust, in parallel: on
this machine's cores, or on the workers of a dask.distributed cluster.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, NoReturn

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _layout as layout
from ._attitude import check_attitude
from ._errors import (
    ParameterError,
    _short,
    check_bool,
    check_choice,
    check_finite,
    check_int,
    check_positive,
    check_real_array,
)
from .batch import INTERRUPTED, BatchResult, _same_frame, _times, simulate_batch
from .dist import Distribution
from .linear import _threads
from .model import pitched_state, released_state
from .simulate import _span, _tolerances
from .system import System

if TYPE_CHECKING:
    import pandas as pd
    from distributed import Client
    from tqdm import tqdm

    from .landing import LandingScatter
    from .wind import WindPart

__all__ = ["INITIAL_CONDITIONS", "MonteCarloResult", "monte_carlo", "wilson_interval"]

#: Dispersible initial conditions, beside the system's own inputs.
INITIAL_CONDITIONS = ("initial_pitch_deg",)

_AERO_SYMBOLS = ("CNa1", "CT1", "CNa3", "CT3")

Sampling = Literal["random", "lhs", "sobol"]

#: The most samples a study may have: beyond it the summary alone (about 150 bytes a
#: sample) would not fit in memory, and drawing the samples would take minutes.
MAX_SAMPLES = 10_000_000

#: The most trajectory values (samples × states × len(t_eval)) a study may keep: 8 GB.
MAX_TRAJECTORY_VALUES = 1_000_000_000

#: |initial_pitch_deg| must stay below the Euler guard of the runs (simulate_batch's 89°).
_EULER_GUARD_DEG = 89.0


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float, float]:
    """(p, lo, hi): the proportion and its Wilson score interval.

    ``successes`` and ``n`` are ints with 0 <= successes <= n, ``confidence`` is in (0, 1).
    With n = 0 every value is NaN.
    """
    n = check_int("n", n, minimum=0)
    successes = check_int("successes", successes, minimum=0, maximum=n)
    confidence = _confidence(confidence)
    if n <= 0:
        return (math.nan, math.nan, math.nan)
    from scipy import stats  # here: scipy.stats is slow to import

    z = float(stats.norm.ppf(0.5 + confidence / 2))
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    # The interval contains p: at p = 0 or 1, centre - half rounds to +-5e-17 of it.
    return (p, min(p, max(0.0, centre - half)), max(p, min(1.0, centre + half)))


def _confidence(confidence: object) -> float:
    c = check_finite("confidence", confidence)
    if not 0.0 < c < 1.0:
        raise ParameterError(f"confidence = {c!r} is out of range; it must be in (0, 1)")
    return c


@dataclass(frozen=True, eq=False)
class MonteCarloResult:
    """The outcome of :func:`monte_carlo`.

    Attributes
    ----------
    summary : pandas.DataFrame
        One row per finished sample: ``sample``, its dispersed inputs, then the columns of
        :func:`parastab.simulate_batch`.
    seed : int
    sampling : {"random", "lhs", "sobol"}
    interrupted : bool
        True if Ctrl-C stopped the study; ``summary`` holds the samples finished by then.
    t : ndarray or None
        The output times, when trajectories were asked for with ``t_eval``.
    trajectories : ndarray or None
        Shape (len(summary), len(STATE_NAMES), len(t)): each finished sample's states at
        ``t``, NaN after it stopped; None unless ``t_eval`` was given.
    landing_units : {"m", "L"} or None
        The length unit of the landing columns of a study with a release altitude
        (metres for a ``System.from_physical``, L otherwise); None without one.

    Results pickle and compare by value.
    """

    summary: pd.DataFrame
    seed: int
    sampling: str
    interrupted: bool
    t: NDArray[np.float64] | None = None
    trajectories: NDArray[np.float64] | None = None
    landing_units: str | None = None

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MonteCarloResult):
            return NotImplemented

        def same(a: NDArray[np.float64] | None, b: NDArray[np.float64] | None) -> bool:
            if a is None or b is None:
                return a is b
            return a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=True))

        return (
            _same_frame(self.summary, other.summary)
            and (self.seed, self.sampling, self.interrupted, self.landing_units)
            == (other.seed, other.sampling, other.interrupted, other.landing_units)
            and same(self.t, other.t)
            and same(self.trajectories, other.trajectories)
        )

    __hash__ = None  # type: ignore[assignment]

    def probability_of_divergence(self, confidence: float = 0.95) -> tuple[float, float, float]:
        """(p, lo, hi): the fraction of samples that diverged, with its Wilson interval."""
        confidence = _confidence(confidence)
        if len(self.summary) == 0:
            return (math.nan, math.nan, math.nan)
        diverged = int(self.summary["diverged"].sum())
        return wilson_interval(diverged, len(self.summary), confidence)

    def quantiles(self, q: tuple[float, ...] = (0.5, 0.9, 0.99)) -> pd.DataFrame:
        """Quantiles of the largest parachute and payload pitch, in degrees; ``q`` is a
        sequence of probabilities in [0, 1] (or one)."""
        qs = np.atleast_1d(check_real_array("q", q))
        if qs.ndim != 1 or qs.size == 0 or not np.all((qs >= 0.0) & (qs <= 1.0)):
            raise ParameterError(
                f"q = {_short(q)} is out of range; it must be probabilities in [0, 1]"
            )
        angles = np.degrees(self.summary[["max_abs_th1", "max_abs_th3"]])
        table: pd.DataFrame = angles.quantile(qs.tolist()).rename(
            columns={"max_abs_th1": "max_abs_th1_deg", "max_abs_th3": "max_abs_th3_deg"}
        )
        return table

    def landing_points(self) -> NDArray[np.float64]:
        """The landing points (north, east) of the samples that landed, shape (k, 2), in
        :attr:`landing_units`; a ParameterError for a study without a release altitude."""
        if self.landing_units is None:
            raise ParameterError(
                "release_altitude = None: this study has no landing points; run "
                "monte_carlo with release_altitude= to land its samples"
            )
        north, east, _, _ = _landing_columns(self.landing_units == "m")
        if len(self.summary) == 0:
            return np.empty((0, 2))
        landed = self.summary["landed"].to_numpy(dtype=bool)
        return np.asarray(self.summary.loc[landed, [north, east]], dtype=np.float64)

    def landing_scatter(self) -> LandingScatter:
        """The scatter of :meth:`landing_points` (:func:`parastab.landing_scatter`): mean,
        covariance, the 1σ/2σ/3σ ellipses, R50 (the CEP), R90 and R95, in
        :attr:`landing_units`. A ParameterError if fewer than two samples landed."""
        from .landing import landing_scatter

        points = self.landing_points()
        if len(points) < 2:
            raise ParameterError(
                f"{len(points)} samples landed; a landing scatter needs at least 2 (give a "
                "longer t_span, or more samples)"
            )
        return landing_scatter(points)

    def report(self, confidence: float = 0.95) -> dict[str, Any]:
        """The study in numbers: samples, P(divergence) with its Wilson interval at
        ``confidence`` and, for a landing study, the landed count and the landing scatter
        (:meth:`LandingScatter.to_dict`), as a JSON-ready dict."""
        p, lo, hi = self.probability_of_divergence(confidence)
        out: dict[str, Any] = {
            "samples": len(self.summary),
            "seed": self.seed,
            "sampling": self.sampling,
            "interrupted": self.interrupted,
            "confidence": confidence,
            "p_divergence": p,
            "p_divergence_interval": [lo, hi],
        }
        if self.landing_units is not None:
            points = self.landing_points()
            out["landing_units"] = self.landing_units
            out["landed"] = len(points)
            if len(points) >= 2:
                out["landing_scatter"] = self.landing_scatter().to_dict()
        return out

    def to_parquet(self, path: str | Path) -> None:
        """Write the summary to Parquet (needs pyarrow or fastparquet)."""
        self.summary.to_parquet(path)

    def to_json(self, path: str | Path) -> None:
        """Write the summary to JSON, one record per sample."""
        self.summary.to_json(path, orient="records", indent=1)


def _unit_samples(
    sampling: str, n: int, d: int, seed: int
) -> Callable[[int, int], NDArray[np.float64]]:
    """``draw(start, count)``: the unit-cube points of samples start, …, start + count − 1.

    Random points are drawn chunk by chunk, each sample from its own stream, so any chunking
    or worker gives the same draws and Ctrl-C while drawing loses no finished chunk. The
    quasi-random designs are drawn whole, as their points depend on one another.
    """
    if sampling == "random":
        return lambda start, count: np.array(
            [np.random.default_rng([seed, i]).random(d) for i in range(start, start + count)]
        ).reshape(count, d)
    from scipy.stats import qmc  # here: scipy.stats is slow to import

    if sampling == "lhs":
        design = np.asarray(qmc.LatinHypercube(d=d, seed=seed).random(n), dtype=np.float64)
    else:  # "sobol", as monte_carlo checked
        m = max(0, math.ceil(math.log2(max(n, 1))))
        design = np.asarray(
            qmc.Sobol(d=d, scramble=True, seed=seed).random_base2(m)[:n], dtype=np.float64
        )
    return lambda start, count: design[start : start + count]


def _sample_system(system: System, values: Mapping[str, float], index: int) -> System:
    changes = {
        k: v
        for k, v in values.items()
        if k not in INITIAL_CONDITIONS and not k.startswith(WIND_PREFIX)
    }
    if not changes:
        return system
    try:
        return system.replace(**changes)
    except ParameterError as exc:
        raise ParameterError(f"sample {index}: {exc}") from None


@dataclass(frozen=True)
class _Settings:
    """What every chunk of a study shares; pickles to dask workers."""

    t_span: tuple[float, float]
    rtol: float
    atol: float
    divergence_deg: float
    initial_pitch_deg: float
    n_threads: int | None
    simd: bool
    t_eval: NDArray[np.float64] | None
    wind: WindPart | None = None
    #: The study's seed (each sample's turbulence is seeded from it).
    seed: int = 0
    #: The payload CG's release altitude, in the system's units (m or L); None: no ground.
    release_altitude: float | None = None
    #: How the runs carry the attitudes: "euler" or "quaternion".
    attitude: str = "euler"


_Chunk = tuple["pd.DataFrame", NDArray[np.float64] | None]


def _run_chunk(
    system: System,
    start: int,
    count: int,
    columns: Mapping[str, NDArray[np.float64]],
    settings: _Settings,
    max_steps: int = 100_000,
) -> _Chunk:
    """Samples start, …, start + count − 1: their systems, initial states and summaries.

    One function for every backend, and each run's result depends on nothing but its own
    inputs, so any chunking on any backend gives the same rows.
    """

    pitch = columns.get("initial_pitch_deg", np.full(count, settings.initial_pitch_deg))
    values = [{k: float(v[i]) for k, v in columns.items()} for i in range(count)]
    systems = [_sample_system(system, v, start + i) for i, v in enumerate(values)]
    winds = [_sample_wind(settings, v, start + i) for i, v in enumerate(values)]
    y0 = np.array(
        [
            _start(s, float(p), w, settings.release_altitude)
            for s, p, w in zip(systems, pitch, winds, strict=True)
        ]
    )
    # A Ctrl-C inside the batch returns its finished runs; the study reports it, once.
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "interrupted:", RuntimeWarning)
        result = simulate_batch(
            systems,
            settings.t_span,
            y0.reshape(count, layout.N_STATES),
            rtol=settings.rtol,
            atol=settings.atol,
            max_steps=max_steps,
            divergence_deg=settings.divergence_deg,
            n_threads=settings.n_threads,
            simd=settings.simd,
            t_eval=settings.t_eval,
            wind=winds,
            ground=settings.release_altitude is not None,
            attitude=settings.attitude,
        )
    frame = result.summary if isinstance(result, BatchResult) else result
    if settings.release_altitude is not None:
        frame = _with_landing(frame, systems)
    if isinstance(result, BatchResult):
        return _with_inputs(frame, start, columns), result.y
    return _with_inputs(frame, start, columns), None


#: The prefix of a wind parameter's dispersion name: ``wind.<part>.<field>``.
WIND_PREFIX = "wind."


def _wind_parts(wind: WindPart) -> tuple[WindPart, ...]:
    from .wind import Sum

    return wind.parts if isinstance(wind, Sum) else (wind,)


def _wind_parameters(wind: WindPart | None) -> set[str]:
    """The dispersible numbers of ``wind``: ``wind.<i>.<field>`` for each real-valued field
    of its i-th part (0 for a wind of one part)."""
    if wind is None:
        return set()
    return {
        f"{WIND_PREFIX}{i}.{f.name}"
        for i, part in enumerate(_wind_parts(wind))
        for f in dataclasses.fields(part)  # type: ignore[arg-type]
        if isinstance(getattr(part, f.name), float)
    }


def _rebuilt(part: WindPart, changes: dict[str, Any]) -> WindPart:
    """``part`` with ``changes``; turbulence is rebuilt from its constructor's inputs."""
    if not part.turbulent:
        return dataclasses.replace(part, **changes)  # type: ignore[type-var]
    args: dict[str, Any] = {
        f.name: getattr(part, f.name)
        for f in dataclasses.fields(part)  # type: ignore[arg-type]
    }
    args.update(changes)
    return type(part)(args.pop("w20"), **args)  # type: ignore[call-arg]


def _sample_wind(settings: _Settings, values: Mapping[str, float], index: int) -> WindPart | None:
    """Sample ``index``'s wind: the study's, with its dispersed numbers, and each
    turbulence part seeded for the sample from the study's seed, the sample and the
    part's own seed (so every sample meets its own, reproducible, turbulence)."""
    from .wind import Sum

    wind = settings.wind
    if wind is None:
        return None
    parts = list(_wind_parts(wind))
    for i, part in enumerate(parts):
        changes: dict[str, Any] = {
            name.rsplit(".", 1)[1]: value
            for name, value in values.items()
            if name.startswith(f"{WIND_PREFIX}{i}.")
        }
        if part.turbulent:
            entropy = [settings.seed, index, int(part.seed)]  # type: ignore[attr-defined]
            state = np.random.SeedSequence(entropy).generate_state(1, np.uint64)
            changes["seed"] = int(state[0])
        if changes:
            try:
                if part.turbulent and changes.keys() == {"seed"}:
                    parts[i] = part._reseeded(changes["seed"])  # type: ignore[attr-defined]
                else:
                    parts[i] = _rebuilt(part, changes)
            except ParameterError as exc:
                raise ParameterError(f"sample {index}: {exc}") from None
    return parts[0] if not isinstance(wind, Sum) else Sum(tuple(parts))


def _start(
    system: System, pitch_deg: float, wind: WindPart | None, release: float | None
) -> NDArray[np.float64]:
    """A sample's initial state: pitched at the origin in calm-air motion, or, with a
    release altitude, :func:`parastab.released_state` there."""
    if release is None:
        return pitched_state(system, pitch_deg)
    return released_state(system, release, pitch_deg=pitch_deg, wind=wind)


def _physical(system: System) -> bool:
    """Whether ``system`` has physical scales (``System.from_physical``)."""
    return getattr(system, "C0", None) is not None


def _landing_columns(physical: bool) -> tuple[str, str, str, str]:
    """The landing columns a study with a release altitude adds: where the payload CG
    landed, its drift from the release point and the time of flight, named with their
    units."""
    length, time = ("m", "s") if physical else ("L", "tstar")
    return (
        f"landing_north_{length}",
        f"landing_east_{length}",
        f"drift_{length}",
        f"time_of_flight_{time}",
    )


def _with_landing(frame: pd.DataFrame, systems: list[System]) -> pd.DataFrame:
    """``frame`` with the landing columns in the systems' units (metres and seconds for a
    ``System.from_physical``, L and t* otherwise), NaN for a sample that did not land."""
    from .wind import _scales

    scales = [_scales(s) for s in systems]
    length = np.array([sc.length for sc in scales])
    time = np.array([sc.time for sc in scales])
    landed = frame["landed"].to_numpy(dtype=bool)
    north, east, drift, flight = _landing_columns(_physical(systems[0]))
    out: pd.DataFrame = frame.copy()
    out[north] = np.where(landed, frame["final_north"] * length, np.nan)
    out[east] = np.where(landed, frame["final_east"] * length, np.nan)
    out[drift] = np.where(landed, frame["drift"] * length, np.nan)
    out[flight] = np.where(landed, frame["t_landing"] * time, np.nan)
    return out


def _check_pitches(columns: Mapping[str, NDArray[np.float64]], start: int) -> None:
    """Reject a drawn pitch at or past the Euler guard, naming its sample in the study."""
    pitches = columns.get("initial_pitch_deg")
    if pitches is None:
        return
    bad = np.flatnonzero(~(np.abs(pitches) < _EULER_GUARD_DEG))
    if bad.size:
        k = int(bad[0])
        raise ParameterError(
            f"sample {start + k}: initial_pitch_deg = {float(pitches[k])!r} is out of range; it "
            f"must be in (-{_EULER_GUARD_DEG:g}, {_EULER_GUARD_DEG:g}), inside the Euler guard"
        )


def _finished_only(done: _Chunk, finished: NDArray[np.bool_]) -> _Chunk:
    """The rows (and trajectories) of an interrupted chunk's finished samples."""
    frame, y = done
    kept = frame[finished].reset_index(drop=True)
    return kept, None if y is None else y[finished]


def _with_inputs(
    frame: pd.DataFrame, start: int, columns: Mapping[str, NDArray[np.float64]]
) -> pd.DataFrame:
    import pandas as pd

    inputs = pd.DataFrame(dict(columns))
    inputs.insert(0, "sample", np.arange(start, start + len(frame)))
    out: pd.DataFrame = pd.concat([inputs, frame], axis=1)
    return out


def _wind(wind: object, system: System) -> WindPart | None:
    """``wind`` checked up front (a bad one names itself before any sample runs)."""
    from .wind import _core_spec

    _core_spec(wind, system)
    return wind  # type: ignore[return-value]


def monte_carlo(
    system: System,
    n: int,
    dispersions: Mapping[str, Distribution],
    *,
    seed: int,
    t_span: tuple[float, float] = (0.0, 800.0),
    sampling: Sampling = "random",
    divergence_deg: float = 60.0,
    initial_pitch_deg: float = 0.0,
    rtol: float = 1e-6,
    atol: float = 1e-9,
    n_threads: int | None = None,
    backend: Literal["local", "dask"] = "local",
    client: Client | None = None,
    progress: bool = True,
    chunk_size: int = 256,
    simd: bool = True,
    t_eval: ArrayLike | None = None,
    wind: WindPart | None = None,
    release_altitude: float | None = None,
    attitude: str = "euler",
) -> MonteCarloResult:
    """Disperse inputs, run the nonlinear model for each sample, and summarise.

    Parameters
    ----------
    system : System
        The nominal system.
    n : int
        Number of samples, in [1, MAX_SAMPLES] (10⁷).
    dispersions : mapping of name to distribution
        Any input of the system's entry point (paper symbols for ``paper_sample`` and
        ``from_ratios``), the aerodynamic symbols CNa1, CT1, CNa3, CT3, and
        ``initial_pitch_deg`` (the whole system pitched, velocity vertical), and the numbers
        of ``wind`` as ``"wind.<i>.<field>"`` (a real-valued field of its i-th part, 0 for
        a wind of one part, e.g. ``"wind.0.speed"``), each to a ``parastab.dist``
        distribution.
    seed : int
        The study's seed. Results are identical for any ``n_threads``, ``chunk_size`` or
        backend.
    t_span, divergence_deg, rtol, atol
        As in :func:`parastab.simulate_batch` (rtol and atol > 0).
    sampling : {"random", "lhs", "sobol"}
        Independent draws, a Latin hypercube, or a scrambled Sobol sequence.
    initial_pitch_deg : float
        The pitch of every sample unless dispersed.
    n_threads : int, optional
        Threads per call into Rust. Local default: all cores. Dask default: 1, since each
        worker thread runs its own chunk.
    backend : {"local", "dask"}
        ``"local"`` runs on this machine's cores. ``"dask"`` sends chunks to the workers of
        a ``dask.distributed`` cluster (``pip install "parastab[dask]"``).
    client : dask.distributed.Client, optional
        The cluster for ``backend="dask"``. Without one, a ``LocalCluster`` of one worker
        process per core is started for the study and closed after it.
    progress : bool
        Show a tqdm progress bar.
    chunk_size : int, default 256
        Samples per call into Rust, and per dask task; memory holds one chunk's systems at
        a time. A chunk of the Fig. 9 model to t* = 800 takes about 0.3 s on two cores:
        well above the ~100 ms below which dask's per-task overhead would show, and short
        enough that Ctrl-C loses little unfinished work.
    simd : bool, default True
        Run four samples at a time in SIMD lanes (see :func:`parastab.simulate_batch`).
    t_eval : array_like, optional
        Keep every sample's trajectory at these times (``result.trajectories``). Memory
        then grows with n (at most MAX_TRAJECTORY_VALUES = 10⁹ values in all); without
        it, only the summary rows are kept.
    wind : parastab.wind part, optional
        The air of every sample, as :func:`parastab.simulate_batch` takes it (SI parts
        for a ``System.from_physical``, converted with each sample's own C0 and L), with
        its dispersed numbers. Each sample meets its own turbulence: a turbulence part's
        seed is drawn per sample from ``seed``, the sample's index and the part's seed, so
        a study is reproducible and its samples independent. Without
        ``release_altitude`` the samples start where ``initial_pitch_deg`` puts them, at
        the origin (altitude 0) with their velocity over the ground as in calm air, so a
        profile is felt at its ground value and the wind strikes at once.
    release_altitude : float, optional
        A landing study: every sample starts with its payload CG at this altitude
        (metres for a ``System.from_physical``, units of L otherwise), carried by the
        wind at its parachute CG there (both bodies' velocities over the ground moved by
        it, which keeps the riser straight), and runs until the payload CG reaches the
        ground (h = 0, where the wind profiles have theirs), diverges, or ``t_span``
        ends (give a span long enough: the descent takes about release_altitude / L in
        t*). The summary then has the landing columns ``landing_north_m`` and
        ``landing_east_m`` (the payload CG's landing point, from the parachute CG's
        release point), ``drift_m`` (the payload CG's horizontal distance from its
        release point) and ``time_of_flight_s`` (``_L`` and ``_tstar`` for a
        dimensionless system), NaN for a sample that did not land, beside the batch's
        ``landed``, ``t_landing`` and the ``final_*`` landing attitude and rates; and
        :meth:`MonteCarloResult.landing_scatter` summarises the landing points.

    attitude : {"euler", "quaternion"}, default "euler"
        How the runs carry the attitudes (docs/theory.md §5.3), as in
        :func:`parastab.simulate_batch`.
    Returns
    -------
    MonteCarloResult
        Ctrl-C stops the study at once, at any moment, and keeps the samples finished
        by then, those of the chunk in flight included (on dask, pending chunks are
        cancelled and finished ones kept); ``interrupted`` is then True.
    """
    import pandas as pd
    from tqdm.auto import tqdm

    if not isinstance(system, System):
        raise ParameterError(f"system must be a parastab.System, got {type(system).__name__}")
    n = check_int("n", n, minimum=1, maximum=MAX_SAMPLES)
    seed = check_int("seed", seed, minimum=0)
    check_choice("sampling", sampling, ("random", "lhs", "sobol"))
    rtol, atol = _tolerances(rtol, atol)
    divergence_deg = check_finite("divergence_deg", divergence_deg)
    initial_pitch_deg = check_finite("initial_pitch_deg", initial_pitch_deg)
    if not abs(initial_pitch_deg) < _EULER_GUARD_DEG:
        raise ParameterError(
            f"initial_pitch_deg = {initial_pitch_deg!r} is out of range; it must be in "
            f"(-{_EULER_GUARD_DEG:g}, {_EULER_GUARD_DEG:g}), inside the Euler guard"
        )
    n_threads = _threads(n_threads)
    progress = check_bool("progress", progress)
    simd = check_bool("simd", simd)
    check_choice("backend", backend, ("local", "dask"))
    if client is not None and backend != "dask":
        raise ParameterError("client is only used with backend='dask'")
    chunk_size = check_int("chunk_size", chunk_size, minimum=1)
    if not isinstance(dispersions, Mapping):
        raise ParameterError(
            f"dispersions = {dispersions!r} is out of range; it must be a mapping of names "
            "to parastab.dist distributions"
        )
    if t_eval is not None:
        count = np.size(t_eval)
        if n * layout.N_STATES * count > MAX_TRAJECTORY_VALUES:
            raise ParameterError(
                f"n = {n} samples on len(t_eval) = {count} times is out of range; the "
                f"trajectories (n * {layout.N_STATES} * len(t_eval)) must hold at most "
                f"{MAX_TRAJECTORY_VALUES:.0e} values"
            )
    if backend == "dask" and n_threads is None:
        n_threads = 1
    allowed = {
        k for k, v in system.inputs.items() if isinstance(v, float) and not isinstance(v, bool)
    }
    wind = _wind(wind, system)
    allowed |= {*_AERO_SYMBOLS, *INITIAL_CONDITIONS, *_wind_parameters(wind)}
    names = list(dispersions)
    unknown = sorted(set(names) - allowed)
    if unknown:
        raise ParameterError(
            f"cannot disperse {unknown}; this {system.kind} system accepts {sorted(allowed)}"
        )
    for name in names:
        if not callable(getattr(dispersions[name], "ppf", None)):
            raise ParameterError(f"dispersions[{name!r}] has no ppf; use parastab.dist")

    span = _span(t_span)
    settings = _Settings(
        attitude=check_attitude(attitude),
        t_span=span,
        rtol=float(rtol),
        atol=float(atol),
        divergence_deg=float(divergence_deg),
        initial_pitch_deg=float(initial_pitch_deg),
        n_threads=n_threads,
        simd=bool(simd),
        t_eval=None if t_eval is None else _times(t_eval, *span),
        wind=wind,
        seed=seed,
        release_altitude=(
            None
            if release_altitude is None
            else check_positive("release_altitude", release_altitude)
        ),
    )
    starts = list(range(0, n, chunk_size))

    def size(start: int) -> int:
        return min(chunk_size, n - start)

    frames: dict[int, _Chunk] = {}
    interrupted = False
    bar = tqdm(total=n, disable=not progress, desc="monte carlo", unit="run")
    # Everything after validation is inside the try: Ctrl-C at any moment keeps the samples
    # finished by then.
    try:
        draw = _unit_samples(sampling, n, len(names), seed)

        def chunk(start: int) -> dict[str, NDArray[np.float64]]:
            units = draw(start, size(start))
            columns = {
                name: np.asarray(dispersions[name].ppf(units[:, j]), dtype=np.float64)
                for j, name in enumerate(names)
            }
            _check_pitches(columns, start)
            return columns

        if backend == "local":
            for start in starts:
                done = _run_chunk(system, start, size(start), chunk(start), settings)
                finished = done[0]["status"].to_numpy() != INTERRUPTED
                frames[start] = done if finished.all() else _finished_only(done, finished)
                bar.update(len(frames[start][0]))
                if not finished.all():
                    raise KeyboardInterrupt
        else:
            _run_on_dask(system, starts, size, chunk, settings, client, frames, bar)
    except KeyboardInterrupt:
        interrupted = True
        warnings.warn(
            f"interrupted: keeping the {sum(len(f) for f, _ in frames.values())} samples finished",
            RuntimeWarning,
            stacklevel=2,
        )
    finally:
        bar.close()
    ordered = [frames[k] for k in sorted(frames)]
    summary = pd.concat([f for f, _ in ordered], ignore_index=True) if ordered else pd.DataFrame()
    trajectories = None
    if settings.t_eval is not None:
        trajectories = np.concatenate(
            [y for _, y in ordered if y is not None]
            or [np.empty((0, layout.N_STATES, settings.t_eval.size))]
        )
    units = None
    if settings.release_altitude is not None:
        units = "m" if _physical(system) else "L"
    return MonteCarloResult(
        summary, seed, sampling, interrupted, settings.t_eval, trajectories, units
    )


def _run_on_dask(
    system: System,
    starts: list[int],
    size: Callable[[int], int],
    chunk: Callable[[int], dict[str, NDArray[np.float64]]],
    settings: _Settings,
    client: Client | None,
    frames: dict[int, _Chunk],
    bar: tqdm[NoReturn],
) -> None:
    """Run the chunks on a dask cluster, filling ``frames`` as they finish."""
    try:
        import distributed
    except ImportError:
        raise ImportError(
            'backend="dask" needs dask.distributed: pip install "parastab[dask]"'
        ) from None
    # distributed is only partly typed.
    api: Any = distributed

    # One step of one sample here first, so that a bad setting is raised before any work
    # goes out.
    _run_chunk(system, 0, 1, {k: v[:1] for k, v in chunk(0).items()}, settings, max_steps=1)
    owned: Any = None
    session: Any = client
    futures: list[Any] = []
    index: dict[Any, int] = {}
    try:
        if client is None:
            owned = session = api.Client(
                api.LocalCluster(processes=True, threads_per_worker=1, dashboard_address=None)
            )
        remote = session.scatter(system, broadcast=True)
        for start in starts:
            future = session.submit(
                _run_chunk, remote, start, size(start), chunk(start), settings, pure=False
            )
            futures.append(future)
            index[future.key] = start
        for future in api.as_completed(futures):
            done: _Chunk = future.result()
            frames[index[future.key]] = done
            bar.update(len(done[0]))
    finally:
        # On Ctrl-C: keep the chunks that finished meanwhile, cancel the rest.
        for future in futures:
            if future.status == "finished" and index[future.key] not in frames:
                frames[index[future.key]] = future.result()
        pending = [f for f in futures if not f.done()]
        if pending:
            session.cancel(pending)
        if owned is not None:
            cluster = owned.cluster
            try:
                owned.close()
            finally:
                if cluster is not None:
                    cluster.close()
