"""Monte Carlo of photon timestamps for one two-way QCS acquisition (paper Sec. IV B).

Sign convention. ``offset_ps`` (delta) is Bob's clock reading minus Alice's at the same
instant, so that the protocol's equations hold as written: a pair born at Alice gives
t' - t = dt_AB + delta, one born at Bob gives t - t' = dt_BA - delta, hence
delta = (tau_AB - tau_BA) / 2 and round trip = tau_AB + tau_BA. (The paper's prose calls
delta "t - t'"; with its own equations that reading has the opposite sign.)

Clocks: Alice reads t_A = (1 + y_A) t, Bob reads t_B = (1 + y_B) t + delta, with y the
fractional frequency error of each clock. Only the relative error y_B - y_A smears the
correlation peak. The paper's tables give one "clock fractional frequency accuracy"
(3e-10) for its clocks; its SNR column matches both clocks off by that same amount
(relative error 0: 0-jitter SNR 76 at 34 dB vs the paper's 76.8) and not a relative
error of 3e-10 (SNR 56), so that is the default reading (``drift`` sets both clocks,
``relative_drift`` adds to Bob's). Timestamps are int64 picoseconds, floored to the
resolution.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from qcsnet.budget import check_allocation
from qcsnet.constants import SPEED_OF_LIGHT_M_S
from qcsnet.photon.acquisition import AcquisitionSettings
from qcsnet.photon.counts import OFFSET_PRIOR_PS, direction_counts, local_probability, remote_probability


@dataclass
class TwoWayStreams:
    """Four timestamp streams of one acquisition, int64 ps, sorted, each on its owner's clock."""

    alice_local: np.ndarray
    alice_remote: np.ndarray
    bob_local: np.ndarray
    bob_remote: np.ndarray
    offset_ps: float
    settings: AcquisitionSettings


def _background_ticks(n, T_ps, clock, res, rng):
    """Clock readings [int64 ps] of ``n`` uniform events on [0, T_ps), already sorted.

    Uniform order statistics from normalised exponential gaps, scaled straight to clock
    ticks in place (this is the bulk of each local stream).
    """
    if n == 0:
        return np.empty(0, dtype=np.int64)
    drift, offset_ps = clock
    c = np.cumsum(rng.standard_exponential(n + 1))
    total = c[-1]
    c = c[:-1]
    c *= T_ps * (1.0 + drift) / (res * total)
    c += offset_ps / res
    np.floor(c, out=c)
    out = c.astype(np.int64)
    out *= res
    return out


def _ticks(true_ps, clock_drift, clock_offset_ps, res):
    """Clock reading of true times, floored to the resolution -> int64 ps (order kept)."""
    reading = true_ps * (1.0 + clock_drift) + clock_offset_ps
    return np.floor(reading / res).astype(np.int64) * res


def _link_loss_db(s: AcquisitionSettings, direction) -> float:
    """Link loss of ``direction`` ("ab" or "ba") [dB]."""
    return s.link_loss_db if direction == "ab" or s.link_loss_ba_db is None else s.link_loss_ba_db


def _jittered(t, s, rng):
    if s.jitter_fwhm_ps > 0 and t.size:
        return t + rng.normal(0.0, s.jitter_sigma_ps, t.size)
    return t


def static_arrival(s: AcquisitionSettings):
    """Arrival time [ps] of photons born at ``birth`` [ps] on the static link: a fixed delay
    and a constant range rate (``delay_ps``, ``velocity_m_s``)."""
    return lambda birth: birth + s.delay_ps + s.velocity_m_s / SPEED_OF_LIGHT_M_S * birth


def _one_direction(s: AcquisitionSettings, direction, rng, local_clock, remote_clock, arrival=None,
                   remote_background_hz=None):
    """Local and far-side streams [int64 ps] of one source's pairs, each on its own clock.

    Thinning: pairs seen only by the local detector, and dark counts, form a uniform
    Poisson background whose timing jitter changes nothing, so they are drawn already
    sorted (and unjittered); only the few coincident pairs and the far-side detections
    are jittered. ``local_clock`` / ``remote_clock`` are (drift, offset_ps) pairs: each
    clock reads offset + (1 + drift) t in coordinate time t [ps] from the start.
    ``arrival(birth_ps) -> arrival_ps`` maps emission to reception (coordinate time) per
    photon: :func:`static_arrival` by default, the light-time polynomial along a pass.
    ``remote_background_hz``: the receiving detector's background [1/s] (its dark counts and
    the sky's light; default ``s.dark_hz``); the local detector sees its dark counts alone.
    """
    T_ps = s.acquisition_s * 1e12
    res = int(s.resolution_ps)
    n_pairs_mean = s.source_rate_hz * s.acquisition_s
    p_local = local_probability(s)
    p_remote = remote_probability(s, _link_loss_db(s, direction))
    n_both = rng.poisson(n_pairs_mean * p_local * p_remote)
    n_background = rng.poisson(n_pairs_mean * p_local * (1 - p_remote) + s.dark_hz * s.acquisition_s)
    n_remote = rng.poisson(n_pairs_mean * (1 - p_local) * p_remote)
    both = rng.uniform(0, T_ps, n_both)
    background = _background_ticks(n_background, T_ps, local_clock, res, rng)
    coincident = np.sort(_ticks(_jittered(both, s, rng), *local_clock, res))
    local = np.insert(background, np.searchsorted(background, coincident), coincident)
    birth = np.concatenate([both, rng.uniform(0, T_ps, n_remote)])
    arrival = (arrival or static_arrival(s))(birth)
    b_remote = s.dark_hz if remote_background_hz is None else float(remote_background_hz)
    darks = rng.uniform(0, T_ps, rng.poisson(b_remote * s.acquisition_s))
    remote = np.sort(_ticks(np.concatenate([_jittered(arrival, s, rng), darks]), *remote_clock, res))
    return local, remote


def simulate_two_way(settings: AcquisitionSettings, rng=None, offset_ps: float | None = None) -> TwoWayStreams:
    """Simulate one two-way acquisition.

    Parameters
    ----------
    settings : AcquisitionSettings
    rng : numpy.random.Generator or int or None
        Source of randomness (a seed is accepted).
    offset_ps : float, optional
        True offset delta [ps]; drawn uniformly in [0, 1e6) when not given.
    """
    rng = np.random.default_rng(rng)
    if offset_ps is None:
        offset_ps = rng.uniform(0.0, OFFSET_PRIOR_PS)
    alice_clock = (settings.drift, 0.0)
    bob_clock = (settings.drift + settings.relative_drift, offset_ps)
    return simulate_streams(settings, rng, alice_clock, bob_clock)


BYTES_PER_LOCAL_EVENT = 40  # int64 kept, float64 cumsum and its exponential draws, the insert copy
BYTES_PER_REMOTE_EVENT = 40  # float64 births, arrivals, jittered copy, int64 kept and its sort copy


def expected_events(settings: AcquisitionSettings, direction="ab", remote_background_hz=None):
    """Mean detections (local, remote) of one direction's source in one acquisition (the
    receiving detector's background ``remote_background_hz`` [1/s], default the dark counts)."""
    c = direction_counts(settings, _link_loss_db(settings, direction), remote_background_hz)
    return c.local, c.remote


def stream_bytes(settings: AcquisitionSettings, background_ab_hz=None, background_ba_hz=None) -> float:
    """Estimated peak memory of :func:`simulate_streams` [bytes]: the four kept int64 streams
    plus the temporaries of the larger direction (Poisson means plus 6 sigma); the receiving
    detectors' backgrounds as :func:`simulate_streams` takes them."""
    def hi(mean):
        return mean + 6 * math.sqrt(mean) + 16

    sizes = [tuple(hi(m) for m in expected_events(settings, d, b))
             for d, b in (("ab", background_ab_hz), ("ba", background_ba_hz))]
    kept = 8 * sum(a + b for a, b in sizes)
    work = max(BYTES_PER_LOCAL_EVENT * a + BYTES_PER_REMOTE_EVENT * b for a, b in sizes)
    return kept + work


def check_stream_memory(settings: AcquisitionSettings, background_ab_hz=None, background_ba_hz=None) -> None:
    """Refuse (:class:`~qcsnet.budget.MemoryBudgetError`) an acquisition whose four streams
    would not fit the memory budget, before any photon is drawn."""
    local, remote = expected_events(settings, "ab", background_ab_hz)
    check_allocation(f"the photon streams of one acquisition (~{local:.3g} local and {remote:.3g} remote "
                     "detections per direction)", stream_bytes(settings, background_ab_hz, background_ba_hz),
                     "lower --source-rate-hz, --dark-hz or --acquisition-ms")


def simulate_streams(settings: AcquisitionSettings, rng, alice_clock, bob_clock, arrival_ab=None,
                     arrival_ba=None, background_ab_hz=None, background_ba_hz=None) -> TwoWayStreams:
    """The four streams of one acquisition with given clocks and photon flights.

    Parameters
    ----------
    settings : AcquisitionSettings
        Rates, losses (``link_loss_db`` Alice to Bob, ``link_loss_ba_db`` back), detectors,
        jitter, resolution, acquisition time.
    rng : numpy.random.Generator
    alice_clock, bob_clock : (drift, offset_ps)
        Each clock reads offset + (1 + drift) t at coordinate time t [ps] from the start.
    arrival_ab, arrival_ba : callable, optional
        birth_ps -> arrival_ps of each direction's photons (coordinate time); by default
        the static link of ``settings``.
    background_ab_hz, background_ba_hz : float, optional
        Background at the receiving detector of each direction, Bob's for Alice's pairs and
        Alice's for Bob's [1/s] (its dark counts plus the sky's light; default
        ``settings.dark_hz``). The local detectors count their dark counts alone.

    Returns
    -------
    TwoWayStreams
        With ``offset_ps`` = Bob's reading minus Alice's at t = 0.
    """
    check_stream_memory(settings, background_ab_hz, background_ba_hz)
    offset_ps = bob_clock[1] - alice_clock[1]
    a_local, b_remote = _one_direction(settings, "ab", rng, alice_clock, bob_clock, arrival_ab, background_ab_hz)
    b_local, a_remote = _one_direction(settings, "ba", rng, bob_clock, alice_clock, arrival_ba, background_ba_hz)
    return TwoWayStreams(
        alice_local=a_local,
        alice_remote=a_remote,
        bob_local=b_local,
        bob_remote=b_remote,
        offset_ps=float(offset_ps),
        settings=settings,
    )
