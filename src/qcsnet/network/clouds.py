"""Clouds over each station: seeded clear/cloudy processes, by month, optionally correlated.

An optical link through a cloud carries nothing, so under ``[sky] model = "weather"`` every
link of a station is cut while its sky is cloudy (:func:`cloud_mask`). Each station has a clear
fraction p (``clear_fraction``: one number, or 12 by calendar month, January first, of each
sample's UTC date counted from ``[sky] start_utc``) and a mean cloudy spell T_c
(``cloud_spell_h``). Without ``clear_fraction`` the stations take the shipped climatology
(:mod:`qcsnet.network.cloud_climatology`, :func:`climatology_clear_fractions`): NOAA's monthly
percent of possible sunshine at the 15 U.S. cities of ``data/cities.csv`` it covers, and
everywhere else ITU-R P.840-7's annual probability of cloud liquid water, p = 1 - P_clw/100 (an
upper bound: cirrus is not counted). Two processes (:class:`CloudModel`):

Independent stations (``cloud_correlation_km`` not given): a continuous-time two-state Markov
chain, cloudy to clear at rate mu = 1/T_c, clear to cloudy at rate lambda = mu (1 - p)/p, so
the mean clear spell is T_c p/(1 - p) and the spells are exponential (the simplest model with the
two numbers a site climatology gives; e.g. the site-diversity studies of optical ground-station
networks, Polnik et al., EPJ Quantum Technol. 7, 3 (2020), use cloud-fraction statistics per
site). It is sampled exactly on the time grid: over a step dt the chain leaves clear with
probability (1 - p)(1 - exp(-(lambda + mu) dt)) and leaves cloudy with probability
p (1 - exp(-(lambda + mu) dt)) (the two-state chain's transition matrix, with the p of the step's
month), starting from the stationary distribution; it is drawn by its run lengths (a state is
kept a geometric number of steps), which is the same chain at a draw per spell, not per step.

Correlated stations (``cloud_correlation_km`` = L >= 0 km): a Gaussian copula, the
clipped-Gaussian construction of space-time rain and cloud fields (Bell, J. Geophys. Res. 92,
9631 (1987); for cloud attenuation fields, Lyras et al., IEEE Trans. Antennas Propag. 65, 319
(2017)). Each station g has a latent stationary standard Gaussian process z_g: white noise
correlated between stations as exp(-d/L), d the great-circle distance (positive definite on the
sphere: Gneiting, Bernoulli 19, 1327 (2013)), smoothed in time by a Gaussian kernel of width w_g
(:func:`gaussian_kernel`; smooth paths, so the spells do not depend on the time step, as a
clipped AR(1) process's would: it flickers at every crossing). The sky is clear where
z_g < c = Phi^-1(p), so each station keeps its clear fraction exactly. The width is chosen so
that the mean cloudy spell is T_c on the grid: with rho the correlation of neighbouring samples,
a clear-to-cloudy step has probability P(z(k-1) < c <= z(k)) = p - Phi_2(c, c; rho) = 2 T(c, a),
a = sqrt((1 - rho)/(1 + rho)) (Owen, Ann. Math. Stat. 27, 1075 (1956): Phi_2(h, h; rho) = Phi(h)
- 2 T(h, a)), so the mean cloudy spell is (1 - p) dt / (2 T(c, a)) and the mean clear spell
p dt / (2 T(c, a)) (their ratio p/(1 - p), as the chain's): :func:`latent_rho` solves for rho,
:func:`kernel_width` for the width with that neighbour correlation. Two stations with the same
p and T_c have latent correlation exactly exp(-d/L); their clear indicators are less correlated
(for p = 1/2, (2/pi) arcsin(exp(-d/L)): Sheppard's relation) but fall with distance the same way,
and L -> 0 makes the stations independent. Monthly fractions: each month's samples are
thresholded at that month's c on a latent process of that month's width (a switch at a month's
edge may add one spell end). The spells are not exponential here, only their means are the
chain's.

Seeds: draw k of a Monte Carlo over weather seeds uses ``numpy.random.default_rng(seed + k)``,
so a run of N seeds contains the one-seed runs of seeds seed ... seed + N - 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qcsnet.bounds import check_number
from qcsnet.constants import EARTH_RADIUS_M
from qcsnet.errors import InputError
from qcsnet.network.cloud_climatology import (  # the climatology's names, importable from here too
    CLIMATOLOGY_MATCH_DEG,
    CLIMATOLOGY_SOURCES,
    SOURCE_ITU,
    SOURCE_NOAA,
    clear_fraction_map,
    climatology_clear_fractions,
    climatology_table,
    station_climatology,
)

MAX_CLOUD_SPELL_H = 10_000.0  # a mean cloudy spell of more than a year is not weather
DEFAULT_CLOUD_SPELL_H = 24.0  # a day: within the "hours to days" of cloud spells (issue 18)
MONTHS = 12
MAX_CLOUD_CORRELATION_KM = 40_075.0  # the equator's length: beyond it every station is one weather
_BISECTION_STEPS = 200  # bisection of log a: far past double precision
MAX_KERNEL_WIDTH = 125_000.0  # samples: a kernel of at most 1e6 samples (8 MB) per latent process


def check_clouds(clear_fraction, cloud_spell_h, correlation_km=None) -> None:
    """One-line InputErrors unless the clouds' keys are allowed.

    ``clear_fraction``: one number in [0, 1], or a list with one entry per station, each a number
    in [0, 1] or a list of 12 monthly numbers in [0, 1]; ``cloud_spell_h`` in (0, 10,000] h;
    ``correlation_km`` None or in [0, 40,075] km.
    """
    listed = isinstance(clear_fraction, (list, tuple))
    entries = list(clear_fraction) if listed else [clear_fraction]
    if listed and not entries:
        raise InputError("clear_fraction = [] is not allowed; give one number in [0, 1], or one entry per station")
    for i, entry in enumerate(entries):
        name = f"clear_fraction[{i}]" if listed else "clear_fraction"
        if isinstance(entry, (list, tuple)):
            if len(entry) != MONTHS:
                raise InputError(f"{name} has {len(entry)} values; a station's monthly clear fractions are {MONTHS} "
                                 "(January to December), or give one number")
            for m, p in enumerate(entry):
                _check_fraction(f"{name}[{m}]", p)
        else:
            _check_fraction(name, entry)
    check_number("cloud_spell_h", cloud_spell_h, 0.0, MAX_CLOUD_SPELL_H, lo_open=True, unit="h")
    check_number("cloud_correlation_km", correlation_km, 0.0, MAX_CLOUD_CORRELATION_KM, unit="km", optional=True)


def _check_fraction(name, p) -> None:
    if isinstance(p, bool) or not isinstance(p, (int, float, np.integer, np.floating)):
        raise InputError(f"{name} = {p!r} is not allowed; it must be a number in [0, 1] (or a list of {MONTHS})")
    check_number(name, float(p), 0.0, 1.0)


def monthly_clear_fractions(clear_fraction, n_stations: int) -> np.ndarray:
    """Each station's clear fraction in each calendar month, shape (G, 12).

    One number is every station's in every month; a list has one entry per station (a number,
    or 12 monthly numbers)."""
    check_clouds(clear_fraction, DEFAULT_CLOUD_SPELL_H)
    if not isinstance(clear_fraction, (list, tuple)):
        return np.full((n_stations, MONTHS), float(clear_fraction))
    if len(clear_fraction) != n_stations:
        raise InputError(f"clear_fraction has {len(clear_fraction)} entries for {n_stations} stations; give one "
                         "number for all stations, or one per station (a number or 12 monthly numbers each)")
    return np.array([np.full(MONTHS, float(e)) if not isinstance(e, (list, tuple)) else np.asarray(e, float)
                     for e in clear_fraction])


def sample_months(t_s, start_utc=None) -> np.ndarray:
    """Calendar month (0 = January ... 11) of each sample's UTC date, t_s [s] after ``start_utc``
    (ISO 8601; None: the sky's default epoch)."""
    from qcsnet.network.sky import sky_epoch

    start = np.datetime64(sky_epoch(start_utc).utc.replace(tzinfo=None), "ms")
    when = start + np.round(np.asarray(t_s, dtype=float) * 1e3).astype("timedelta64[ms]")
    return (when.astype("datetime64[M]").astype(np.int64) % MONTHS).astype(np.intp)


def station_distances_m(stations) -> np.ndarray:
    """Great-circle distances between stations on the mean sphere [m], shape (G, G)."""
    lat = np.radians([s.lat_deg for s in stations])
    lon = np.radians([s.lon_deg for s in stations])
    dlat = lat[:, None] - lat[None, :]
    dlon = lon[:, None] - lon[None, :]
    h = np.sin(dlat / 2) ** 2 + np.cos(lat[:, None]) * np.cos(lat[None, :]) * np.sin(dlon / 2) ** 2
    return 2 * EARTH_RADIUS_M * np.arcsin(np.sqrt(np.clip(h, 0.0, 1.0)))


def _per_sample(clear_fraction, n_samples: int) -> np.ndarray:
    """Clear fractions as (G, T): one per station (G,) held over time, or already (G, T);
    a one-line InputError at the first outside [0, 1]."""
    p = np.asarray(clear_fraction, dtype=float)
    p = p.reshape(1, 1) if p.ndim == 0 else (p[:, None] if p.ndim == 1 else p)
    bad = ~((p >= 0) & (p <= 1))
    if bad.any():
        check_number("clear_fraction", float(p[bad][0]), 0.0, 1.0)
    return np.broadcast_to(p, (p.shape[0], n_samples))


def cloudy_series(clear_fraction, cloud_spell_h: float, t_s, rng) -> np.ndarray:
    """Cloudy (True) or clear at each time of each independent station (the Markov chain).

    Parameters
    ----------
    clear_fraction : float or array_like, shape (G,) or (G, T)
        Stationary fraction of clear time p of each station (at each sample: by month).
    cloud_spell_h : float
        Mean cloudy spell T_c [h].
    t_s : array_like, shape (T,)
        An even time grid [s].
    rng : numpy.random.Generator or sequence of them
        The draws; N generators give N independent series, shape (N, G, T).

    Returns
    -------
    ndarray of bool, shape (G, T) (or (N, G, T))
    """
    rngs = list(rng) if isinstance(rng, (list, tuple)) else [rng]
    check_number("cloud_spell_h", cloud_spell_h, 0.0, MAX_CLOUD_SPELL_H, lo_open=True, unit="h")
    t = np.asarray(t_s, dtype=float)
    p = _per_sample(clear_fraction, t.size)
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    mu = 1.0 / (cloud_spell_h * 3600.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = np.where(p > 0, mu * (1 - p) / np.where(p > 0, p, 1.0), np.inf)
    decay = np.where(np.isfinite(lam), 1.0 - np.exp(-(lam + mu) * dt), 1.0)
    leave = np.stack([(1 - p) * decay, p * decay])  # (2, G, T): leave clear, leave cloudy, at each step
    out = np.empty((len(rngs), p.shape[0], t.size), dtype=bool)
    for i, r in enumerate(rngs):
        for g in range(p.shape[0]):
            out[i, g] = _chain(r, p[g], leave[:, g])
    return out if isinstance(rng, (list, tuple)) else out[0]


def _chain(rng, p, leave) -> np.ndarray:
    """One station's two-state chain on the grid, drawn by its run lengths: from the stationary
    start, a state is kept for Geometric(q) - 1 more steps, q the probability of leaving it in one
    step, then left; piece by piece where q changes with the month (the chain is memoryless)."""
    n = p.size
    out = np.empty(n, dtype=bool)
    state = bool(rng.random() >= p[0])  # cloudy with probability 1 - p
    out[0] = state
    edges = np.concatenate([[1], np.flatnonzero(np.diff(p)) + 1, [n]])
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        pos = a
        while pos < b:
            q = float(leave[int(state), pos])
            stays = b - pos if q <= 0 else min(b - pos, int(rng.geometric(min(q, 1.0))) - 1)
            out[pos:pos + stays] = state
            pos += stays
            if pos < b:
                state = not state
                out[pos] = state
                pos += 1
    return out


def _owens_t_parameter(p, target):
    """a > 0 with 2 T(Phi^-1(p), a) = target (element-wise; bisection on log a)."""
    from scipy.special import ndtri, owens_t

    c = ndtri(p)
    lo, hi = np.full(p.shape, -60.0), np.full(p.shape, 20.0)
    for _ in range(_BISECTION_STEPS):
        mid = (lo + hi) / 2
        low = 2 * owens_t(c, np.exp(mid)) < target
        lo, hi = np.where(low, mid, lo), np.where(low, hi, mid)
        if np.all(hi - lo < 1e-13):
            break
    return np.exp((lo + hi) / 2)


def latent_rho(clear_fraction, cloud_spell_h: float, step_s: float) -> np.ndarray:
    """Correlation rho of the latent Gaussian's neighbouring samples that gives the mean cloudy
    spell ``cloud_spell_h`` [h] at clear fraction p and step ``step_s`` [s] (element-wise; 0 where
    p is 0 or 1, or where white noise already switches less often than asked).

    Raises a one-line InputError where the spell is too short for the step: white noise (rho = 0)
    switches most often, with a mean cloudy spell dt/p."""
    p = np.asarray(clear_fraction, dtype=float)
    target = (1 - p) * step_s / (cloud_spell_h * 3600.0)  # P(clear -> cloudy) per step
    inner = (p > 0) & (p < 1)
    if np.any(inner & (target > p * (1 - p) * (1 + 1e-12))):
        shortest = float(np.max(np.where(inner, step_s / np.where(inner, p, 1.0), 0.0))) / 3600.0
        raise InputError(f"cloud_spell_h = {cloud_spell_h:g} is not allowed with cloud_correlation_km at step_s = "
                         f"{step_s:g} s; the correlated clouds need a mean cloudy spell of at least {shortest:.3g} h "
                         "here (step_s / clear_fraction; a longer spell or a shorter step)")
    target = np.minimum(target, p * (1 - p))
    a = np.ones_like(p)
    if np.any(inner):
        a[inner] = _owens_t_parameter(p[inner], target[inner])
    return np.where(inner, (1 - a**2) / (1 + a**2), 0.0)


def gaussian_kernel(width: float) -> np.ndarray:
    """A Gaussian kernel of standard deviation ``width`` [samples], truncated at 4 widths (at least
    one sample each side) and scaled to unit sum of squares (white noise through it keeps unit
    variance)."""
    half = max(1, int(np.ceil(4 * width)))
    x = np.arange(-half, half + 1, dtype=float)
    w = np.exp(-0.5 * (x / max(width, 1e-6)) ** 2)
    return w / np.sqrt(np.sum(w * w))


def lag_one_correlation(width: float) -> float:
    """Correlation between neighbouring samples of white noise through :func:`gaussian_kernel`."""
    w = gaussian_kernel(width)
    return float(np.sum(w[:-1] * w[1:]))  # not BLAS: its threads cost more than this small product


def kernel_width(rho: float) -> float:
    """The :func:`gaussian_kernel` width [samples] whose lag-one correlation is ``rho`` in [0, 1)
    (0 for rho <= 0: white noise). Bisection on log width around the continuous kernel's
    1/(2 sqrt(-ln rho)) (two Gaussians of width w convolve to width w sqrt 2).

    Raises a one-line InputError where the kernel would pass :data:`MAX_KERNEL_WIDTH` samples
    (a mean spell of months at a step of seconds)."""
    if rho <= 0:
        return 0.0
    guess = 1.0 / (2.0 * np.sqrt(-np.log(rho)))
    if guess > MAX_KERNEL_WIDTH:
        raise InputError(f"cloud_spell_h is too long for the step with cloud_correlation_km: the latent process "
                         f"would need a {guess:,.0f}-sample kernel (at most {MAX_KERNEL_WIDTH:,.0f}); give a longer "
                         "step_s, a shorter cloud_spell_h, or leave cloud_correlation_km out (independent chains)")
    lo, hi = np.log(max(guess, 0.05) / 4.0), np.log(max(guess, 0.05) * 4.0)
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if lag_one_correlation(np.exp(mid)) < rho else (lo, mid)
        if hi - lo < 1e-12:
            break
    return float(np.exp((lo + hi) / 2))


def correlated_cloudy_series(clear_fraction, cloud_spell_h: float, t_s, distances_m, correlation_km: float,
                             rng) -> np.ndarray:
    """Cloudy (True) or clear at each time of each station, correlated with distance (the
    Gaussian copula of the module notes).

    Parameters
    ----------
    clear_fraction : array_like, shape (G,) or (G, T)
        Clear fraction p of each station (at each sample: by month).
    cloud_spell_h : float
        Mean cloudy spell T_c [h].
    t_s : array_like, shape (T,)
        An even time grid [s].
    distances_m : array_like, shape (G, G)
        Distances between the stations [m] (:func:`station_distances_m`).
    correlation_km : float
        E-folding length L of the correlation exp(-d/L) [km]; 0: independent stations.
    rng : numpy.random.Generator or sequence of them
        The draws; N generators give N independent fields, shape (N, G, T).

    Returns
    -------
    ndarray of bool, shape (G, T) (or (N, G, T))
    """
    from scipy.signal import fftconvolve
    from scipy.special import ndtri

    rngs = list(rng) if isinstance(rng, (list, tuple)) else [rng]
    check_number("cloud_correlation_km", correlation_km, 0.0, MAX_CLOUD_CORRELATION_KM, unit="km")
    t = np.asarray(t_s, dtype=float)
    p = _per_sample(clear_fraction, t.size)
    g = p.shape[0]
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    d_km = np.asarray(distances_m, dtype=float) / 1e3
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        corr = np.exp(-d_km / correlation_km) if correlation_km > 0 else np.zeros((g, g))
    corr = np.where(np.eye(g, dtype=bool), 1.0, np.where(np.isfinite(corr), corr, 0.0))
    w, v = np.linalg.eigh(corr)  # a square root that also takes co-located stations (singular)
    root = v * np.sqrt(np.clip(w, 0.0, None))
    values = np.unique(p)
    widths = dict(zip(values.tolist(), (kernel_width(r) for r in latent_rho(values, cloud_spell_h, dt)),
                      strict=True))
    half = max(len(gaussian_kernel(wd)) for wd in widths.values()) // 2
    e = np.stack([np.einsum("ij,jt->it", root, r.standard_normal((g, t.size + 2 * half)))
                  for r in rngs])  # (N, G, T + 2 half)
    cloudy = np.empty((len(rngs), g, t.size), dtype=bool)
    for s in range(g):
        for value in np.unique(p[s]):
            at = p[s] == value
            kernel = gaussian_kernel(widths[float(value)])
            k = len(kernel) // 2
            z = fftconvolve(e[:, s, half - k:half + t.size + k], kernel[None], mode="valid", axes=-1)
            with np.errstate(divide="ignore"):
                cloudy[:, s, at] = z[:, at] >= ndtri(value)
    return cloudy if isinstance(rng, (list, tuple)) else cloudy[0]


@dataclass(frozen=True)
class CloudModel:
    """The clouds of ``[sky] model = "weather"`` (see the module notes).

    Attributes
    ----------
    clear_fraction : float or list
        One clear fraction for all stations, or one entry per station: a number, or 12 monthly
        numbers (January first), each in [0, 1].
    cloud_spell_h : float
        Mean cloudy spell [h].
    correlation_km : float or None
        E-folding length of the correlation between stations [km]; None: independent Markov
        chains.
    seed : int
        Seed of the first draw; draw k uses ``seed + k``.
    """

    clear_fraction: object
    cloud_spell_h: float = DEFAULT_CLOUD_SPELL_H
    correlation_km: float | None = None
    seed: int = 0

    def __post_init__(self):
        check_clouds(self.clear_fraction, self.cloud_spell_h, self.correlation_km)

    def cloudy(self, stations, t_s, start_utc=None, n_seeds: int | None = None, first: int = 0) -> np.ndarray:
        """Cloudy samples of each station, shape (G, T); with ``n_seeds`` = N, the N draws of
        seeds ``seed + first`` ... ``seed + first + N - 1``, shape (N, G, T)."""
        t = np.asarray(t_s, dtype=float)
        monthly = monthly_clear_fractions(self.clear_fraction, len(stations))
        p = monthly[:, sample_months(t, start_utc)] if np.ptp(monthly, axis=1).any() else monthly[:, 0]
        rngs = [np.random.default_rng(self.seed + first + k) for k in range(1 if n_seeds is None else n_seeds)]
        if self.correlation_km is None:
            out = cloudy_series(p, self.cloud_spell_h, t, rngs)
        else:
            out = correlated_cloudy_series(p, self.cloud_spell_h, t, station_distances_m(stations),
                                           self.correlation_km, rngs)
        return out[0] if n_seeds is None else out


def as_cloud_model(clouds) -> CloudModel:
    """A :class:`CloudModel` from one, or from the tuple (clear fraction(s), mean cloudy spell [h],
    seed[, correlation km])."""
    if isinstance(clouds, CloudModel):
        return clouds
    cf, spell, seed, *rest = clouds
    return CloudModel(cf, spell, rest[0] if rest else None, seed)


def cloud_mask(samples, clouds, stations=None, start_utc=None):
    """Cut every link of a station while it is cloudy: ``samples``' rates set to 0 there (in place).

    Parameters
    ----------
    samples : LinkSamples
    clouds : CloudModel or tuple
        The clouds (:func:`as_cloud_model`).
    stations : sequence of GroundStation, optional
        The samples' stations (needed for correlated clouds; else only their count is used).
    start_utc : str, optional
        The epoch of t = 0 (the calendar month of monthly fractions; None: the sky's default).

    Returns
    -------
    ndarray of bool, shape (G, T)
        The cloudy samples.
    """
    model = as_cloud_model(clouds)
    if stations is None:
        if model.correlation_km is not None:
            raise InputError("cloud_correlation_km needs the stations' places")
        stations = samples.station
    cloudy = model.cloudy(stations, samples.time_s, start_utc)
    samples.uplink_hz[:, cloudy] = 0.0
    samples.downlink_hz[:, cloudy] = 0.0
    return cloudy


__all__ = ["CLIMATOLOGY_MATCH_DEG", "CLIMATOLOGY_SOURCES", "DEFAULT_CLOUD_SPELL_H", "MAX_CLOUD_CORRELATION_KM",
           "MAX_CLOUD_SPELL_H", "MONTHS", "SOURCE_ITU", "SOURCE_NOAA", "CloudModel", "as_cloud_model", "check_clouds",
           "clear_fraction_map", "climatology_clear_fractions", "climatology_table", "cloud_mask", "cloudy_series",
           "correlated_cloudy_series", "gaussian_kernel", "kernel_width", "lag_one_correlation", "latent_rho",
           "monthly_clear_fractions", "sample_months", "station_climatology", "station_distances_m"]
