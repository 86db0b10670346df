"""The run every export reads: one scenario's link samples with their geometry, the cut-off
rates and hold-overs resolved, the epoch, and the satellites' states in the frames the
exchange formats name.

Frames (:mod:`qcsnet.frames`). The scenario's circular orbits live in the network frame: z
along the Earth's axis, x through Greenwich at t = 0. Rotated by the Earth's angle
omega t it is the model's Earth-fixed frame (**FIXED** in CZML; the model's axes are the
ITRF's with polar motion neglected). Rotated about z by GMST 1982 of the epoch
(:meth:`qcsnet.frames.Epoch.gmst_rad`, UT1 from the bundled IERS table) it is the true
equator and mean equinox of the epoch (**TEME**, the frame sgp4 and TLEs use; named
``TEME`` in CCSDS OEM): the model's Earth turns about a fixed axis, so its inertial frame is
TEME frozen at the epoch, where the real one drifts by precession (0.14 arcsec a day: 5 m at
7,000 km after a day) and nutation. The model's rotation rate
(``EARTH_ROTATION_RAD_S``) differs from GMST's (``GMST_RATE_RAD_S``) by 8.6e-13 rad/s, 0.5 m
a day at 7,000 km. Both are far below the spherical Earth's own approximation.
"""

from __future__ import annotations

import datetime as dt
import math
from dataclasses import dataclass

import numpy as np

from qcsnet.bounds import check_number
from qcsnet.budget import check_allocation
from qcsnet.errors import InputError
from qcsnet.frames import Epoch, eci_to_ecef
from qcsnet.links import LinkSamples
from qcsnet.network.metrics import runs
from qcsnet.network.traces import hold_over_samples, time_grid_s
from qcsnet.scenario import NetworkScenario, scenario_rc_hz, scenario_tau_s
from qcsnet.scenario.sky_samples import SkySamples, sky_samples

ORBIT_STEP_RANGE_S = (1.0, 600.0)  # sampling of the orbits in CZML and OEM [s]: 1 s to 10 min
DEFAULT_ORBIT_STEP_S = 60.0  # 1 min: Lagrange interpolation of degree 5-7 is then good to < 1 m in LEO
STATE_BYTES = 6 * 8 * 3  # one satellite state (position and velocity, float64) and its rotated copies


@dataclass(frozen=True)
class ExportRun:
    """One scenario's run as the exports read it.

    Attributes
    ----------
    cfg : NetworkScenario
        The scenario (written beside the export as ``scenario.toml``).
    samples : LinkSamples
        Every satellite-station link on the time grid, with ``range_m`` and ``elevation_deg``.
    constellation : Constellation
        The scenario's one constellation.
    stations : list of GroundStation
    link : LinkBudget
        Hardware and channel of every link.
    rc_hz, tau_s : list of float
        The cut-off rates [1/s] and hold-overs [s] (``"auto"`` resolved).
    epoch : qcsnet.frames.Epoch
        The date of t = 0.
    step_s : float
        The time step of the samples [s].
    sky : SkySamples
        The samples under the scenario's sky and the rule that judges a link
        (:mod:`qcsnet.scenario.sky_samples`); ``samples`` is ``sky.samples``.
    """

    cfg: NetworkScenario
    samples: LinkSamples
    constellation: object
    stations: list
    link: object
    rc_hz: list
    tau_s: list
    epoch: Epoch
    step_s: float
    sky: SkySamples | None = None

    @property
    def time_s(self) -> np.ndarray:
        """Sample times since the epoch [s]."""
        return self.samples.time_s

    @property
    def span_s(self) -> float:
        """End of the last sample's step: the time the samples cover [s] (sample and hold)."""
        return float(self.time_s[-1]) + self.step_s

    @property
    def sky_model(self) -> str:
        """The sky the samples are under (``[sky] model``)."""
        return "paper" if self.sky is None else self.sky.model

    def _sky(self) -> SkySamples:
        return self.sky if self.sky is not None else SkySamples("paper", self.samples, self.epoch,
                                                                background_hz=self.samples.background_up_hz)

    def visible(self) -> np.ndarray:
        """(S, G, T) True where the satellite is above the station's elevation mask (under a cloud too)."""
        return self._sky().visible()

    def connected(self, rc_hz: float) -> np.ndarray:
        """(S, G, T) True where the uplink passes the cut-off of ``rc_hz`` [1/s] at the link's
        background: the model's link (the paper's connection: the uplink's detected-pair rate
        above R_c; under another sky R_c follows the background, :mod:`qcsnet.scenario.sky_samples`)."""
        return self._sky().connected(rc_hz)

    def synced(self, rc_hz: float, tau_s: float) -> dict:
        """Station-index pair (a, b) -> (T,) True where a's sync trace for the pair is non-zero
        (:func:`~qcsnet.network.traces.sync_trace`: the figures' percent connected of GS1 = a)."""
        sky = self._sky()
        window = hold_over_samples(tau_s, self.step_s)
        return {(a, b): sky.sync_satellite(a, b, rc_hz, window) >= 0
                for a in range(len(self.stations)) for b in range(a + 1, len(self.stations))}

    def orbit_times_s(self, orbit_step_s: float) -> np.ndarray:
        """Times of the orbit samples [s]: every ``orbit_step_s`` from 0, and the span's end."""
        check_orbit_step_s(orbit_step_s)
        n = int(math.floor(self.span_s / orbit_step_s + 1e-9)) + 1
        check_allocation(f"the orbit samples ({self.constellation.n_satellites:,} satellites x {n:,} times)",
                         float(n) * self.constellation.n_satellites * STATE_BYTES,
                         "give a longer orbit_step_s or a shorter span (days)")
        t = np.arange(n) * float(orbit_step_s)
        return t if t[-1] >= self.span_s else np.append(t, self.span_s)

    def network_states(self, t_s):
        """Positions [m] and velocities [m/s] in the network frame, each (T, S, 3)."""
        from qcsnet.network.geometry import satellite_eci, satellite_eci_velocity

        elements = self.constellation.elements()[:4]
        return (satellite_eci(*elements, t_s, j2=self.cfg.j2), satellite_eci_velocity(*elements, t_s, j2=self.cfg.j2))

    def fixed_positions(self, t_s) -> np.ndarray:
        """Positions in the model's Earth-fixed frame [m], (T, S, 3): the frame of the link samples."""
        return eci_to_ecef(self.network_states(t_s)[0], np.asarray(t_s, dtype=float))

    def teme_states(self, t_s):
        """Positions [m] and velocities [m/s] in TEME of the epoch (module docstring), each (T, S, 3)."""
        pos, vel = self.network_states(t_s)
        c, s = math.cos(self.epoch.gmst_rad), math.sin(self.epoch.gmst_rad)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return pos @ rot.T, vel @ rot.T

    def utc_iso(self, t_s, digits: int = 3) -> np.ndarray:
        """ISO 8601 UTC labels of times since the epoch (``2026-01-01T00:00:10.000Z``); leap
        seconds are not inserted (the labels are the epoch plus elapsed seconds)."""
        base = np.datetime64(self.epoch.utc.astimezone(dt.UTC).replace(tzinfo=None), "ns")
        ns = np.rint(np.asarray(t_s, dtype=float) * 1e9).astype("int64")
        unit = {0: "s", 3: "ms", 6: "us"}[digits]
        return np.char.add(np.datetime_as_string(base + ns.astype("timedelta64[ns]"), unit=unit), "Z")


def check_orbit_step_s(orbit_step_s: float) -> float:
    """The orbit sampling of CZML and OEM [s], in ``ORBIT_STEP_RANGE_S`` (one-line InputError otherwise)."""
    check_number("orbit_step_s", orbit_step_s, *ORBIT_STEP_RANGE_S, unit="s", note="(1 s to 10 min)")
    return float(orbit_step_s)


def intervals(mask, time_s, step_s: float) -> list[tuple[float, float]]:
    """The runs of True of a sampled trace as [start, end) times [s], each sample holding for
    one step (``time_s[i]`` to ``time_s[j] + step_s``), as the figures count time."""
    starts, lengths = runs(np.asarray(mask, dtype=bool))
    t = np.asarray(time_s, dtype=float)
    return [(float(t[i]), float(t[i + n - 1]) + step_s) for i, n in zip(starts, lengths, strict=True)]


def prepare_export(cfg: NetworkScenario | None = None, date=None) -> ExportRun:
    """Run a scenario for export: its one constellation's link samples with geometry, under
    its sky (:mod:`qcsnet.scenario.sky_samples`).

    Parameters
    ----------
    cfg : NetworkScenario, optional
        A validated scenario (default: the paper's).
    date : str or datetime, optional
        ISO 8601 UTC date of t = 0 (default :data:`qcsnet.frames.SCENARIO_EPOCH_UTC`). Under
        the paper's sky it labels the times and places the inertial frame, not the ground
        tracks; under another it also places the Sun (it overrides ``[sky] start_utc``, which
        the written ``scenario.toml`` then holds).

    Returns
    -------
    ExportRun
    """
    cfg = cfg if cfg is not None else NetworkScenario()
    constellations = cfg.build_constellations()
    if len(constellations) != 1:
        raise InputError(f"altitude_km = {list(constellations)}: an export holds one constellation; give one "
                         "altitude (--altitude-km)")
    constellation = next(iter(constellations.values()))
    stations = cfg.build_stations()
    link = cfg.build_link()
    t = time_grid_s(cfg.days * 86400.0, cfg.step_s)
    sky = sky_samples(cfg, constellation, stations, link, t, date, with_geometry=True)
    if sky.model != "paper" and date is not None:  # the written scenario runs again under the same Sun
        cfg = cfg.model_copy(update={"sky": cfg.sky.model_copy(update={"start_utc": sky.start_utc})})
    return ExportRun(cfg, sky.samples, constellation, stations, link, scenario_rc_hz(cfg), scenario_tau_s(cfg),
                     sky.epoch, float(cfg.step_s), sky)


def as_export_run(source, date=None) -> ExportRun:
    """An :class:`ExportRun` from one, from a scenario (run now) or from None (the paper's)."""
    if isinstance(source, ExportRun):
        if date is not None:
            raise InputError(f"date = {date!r} is not allowed with an ExportRun, which holds its epoch; pass the "
                             "date to prepare_export")
        return source
    if source is None or isinstance(source, NetworkScenario):
        return prepare_export(source, date)
    raise InputError(f"source = {type(source).__name__} is not allowed; give a NetworkScenario (load_scenario), an "
                     "ExportRun (prepare_export) or None (the paper's scenario)")
