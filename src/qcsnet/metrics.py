"""Figures of merit of a station pair and STK-style access/revisit statistics.

Edge convention for gaps: the span is treated as the whole world, so the time before the
first access and after the last one count as gaps (a pair that never connects has one gap
equal to the whole span, reported as infinite). This is the conservative reading a clock
designer needs: a station must hold time across those intervals too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .link import loss_db
from .traces import sync_trace

LOSS_AVERAGES = ("mean_db", "mean_rate")


def runs(mask: np.ndarray):
    """Start indices and lengths of the runs of True in a 1-D boolean array."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    d = np.diff(m.astype(np.int8))
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1)
    return starts, ends - starts


@dataclass(frozen=True)
class AccessStatistics:
    """STK-style access statistics of a boolean coverage trace.

    Attributes
    ----------
    percent_connected : float
        Percent of samples covered.
    n_accesses : int
        Number of distinct access intervals.
    longest_gap_s, mean_gap_s : float
        Longest and mean coverage gap [s], edges counted (module docstring); inf / inf when
        never covered, nan mean gap when never uncovered.
    mean_access_s : float
        Mean access duration [s].
    """

    percent_connected: float
    n_accesses: int
    longest_gap_s: float
    mean_gap_s: float
    mean_access_s: float


def access_statistics(connected: np.ndarray, step_s: float) -> AccessStatistics:
    """Access and revisit statistics of a sampled coverage trace (each sample = step_s)."""
    connected = np.asarray(connected, dtype=bool)
    n = connected.size
    starts, lengths = runs(connected)
    if len(starts) == 0:
        return AccessStatistics(0.0, 0, np.inf, np.inf, 0.0)
    _, gaps = runs(~connected)
    gap_s = gaps * step_s
    return AccessStatistics(
        percent_connected=100.0 * connected.sum() / n,
        n_accesses=len(starts),
        longest_gap_s=float(gap_s.max()) if len(gap_s) else 0.0,
        mean_gap_s=float(gap_s.mean()) if len(gap_s) else float("nan"),
        mean_access_s=float(lengths.mean() * step_s),
    )


def mean_loss_db(rate_hz: np.ndarray, source_rate_hz: float, how: str = "mean_db") -> float:
    """Average loss of a set of rates [dB]: mean of the dB values, or dB of the mean rate."""
    rate_hz = np.asarray(rate_hz, dtype=float)
    if rate_hz.size == 0:
        return float("inf")
    if how == "mean_db":
        return float(np.mean(loss_db(rate_hz, source_rate_hz)))
    if how == "mean_rate":
        return float(loss_db(rate_hz.mean(), source_rate_hz))
    raise ValueError(f"loss_average = {how!r}; allowed are {', '.join(LOSS_AVERAGES)}")


def pair_figures(uplink, downlink, a, b, rc_hz, window, step_s, source_rate_hz, how="mean_db"):
    """Figures of merit of the station pair (a, b).

    Parameters
    ----------
    uplink, downlink : ndarray, shape (S, G, T)
        Connection traces [1/s].
    a, b : int
        Station indices.
    rc_hz, window : float, int
        Cut-off rate and hold-over half-width in samples.

    Returns
    -------
    dict
        ``uplink_loss_db_gs1/2``, ``downlink_loss_db_gs1/2`` (averaged while each station's
        sync trace is non-zero, over the satellite it uses); ``percent_connected``,
        ``longest_gap_h``, ``mean_gap_h``, ``n_accesses`` of GS1's sync trace.

    Notes
    -----
    The paper defines the connection time fraction per ground station ("the fraction of
    time a satellite is connected to the ground station"); its pair tables report GS1's.
    Of the readings tried (GS1, either station, both at once, the mean of the two) GS1's
    matches the contiguous-US table best (docs/design.md).
    """
    out = {}
    synced = []
    for tag, (s, o) in (("gs1", (a, b)), ("gs2", (b, a))):
        rate, sat = sync_trace(uplink[:, s, :], uplink[:, o, :], rc_hz, window)
        on = sat >= 0
        synced.append(on)
        down = downlink[sat[on], s, np.flatnonzero(on)]
        out[f"uplink_loss_db_{tag}"] = mean_loss_db(rate[on], source_rate_hz, how)
        out[f"downlink_loss_db_{tag}"] = mean_loss_db(down, source_rate_hz, how)
    acc = access_statistics(synced[0], step_s)
    out["percent_connected"] = acc.percent_connected
    out["longest_gap_h"] = acc.longest_gap_s / 3600.0
    out["mean_gap_h"] = acc.mean_gap_s / 3600.0
    out["n_accesses"] = acc.n_accesses
    return out
