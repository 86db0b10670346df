"""Join the levels: the cut-off ebit rate R_c at which an estimator meets a success target."""

from __future__ import annotations

from dataclasses import replace

from .photons import AcquisitionSettings
from .static import static_row


def find_threshold(settings: AcquisitionSettings, success=0.99, precision_ns=1.0, method="fft-emulated",
                   trials=100, seed=0, lo_db=20.0, hi_db=70.0, tol_db=0.25, progress=False, **options):
    """Highest link loss (lowest ebit rate) at which ``success`` of trials land within precision.

    Bisection on the link loss, assuming success falls monotonically with loss;
    ``options`` go to :func:`~qcsnet.static.static_row` (e.g. ``round_trip_tol_ps``).

    Returns
    -------
    dict
        ``link_loss_db``, ``ebit_rate_hz`` (the cut-off R_c), ``success_pct`` there.
    """
    if not 0 < success <= 1:
        raise ValueError(f"success = {success!r} is outside the allowed range (0, 1]")
    if not precision_ns > 0:
        raise ValueError(f"precision_ns = {precision_ns!r} is not allowed; it must be > 0")
    def ok(loss):
        row = static_row(replace(settings, link_loss_db=loss), trials=trials, method=method, seed=seed,
                         offset_per="trial", progress=progress, success_ps=precision_ns * 1e3, **options)
        return row["success_pct"] >= 100 * success, row

    good_ok, good_row = ok(lo_db)
    if not good_ok:
        raise ValueError(f"even {lo_db} dB of link loss misses the {100 * success:g}% success target")
    lo, hi = lo_db, hi_db
    while hi - lo > tol_db:
        mid = 0.5 * (lo + hi)
        m_ok, m_row = ok(mid)
        if m_ok:
            lo, good_row = mid, m_row
        else:
            hi = mid
    s = replace(settings, link_loss_db=lo)
    return {"link_loss_db": lo, "ebit_rate_hz": s.ebit_rate_hz, "success_pct": good_row["success_pct"],
            "method": method}


def cutoff_rate_for_network(source_rate_hz=1e7, method="fft-emulated", trials=50, options=None, **settings):
    """R_c [ebits/s] for ``qcsnet network --rc auto``: 99% of offsets within 1 ns."""
    s = AcquisitionSettings(source_rate_hz=source_rate_hz, **settings)
    return find_threshold(s, 0.99, 1.0, method=method, trials=trials, **(options or {}))["ebit_rate_hz"]
