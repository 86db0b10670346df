"""The network's time error under the weather sky over N cloud seeds (``qcsnet timing --sky
weather --weather-seeds N``).

Each seed k = 0 ... N-1 draws the clouds with ``[sky] seed + k`` (as the network level's Monte
Carlo, :mod:`qcsnet.network.weather`) and runs the whole time-error filter; the clocks' noise
and the measurement draws keep ``[timing] seed``, so the spread is the weather's. Each station's
figures are the mean over the seeds, with the sample standard deviation (None with one seed), the
minimum and the maximum of :data:`SEED_FIGURES` as ``<figure>_seeds_std``, ``_seeds_min`` and
``_seeds_max`` (the units of the figure). The run costs N time-error runs.
"""

from __future__ import annotations

from qcsnet.network.weather import _statistics

SEED_FIGURES = ("percent_within_precision", "te_rms_ns", "te_p95_ns", "te_max_ns", "longest_unsynced_h",
                "n_measurements")
SEED_STATISTICS = ("seeds_std", "seeds_min", "seeds_max")

__all__ = ["SEED_FIGURES", "SEED_STATISTICS", "weather_seed_rows"]


def weather_seed_rows(results) -> list[dict]:
    """One row per station from the :class:`~qcsnet.timing.network_time.TimingResult` of each
    seed (the same stations in each): the mean of every number (MTIE and TDEV per interval too),
    the spread of :data:`SEED_FIGURES`, and ``weather_seeds`` = N."""
    rows = []
    per_seed = [[s.as_dict() for s in r.stations] for r in results]
    for i, first in enumerate(per_seed[0]):
        row = {"station": first["station"]}
        for key, value in first.items():
            if key == "station":
                continue
            vals = [seed[i][key] for seed in per_seed]
            if isinstance(value, dict):  # MTIE / TDEV: interval -> ns (None where undefined)
                row[key] = {tau: (None if v is None else _statistics([s[tau] for s in vals])[0])
                            for tau, v in value.items()}
                continue
            mean, std, lo, hi = _statistics(vals)
            row[key] = mean
            if key in SEED_FIGURES:
                row |= {f"{key}_seeds_std": std, f"{key}_seeds_min": lo, f"{key}_seeds_max": hi}
        rows.append(row | {"weather_seeds": len(results)})
    return rows
