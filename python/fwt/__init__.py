"""fwt: Python bindings of the floating wind turbine simulator (docs/python.md).

Thin bindings over the Rust crates: ``run`` and ``check`` drive ``fwt-sim``'s library
(the same case loading, checks and runner as the ``fwt-sim run`` / ``check`` commands),
``bvp2d`` solves a 2D section with ``fwt-bvp2d``, ``ident`` identifies a state-space model
with ``fwt-ident``. Errors raise :class:`FwtError` (case-file problems :class:`CaseError`,
with ``file`` and ``key``) carrying the message ``fwt-sim`` prints after ``error:``.

>>> import fwt
>>> r = fwt.run("cases/nrel5mw_itibarge/free_decay_pitch4.toml", set={"simulation.duration": 60})
>>> r["PtfmPitch"][:3], r.units["PtfmPitch"]          # numpy array, 'deg'
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Iterator

import numpy as np

from . import _native
from ._native import CaseError, FwtError, Section

__all__ = [
    "run",
    "check",
    "bvp2d",
    "ident",
    "freq_response",
    "Results",
    "CheckSummary",
    "StateSpaceModel",
    "Section",
    "FwtError",
    "CaseError",
    "__version__",
]

__version__ = _native.__version__



class Results(Mapping):
    """The outputs of a run: OpenFAST channel name -> numpy array (``Time`` first).

    ``results["PtfmPitch"]`` is the channel's time series in its OpenFAST unit
    (``results.units["PtfmPitch"] == "deg"``), ``results.channels`` the names in file order,
    ``results.to_dataframe()`` a pandas DataFrame indexed by ``Time``. ``summary`` is the line
    ``fwt-sim run`` prints, ``files`` the files written (empty without ``out=``).
    """

    def __init__(self, raw: dict[str, Any]):
        names = ["Time"] + list(raw["channels"])
        data = np.vstack([raw["time"][np.newaxis, :], raw["data"]])
        data.setflags(write=False)
        self._data = data
        self._index = {name: k for k, name in enumerate(names)}
        self.channels: list[str] = names
        self.units: dict[str, str] = dict(zip(names, ["s"] + list(raw["units"])))
        self.groups: dict[str, str] = dict(zip(names, ["time"] + list(raw["groups"])))
        self.summary: str = raw["summary"]
        # What reading the case reported besides errors: for an OpenFAST deck the options it
        # approximated and those it ignored, one line each (the CLI prints them on stderr).
        self.notes: list[str] = list(raw["notes"])
        self.files: list[str] = list(raw["files"])
        self.simulated_time: float = raw["simulated_time"]
        self.wall_time: float = raw["wall_time"]

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self._data[self._index[name]]
        except KeyError:
            raise KeyError(
                f"no channel `{name}` in the results ({len(self.channels)} channels: "
                f"{', '.join(self.channels[:8])}{', ...' if len(self.channels) > 8 else ''})"
            ) from None

    def __iter__(self) -> Iterator[str]:
        return iter(self.channels)

    def __len__(self) -> int:
        return len(self.channels)

    @property
    def time(self) -> np.ndarray:
        """The output times (s), the same as ``self["Time"]``."""
        return self._data[0]

    def to_dataframe(self):
        """A pandas DataFrame, one column per channel, indexed by ``Time`` (pandas is imported here)."""
        import pandas as pd

        df = pd.DataFrame(self._data[1:].T.copy(), columns=self.channels[1:])
        df.index = pd.Index(self._data[0].copy(), name="Time")
        df.attrs["units"] = dict(self.units)
        return df

    def __repr__(self) -> str:
        return f"<fwt.Results: {len(self.channels)} channels x {self._data.shape[1]} times>"


@dataclass(frozen=True)
class CheckSummary:
    """What :func:`check` reports for a valid case (``str()`` is the line of ``fwt-sim check``)."""

    case: str
    duration: float
    dt: float
    channels: list[str]
    units: dict[str, str]
    line: str = field(repr=False)

    def __str__(self) -> str:
        return self.line


@dataclass(frozen=True)
class StateSpaceModel:
    """An identified model ``dx/dt = A x + B u(t + time_advance)``, ``y = C x + D u(t + time_advance)``.

    ``entry_errors[i, j]`` is the normalised fit error of entry (i, j) over the metric band,
    ``poles`` the eigenvalues of A.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    time_advance: float
    poles: np.ndarray
    pruned_poles: np.ndarray
    unstable_poles: np.ndarray
    singular_values: np.ndarray
    entry_errors: np.ndarray
    entry_errors_all: np.ndarray

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    def freq_response(self, omega) -> np.ndarray:
        """``C (iωI − A)⁻¹ B + D`` at ``omega`` (rad/s), shape (frequencies, outputs, inputs)."""
        return freq_response(self.A, self.B, self.C, self.D, omega)


def _path(case) -> str:
    return os.fspath(case)


def run(case, set: dict[str, Any] | None = None, out=None, progress: bool = False) -> Results:
    """Runs a case file, as ``fwt-sim run CASE [--set key=value ...]``.

    ``set`` maps dotted keys to values (``{"simulation.duration": 60, "initial.pitch": "4 deg"}``),
    each applied as ``--set key=value``. Without ``out`` nothing is written (the results stay in
    memory); with ``out=DIR`` the case's files (``DIR/<stem>.out`` ...) are written as by the CLI.
    Raises :class:`CaseError` / :class:`FwtError` with the CLI's message.
    """
    raw = _native.run(_path(case), set, None if out is None else _path(out), progress)
    return Results(raw)


def check(case, set: dict[str, Any] | None = None) -> CheckSummary:
    """Validates a case without running it, as ``fwt-sim check`` (builds the model, reads the
    whole hydrodynamic database). Returns a :class:`CheckSummary`, raises on a problem."""
    raw = _native.check(_path(case), set)
    units = dict(zip(raw["channels"], raw["units"]))
    return CheckSummary(
        case=raw["case"],
        duration=raw["duration"],
        dt=raw["dt"],
        channels=list(raw["channels"]),
        units=units,
        line=raw["line"],
    )


def bvp2d(
    section: Section,
    pose,
    omega,
    depth: float,
    method: str = "bem",
    rho: float = 1025.0,
    g: float = 9.81,
    settings: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """2D linear wave-body coefficients of ``section`` at ``pose = (xi1 m, xi3 m, xi5 deg)``.

    ``omega`` (rad/s) is a sequence of frequencies; ``method`` is ``"bem"`` or ``"analytical"``,
    ``settings`` the keys of the ``[bem]`` / ``[analytical]`` table of a bvp2d case (defaults of
    ``fwt_bvp2d``'s ``BemSettings`` / ``StepSettings``). Returns a dict of arrays per unit length,
    DoFs (1, 3, 5) = (surge, heave, pitch) about the reference point: ``omega`` (n,),
    ``wavenumber`` (n,), ``added_mass`` (n, 3, 3), ``damping`` (n, 3, 3), ``excitation`` (n, 3)
    complex (per unit wave amplitude), ``excitation_haskind`` (n, 3) and ``hydrostatics``.
    """
    omega = [float(w) for w in np.atleast_1d(np.asarray(omega, dtype=float))]
    return _native.bvp2d(section, tuple(float(p) for p in pose), omega, float(depth), method, rho, g, settings)


def ident(omega, frf, order: int, **options) -> StateSpaceModel:
    """Identifies a state-space model from a frequency response (fwt-ident's pipeline:
    scaling, weighted N4SID, stability and pruning, refit, output-error refinement).

    ``omega`` (n,) in rad/s, increasing; ``frf`` complex, shape (n, outputs, inputs) or (n,) for
    one input and output; ``order`` the N4SID order before pruning. Options (the keys of an
    ``fwt-sim ident`` case): ``kf``, ``ku`` (output/input scaling, default ones),
    ``weight_above`` + ``high_frequency_weight``, ``spike_factor`` + ``spike_weight``,
    ``unstable`` ("reflect"/"remove"), ``prune_min_damping``, ``prune_min_frequency``,
    ``prune_floor_damping``, ``time_advance`` (s), ``estimate_d``, ``refit_sweeps`` (2),
    ``refine_iterations`` (50), ``enforce_passivity``, ``metric_band`` ((0, inf) rad/s).
    """
    omega = np.ascontiguousarray(omega, dtype=np.float64)
    frf = np.asarray(frf, dtype=np.complex128)
    if frf.ndim == 1:
        frf = frf[:, np.newaxis, np.newaxis]
    raw = _native.ident(omega, np.ascontiguousarray(frf), int(order), **options)
    return StateSpaceModel(**raw)


def freq_response(A, B, C, D, omega) -> np.ndarray:
    """``C (iωI − A)⁻¹ B + D`` at ``omega`` (rad/s), shape (frequencies, outputs, inputs)."""
    as2d = lambda m: np.ascontiguousarray(np.atleast_2d(np.asarray(m, dtype=np.float64)))
    omega = [float(w) for w in np.atleast_1d(np.asarray(omega, dtype=float))]
    return _native.freq_response(as2d(A), as2d(B), as2d(C), as2d(D), omega)
