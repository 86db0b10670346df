"""Run a network scenario: constellation x stations x hardware -> traces and figures of merit.

This is the orchestration layer (pvlib's ModelChain): it holds no physics of its own.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from .constants import EARTH_ROTATION_RAD_S
from .constellation import Constellation
from .hardware import LinkHardware
from .metrics import pair_figures
from .traces import connection_rates, hold_over_samples, time_grid_s

FIGURE_COLUMNS = (
    "altitude_km", "rc_ebits_s", "tau_s", "pair",
    "uplink_loss_db_gs1", "uplink_loss_db_gs2", "downlink_loss_db_gs1", "downlink_loss_db_gs2",
    "percent_connected", "longest_gap_h",
)


@dataclass
class NetworkResult:
    """Result of :func:`run_network`.

    Attributes
    ----------
    figures : list of dict
        One row per (altitude, R_c, tau, station pair) with :data:`FIGURE_COLUMNS` plus
        ``mean_gap_h`` and ``n_accesses``; losses are inf where a pair never synchronizes.
    traces : dict
        Altitude [km] -> xarray.Dataset of the connection traces (``uplink_hz``,
        ``downlink_hz``; dims satellite, station, time).
    """

    figures: list[dict]
    traces: dict = field(default_factory=dict)


def traces_dataset(rates: dict, t_s, stations, constellation, hardware):
    """Wrap connection-trace arrays (S, G, T) as a documented xarray Dataset."""
    import xarray as xr

    _, inc, raan, _, plane = constellation.elements()
    coords = {
        "satellite": np.arange(constellation.n_satellites),
        "station": [s.name for s in stations],
        "time": np.asarray(t_s, dtype=float),
        "plane": ("satellite", plane),
        "inclination_deg": ("satellite", np.degrees(inc)),
        "raan_deg": ("satellite", np.degrees(raan)),
        "lat_deg": ("station", [s.lat_deg for s in stations]),
        "lon_deg": ("station", [s.lon_deg for s in stations]),
    }
    units = {"uplink_hz": "1/s", "downlink_hz": "1/s", "range_m": "m", "elevation_deg": "deg"}
    data = {k: (("satellite", "station", "time"), v, {"units": units[k]}) for k, v in rates.items()}
    ds = xr.Dataset(data, coords=coords)
    ds["time"].attrs.update(long_name="time since epoch", units="s")
    ds.attrs.update({f"hardware_{k}": (str(v) if isinstance(v, str) else float(v))
                     for k, v in hardware.__dict__.items()})
    return ds


def run_network(constellations: dict, stations, hardware: LinkHardware, rc_hz=(200.0, 500.0),
                tau_s=(100.0, 200.0, 500.0), duration_s=3 * 86400.0, step_s=10.0, j2=False,
                loss_average="mean_db", rotation_rad_s=EARTH_ROTATION_RAD_S, keep_traces=True):
    """Connection traces and figures of merit for every (constellation, R_c, tau, pair).

    Parameters
    ----------
    constellations : dict
        Altitude label [km] -> :class:`~qcsnet.constellation.Constellation`.
    stations : sequence of GroundStation
        At least two.
    rc_hz, tau_s : sequence of float
        Cut-off rates [1/s] and satellite hold-over times [s].
    duration_s, step_s : float
        Simulated span and sampling step [s].

    Returns
    -------
    NetworkResult
    """
    if len(stations) < 2:
        raise ValueError(f"stations: {len(stations)} given; a pair needs at least 2")
    for rc in rc_hz:
        if not (np.isfinite(rc) and rc >= 0):
            raise ValueError(f"rc = {rc!r} is not allowed; it must be >= 0 ebits/s")
    t = time_grid_s(duration_s, step_s)
    windows = {tau: hold_over_samples(tau, step_s) for tau in tau_s}
    rows, traces = [], {}
    pairs = list(itertools.combinations(range(len(stations)), 2))
    for alt_km, constellation in constellations.items():
        rates = connection_rates(constellation, stations, hardware, t, j2=j2, rotation_rad_s=rotation_rad_s)
        if keep_traces:
            traces[alt_km] = traces_dataset(rates, t, stations, constellation, hardware)
        for rc, tau, (a, b) in itertools.product(rc_hz, tau_s, pairs):
            f = pair_figures(rates["uplink_hz"], rates["downlink_hz"], a, b, rc, windows[tau],
                             step_s, hardware.source_rate_hz, loss_average)
            rows.append({"altitude_km": alt_km, "rc_ebits_s": rc, "tau_s": tau,
                         "pair": f"{stations[a].name}/{stations[b].name}", **f})
    return NetworkResult(rows, traces)


def paper_conus_constellation(altitude_m=500e3) -> Constellation:
    """The paper's contiguous-US design: tilts +50/-50 deg, 5 satellites each."""
    return Constellation.from_tilts(altitude_m, [50.0, -50.0], 5)
