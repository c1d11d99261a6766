"""geardyn: fast, verified gear-transmission dynamics from Python.

Spur-gear pairs and drivetrains (motors, shafts, gears, loads) with backlash, mass eccentricity
and time-varying mesh stiffness, integrated by geardyn's Rust engine; results come back as NumPy
float64 arrays in SI units (s, m, rad, N, N·m, Hz).

    >>> import geardyn
    >>> case = geardyn.load_case("cases/paper.toml")
    >>> r = geardyn.run(case, **{"load.input_speed_rpm": 3000})
    >>> r.t, r["dte"], r.summary["dte"]["p2p"]

Functions: :func:`load_case`, :func:`run`, :func:`sweep`, :func:`modes`, :func:`stiffness`,
:func:`ste`, :func:`paper`. Errors: :class:`CaseError` (bad input; a :class:`ValueError`) and
:class:`SimulationError` (a failed integration; a :class:`RuntimeError`).
"""

from __future__ import annotations

import json
import os
from typing import Any, Iterable, Mapping, Optional, Union

import numpy as np

from . import _geardyn
from ._geardyn import Case, CaseError, SimulationError

__version__ = _geardyn.__version__
__all__ = [
    "Case",
    "CaseError",
    "SimulationError",
    "Result",
    "SweepResult",
    "SteResult",
    "load_case",
    "run",
    "sweep",
    "modes",
    "stiffness",
    "ste",
    "paper",
    "condition_indicators",
]

PathOrText = Union[str, "os.PathLike[str]"]


def _as_case(case: Union[Case, PathOrText]) -> Case:
    return case if isinstance(case, Case) else load_case(case)


def _frame(columns: Mapping[str, Any]):
    try:
        import pandas as pd
    except ImportError as e:  # pandas is optional
        raise ImportError("to_pandas() needs pandas: pip install pandas") from e
    return pd.DataFrame(dict(columns))


def load_case(source: PathOrText, set: Optional[Mapping[str, Any]] = None) -> Case:
    """Read a case from a file path or from TOML text, with optional overrides.

    Parameters
    ----------
    source : str or path-like
        A case file (``cases/paper.toml``; pair or drivetrain format) or the TOML text itself.
    set : dict, optional
        Overrides by dotted key, ``{"load.input_speed_rpm": 3000, "mesh.model": "constant"}``;
        each is validated as ``geardyn run --set`` validates it.

    Returns
    -------
    Case
        Dict-like over dotted keys; ``case.resolved()`` gives every key with its value.

    Raises
    ------
    CaseError
        Unknown key, out-of-range value, unreadable file: the message names the key, the value
        and what is allowed (the command line's message).
    """
    return _geardyn.load_case(source, set)


class Result:
    """One run: the time series, ``summary.json``, the DTE spectrum and the Poincaré points.

    Attributes
    ----------
    t : numpy.ndarray
        Sample times [s] (the kept window, on the output grid).
    columns : list of str
        The column names of ``timeseries.csv`` (``dte``, ``x1``, … for a pair-format case;
        ``dte.<mesh>``, ``speed.<body>``, … for a drivetrain).
    summary : dict
        The run's ``summary.json`` (statistics in SI units, steady state, solver counters).
    spectrum : dict of numpy.ndarray
        ``spectrum.csv``: the one-sided amplitude spectrum of the DTE (Hz, orders, m).
    poincare : dict
        ``poincare.csv``: the DTE and its rate once per section period.
    indicators : dict or None
        ``indicators.json`` (``simulation.indicators = true``): the condition indicators of one
        channel, as ``geardyn run`` writes them; ``None`` otherwise.

    ``result["dte"]`` (or any column name) is a float64 array; for a drivetrain case
    ``result["dte"]`` is the grid mesh's DTE when there is exactly one mesh.
    """

    def __init__(self, raw: Mapping[str, Any]):
        self._data: dict = raw["columns"]
        self.summary: dict = json.loads(raw["summary_json"])
        self.spectrum: dict = raw["spectrum"]
        self.poincare: dict = raw["poincare"]
        text = raw.get("indicators_json")
        self.indicators: Optional[dict] = json.loads(text) if text is not None else None
        #: Seconds spent in the engine for this run (integration, analysis, summary, columns).
        self.engine_seconds: float = raw["engine_seconds"]

    @property
    def t(self) -> np.ndarray:
        """Sample times [s]."""
        return self._data["t"]

    @property
    def columns(self) -> list:
        """Column names, in the order of ``timeseries.csv``."""
        return list(self._data)

    def __getitem__(self, name: str) -> np.ndarray:
        if name in self._data:
            return self._data[name]
        matches = [c for c in self._data if c.startswith(name + ".")]
        if len(matches) == 1:
            return self._data[matches[0]]
        raise KeyError(
            f"{name!r}: not a column of this run; columns: {', '.join(self._data)}"
        )

    def __contains__(self, name: str) -> bool:
        return name in self._data

    def __iter__(self):
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def keys(self):
        """Column names."""
        return self._data.keys()

    def to_pandas(self):
        """The time series as a ``pandas.DataFrame`` (one column per series; needs pandas)."""
        return _frame(self._data)

    def __repr__(self) -> str:
        n = len(self.t)
        span = f"{self.t[0]:.6g} … {self.t[-1]:.6g} s" if n else "empty"
        dte = self.summary.get("dte", {})
        p2p = f", DTE p2p {dte['p2p']:.6g} m" if "p2p" in dte else ""
        return f"<geardyn.Result: {n} samples × {len(self._data)} columns, t = {span}{p2p}>"


class SweepResult:
    """A sweep: ``points.csv`` and ``poincare.csv`` of ``geardyn sweep`` as columns.

    ``result.points[name]`` is a float64 array for numeric columns (NaN where a point has no
    value) and a list of str for the text columns (``direction``, ``status``, ``regime``, …);
    ``result["dte_p2p"]`` is short for ``result.points["dte_p2p"]``.
    """

    def __init__(self, raw: Mapping[str, Any], param: str):
        self.points: dict = raw["points"]
        self.poincare: dict = raw["poincare"]
        text = raw.get("indicators_json")
        self.indicators: Optional[dict] = json.loads(text) if text is not None else None
        self.param = param

    def __getitem__(self, name: str):
        return self.points[name]

    @property
    def columns(self) -> list:
        """Column names of ``points.csv``."""
        return list(self.points)

    def to_pandas(self):
        """``points.csv`` as a ``pandas.DataFrame`` (needs pandas)."""
        return _frame(self.points)

    def poincare_to_pandas(self):
        """``poincare.csv`` as a ``pandas.DataFrame`` (needs pandas)."""
        return _frame(self.poincare)

    def __repr__(self) -> str:
        n = len(next(iter(self.points.values()), []))
        return f"<geardyn.SweepResult: {n} points of {self.param}, {len(self.points)} columns>"


def run(
    case: Union[Case, PathOrText],
    *,
    section: str = "mesh",
    period_tol: float = 1e-3,
    max_period: Optional[int] = None,
    **overrides: Any,
) -> Result:
    """Simulate a case; the same numbers ``geardyn run`` writes, to the last bit.

    Parameters
    ----------
    case : Case or str or path-like
        A :class:`Case`, or a path / TOML text for :func:`load_case`.
    section : {"mesh", "pinion", "gear"}
        Poincaré section: once per mesh period, pinion or gear revolution.
    period_tol : float
        Relative part of the period tolerance (× the spread of δ and δ̇ over the section).
    max_period : int, optional
        Largest period detected, in section periods (default: the longest the case can have).
    **overrides
        Case keys for this run: ``run(case, **{"load.input_speed_rpm": 3000})``, or with
        ``__`` for the dot: ``run(case, load__input_speed_rpm=3000)``.

    Returns
    -------
    Result
        ``result.t`` [s], ``result["dte"]`` [m] and every ``timeseries.csv`` column as float64
        arrays; ``result.summary`` (``summary.json``); ``result.spectrum``;
        ``result.poincare``; ``result.to_pandas()``.

    Raises
    ------
    CaseError
        Bad case or override (the message names the key, the value and what is allowed).
    SimulationError
        The integration failed.

    The work runs with the GIL released: other Python threads go on meanwhile.
    """
    raw = _geardyn.run(_as_case(case), section, period_tol, max_period, overrides or None)
    return Result(raw)


def sweep(
    case: Union[Case, PathOrText],
    param: str,
    values: Iterable[float],
    *,
    direction: str = "independent",
    threads: Optional[int] = None,
    param2: Optional[str] = None,
    values2: Optional[Iterable[float]] = None,
    mesh_periods: Optional[int] = None,
    transient_periods: Optional[int] = None,
    section: str = "mesh",
    period_tol: float = 1e-3,
    max_period: Optional[int] = None,
    **overrides: Any,
) -> SweepResult:
    """Sweep a case key over values, in parallel: the table ``geardyn sweep`` writes.

    Parameters
    ----------
    case : Case or str or path-like
    param : str
        A numeric case key, e.g. ``"load.input_speed_rpm"`` [rpm] or ``"mesh.backlash"`` [m].
    values : array-like of float
        The values, in order (``numpy.linspace(...)``); whole numbers for an integer key.
    direction : {"independent", "up", "down", "both"}
        ``independent``: every point from the case's initial state. ``up`` / ``down``:
        continuation along ``values`` (each point starts from the last state of its neighbour,
        so the response stays on its branch); ``both``: up, then down (jump hysteresis).
    threads : int, optional
        Worker threads (default: one per core). The GIL is released while they work.
    param2, values2 : optional
        A second key and its values: a grid, ``values`` varying fastest.
    mesh_periods, transient_periods : int, optional
        Kept window and transient of every point in mesh periods at its own speed.
    section, period_tol, max_period
        As for :func:`run`.
    **overrides
        Case keys for every point, as for :func:`run`.

    Returns
    -------
    SweepResult
        ``result.points`` (``points.csv``: one row per point; ``dte_p2p`` [m], ``regime``,
        ``period``, …) and ``result.poincare``; ``result.to_pandas()``.

    Ctrl-C stops the sweep (points in flight finish) and raises ``KeyboardInterrupt``.
    """
    vals = [float(v) for v in np.asarray(values, dtype=float).ravel()]
    vals2 = None if values2 is None else [float(v) for v in np.asarray(values2, dtype=float).ravel()]
    raw = _geardyn.sweep(
        _as_case(case),
        param,
        vals,
        direction,
        threads,
        param2,
        vals2,
        mesh_periods,
        transient_periods,
        section,
        period_tol,
        max_period,
        overrides or None,
    )
    return SweepResult(raw, param)


def modes(case: Union[Case, PathOrText]) -> dict:
    """Natural frequencies and mode shapes of the case linearised about its static state.

    Returns ``geardyn modes --json`` as a dict: ``modes`` is a list with, per mode,
    ``frequency_hz`` [Hz], ``rigid_body``, ``mesh_energy_fraction``,
    ``dte_participation_m_per_sqrt_kg`` and the mass-normalised ``shape`` keyed by degree of
    freedom; ``units`` states the unit of every key.
    """
    return json.loads(_geardyn.modes(_as_case(case)))


def stiffness(
    case: Union[Case, PathOrText], samples: int = 720, mesh: Optional[str] = None
) -> dict:
    """Mesh stiffness over one mesh cycle (``geardyn stiffness``).

    Returns ``stiffness.csv`` as ``{column: array}``: ``mesh_fraction`` (0 … 1 over one mesh
    period, ``samples`` + 1 points) and ``k_total`` [N/m]; for a pair-format case with the energy
    model also each tooth pair's stiffness and its compliance parts [N/m] (NaN out of contact).
    A drivetrain-format case needs ``mesh``, the name of one of its meshes (``"stage.rp1"``):
    its stiffness as the integrator sees it (``geardyn stiffness --mesh``).
    """
    return _geardyn.stiffness(_as_case(case), samples, mesh)


class SteResult:
    """The loaded static transmission error of a tooth-pair mesh (``geardyn ste``).

    Attributes
    ----------
    mesh_position : numpy.ndarray
        Mesh positions u [mesh cycles], ``samples_per_cycle`` per cycle over the hunting-tooth
        period (``ste.csv``'s ``mesh_position``).
    pinion_angle_deg : numpy.ndarray
        The pinion's turn from u = 0 [deg].
    ste : numpy.ndarray
        The STE δ(u) [m]: the deflection along the line of action that carries the static
        mesh force, separations that the load does not close included.
    pairs_in_contact : numpy.ndarray
        Tooth pairs touching at each position (uint8).
    mesh_order, pinion_order, amplitude : numpy.ndarray
        ``ste_spectrum.csv``: the one-sided amplitude spectrum [m] against the harmonic of the
        mesh frequency and of the pinion's rotation (exact bins over the whole period).
    summary : dict
        ``ste.json``; its numbers also as attributes: ``force`` [N], ``period_mesh_cycles``,
        ``samples_per_cycle``, ``mean`` and ``p2p`` [m], ``mesh_harmonics`` (the amplitudes
        of the mesh harmonics 1 … 5 [m]).
    """

    def __init__(self, raw: Mapping[str, Any]):
        self.mesh_position: np.ndarray = raw["mesh_position"]
        self.pinion_angle_deg: np.ndarray = raw["pinion_angle_deg"]
        self.ste: np.ndarray = raw["ste"]
        self.pairs_in_contact: np.ndarray = raw["pairs_in_contact"]
        self.mesh_order: np.ndarray = raw["mesh_order"]
        self.pinion_order: np.ndarray = raw["pinion_order"]
        self.amplitude: np.ndarray = raw["amplitude"]
        self.summary: dict = json.loads(raw["summary_json"])
        self.force: float = self.summary["force"]
        self.period_mesh_cycles: int = self.summary["period_mesh_cycles"]
        self.samples_per_cycle: int = self.summary["samples_per_cycle"]
        self.mean: float = self.summary["ste"]["mean"]
        self.p2p: float = self.summary["ste"]["p2p"]
        self.mesh_harmonics: np.ndarray = np.asarray(self.summary["mesh_harmonics"], dtype=float)

    def to_pandas(self):
        """``ste.csv`` as a ``pandas.DataFrame`` (needs pandas)."""
        return _frame(
            {
                "mesh_position": self.mesh_position,
                "pinion_angle_deg": self.pinion_angle_deg,
                "ste": self.ste,
                "pairs_in_contact": self.pairs_in_contact,
            }
        )

    def spectrum_to_pandas(self):
        """``ste_spectrum.csv`` as a ``pandas.DataFrame`` (needs pandas)."""
        return _frame(
            {
                "mesh_order": self.mesh_order,
                "pinion_order": self.pinion_order,
                "amplitude": self.amplitude,
            }
        )

    def __repr__(self) -> str:
        return (
            f"<geardyn.SteResult: F = {self.force:.6g} N over {self.period_mesh_cycles} mesh "
            f"cycles, STE p2p {self.p2p:.6g} m, 1st mesh harmonic {self.mesh_harmonics[0]:.6g} m>"
        )


def ste(
    case: Union[Case, PathOrText],
    samples: int = 64,
    set: Optional[Mapping[str, Any]] = None,
    mesh: Optional[str] = None,
) -> Union[SteResult, dict]:
    """Loaded static transmission error of a case's energy meshes (``geardyn ste``), to the last bit.

    A pair-format case needs ``mesh.model = "energy"``; its tooth pairs (with the tip relief and
    pitch deviations the case sets) are turned quasi-statically under the mesh force T1/r_b1
    over the hunting-tooth period lcm(z1, z2) mesh cycles (docs/model.md §4c). A
    drivetrain-format case gets the STE of each external mesh ``[meshes.NAME]`` with
    ``model = "energy"`` (or of ``mesh`` alone) under its force in the drivetrain's static state
    (the static load path of its motors and loads), over its own hunting-tooth period; the
    "pinion" is the mesh's driver (``geardyn ste``'s ``ste.NAME.*`` files).

    Parameters
    ----------
    case : Case or str or path-like
        A :class:`Case`, or a path / TOML text for :func:`load_case`.
    samples : int
        Samples per mesh cycle, 8 … 100000 (``--samples``).
    set : dict, optional
        Overrides by dotted key (``--set``), ``{"pinion.accuracy_grade": 6}``.
    mesh : str, optional
        Only this mesh of a drivetrain-format case (``--mesh NAME``); it must have the energy
        model. Not for a pair-format case.

    Returns
    -------
    SteResult, or dict of str to SteResult
        Pair-format case: one :class:`SteResult`, ``result.ste`` [m] against
        ``result.mesh_position`` [mesh cycles]; the spectrum ``result.amplitude`` [m] against
        ``result.mesh_order``; ``result.summary`` (``ste.json``). Drivetrain-format case:
        ``{NAME: SteResult}`` for each mesh computed, in the case's mesh order (``ste.NAME.csv``,
        ``ste_spectrum.NAME.csv``, ``ste.NAME.json``), even when ``mesh`` selects one.

    Raises
    ------
    CaseError
        Bad case, override, ``samples`` or ``mesh`` (the message names the key and, for
        ``mesh``, the case's meshes), a mesh without the energy model's tooth pairs
        (``mesh.model``, ``meshes.NAME.model``), or a drivetrain mesh without a static
        drive-flank load (the mesh and its force are named).
    """
    c = _as_case(case)
    raw = _geardyn.ste(c, samples, None if set is None else dict(set), mesh)
    if c.format == "pair":
        return SteResult(raw)
    return {name: SteResult(r) for name, r in raw.items()}


def paper(out: Optional[PathOrText] = None, case: Optional[Union[Case, PathOrText]] = None) -> dict:
    """Run the eccentric-gear paper study and return its numbers.

    Parameters
    ----------
    out : str or path-like, optional
        Also write its figures, CSV files, ``report.md`` and ``report.html`` into this folder.
    case : Case or str, optional
        Base case (default: the built-in paper case); the study sets the eccentricities itself.

    Returns
    -------
    dict
        The study: every run's DTE statistics, the families, the three claims with their
        verdicts (``claims[i]["verdict"]``), the scaling fit, near resonances.
    """
    base = None if case is None else _as_case(case)
    return json.loads(_geardyn.paper(None if out is None else os.fspath(out), base))


def condition_indicators(
    signal,
    sample_rate: float,
    shaft_speed: float,
    teeth: int,
    band,
    sidebands: int = 1,
) -> dict:
    """Gear condition indicators of one vibration record (condition monitoring, PHM).

    Parameters
    ----------
    signal : array-like of float
        The record (e.g. ``result["mesh_force"]`` or an acceleration), sampled at ``sample_rate``.
    sample_rate : float
        Samples per second [Hz].
    shaft_speed : float
        Speed of the monitored shaft [rev/s]; the time-synchronous average (TSA) is taken over
        the whole revolutions the record holds.
    teeth : int
        Teeth of the gear on that shaft (the mesh order).
    band : (float, float)
        Envelope demodulation band [Hz].
    sidebands : int
        Sidebands per side of each mesh harmonic removed for the difference signal.

    Returns
    -------
    dict
        ``rms``, ``kurtosis`` (3 for Gaussian noise), ``crest_factor``, ``fm0`` (TSA
        peak-to-peak over the mesh-harmonic amplitudes), ``fm4`` (kurtosis of the difference
        signal), ``na4`` (kurtosis of the residual signal), ``shaft_order_envelope`` (the
        envelope spectrum's line at the shaft frequency), ``revolutions``, ``tsa_points``.
        Definitions and references: docs/model.md, "Condition indicators".
    """
    x = [float(v) for v in np.asarray(signal, dtype=float).ravel()]
    return json.loads(
        _geardyn.condition_indicators(x, sample_rate, shaft_speed, teeth, tuple(band), sidebands)
    )
