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

from .constants import SPEED_OF_LIGHT_M_S

FWHM_PER_SIGMA = 2.0 * math.sqrt(2.0 * math.log(2.0))  # 2.3548


@dataclass(frozen=True)
class AcquisitionSettings:
    """One acquisition; defaults are the paper's static tables (Sec. IV B).

    Parameters
    ----------
    link_loss_db : float
        Link loss in each direction [dB] (excluding detectors).
    link_loss_ba_db : float or None
        Bob -> Alice loss if different [dB].
    local_loss_db : float
        Loss between a source and its own local detector [dB]; 0.
    source_rate_hz : float
        Pair rate of each source, 1e7 /s.
    efficiency : float
        Detector efficiency, each of the four detectors, 0.5.
    dark_hz : float
        Dark-count rate per detector, 1000 /s.
    jitter_fwhm_ps : float
        Gaussian timing jitter of each detection, FWHM [ps]; 0 or 100 in the paper.
    resolution_ps : int
        Timestamp resolution [ps]; 50.
    acquisition_s : float
        Acquisition time [s]; 0.25.
    drift : float
        Fractional frequency error of each clock (both); 3e-10.
    relative_drift : float
        Extra fractional frequency error of Bob's clock relative to Alice's; 0.
    delay_ps : float
        One-way propagation delay at t = 0 [ps]; 0 (static, co-located in the paper).
    velocity_m_s : float
        Constant range rate (both directions, reciprocal) [m/s]; 0.
    """

    link_loss_db: float = 40.0
    link_loss_ba_db: float | None = None
    local_loss_db: float = 0.0
    source_rate_hz: float = 1e7
    efficiency: float = 0.5
    dark_hz: float = 1000.0
    jitter_fwhm_ps: float = 0.0
    resolution_ps: int = 50
    acquisition_s: float = 0.25
    drift: float = 3e-10
    relative_drift: float = 0.0
    delay_ps: float = 0.0
    velocity_m_s: float = 0.0

    def __post_init__(self):
        def need(name, ok, allowed):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and ok(v)):
                raise ValueError(f"{name} = {v!r} is not allowed; it must be {allowed}")

        need("source_rate_hz", lambda v: v > 0, "> 0 pairs/s")
        need("acquisition_s", lambda v: v > 0, "> 0 s")
        need("efficiency", lambda v: 0 < v <= 1, "in (0, 1]")
        need("dark_hz", lambda v: v >= 0, ">= 0 /s")
        need("jitter_fwhm_ps", lambda v: v >= 0, ">= 0 ps")
        need("resolution_ps", lambda v: v >= 1 and float(v).is_integer(), "an integer >= 1 ps")
        need("link_loss_db", lambda v: v >= 0, ">= 0 dB")
        need("local_loss_db", lambda v: v >= 0, ">= 0 dB")
        need("drift", lambda v: abs(v) < 1e-3, "|drift| < 1e-3")
        need("relative_drift", lambda v: abs(v) < 1e-3, "|relative_drift| < 1e-3")

    @property
    def jitter_sigma_ps(self) -> float:
        return self.jitter_fwhm_ps / FWHM_PER_SIGMA

    def transmittance(self, direction="ab") -> float:
        loss = self.link_loss_db if direction == "ab" or self.link_loss_ba_db is None else self.link_loss_ba_db
        return 10.0 ** (-loss / 10.0)

    @property
    def ebit_rate_hz(self) -> float:
        """Mean coincidence (ebit) rate per direction: source x link x both detectors."""
        return self.source_rate_hz * self.transmittance() * 10 ** (-self.local_loss_db / 10) * self.efficiency**2


@dataclass
class TwoWayStreams:
    """Four timestamp streams of one acquisition, int64 ps, sorted, each on its owner's clock."""

    alice_local: np.ndarray
    alice_remote: np.ndarray
    bob_local: np.ndarray
    bob_remote: np.ndarray
    offset_ps: float
    settings: AcquisitionSettings


def _one_direction(s: AcquisitionSettings, direction, rng):
    """True emission-side and far-side detection times [ps, float] of one source's pairs."""
    T_ps = s.acquisition_s * 1e12
    n_pairs_mean = s.source_rate_hz * s.acquisition_s
    p_local = s.efficiency * 10 ** (-s.local_loss_db / 10)
    p_remote = s.efficiency * s.transmittance(direction)
    n_both = rng.poisson(n_pairs_mean * p_local * p_remote)
    n_local = rng.poisson(n_pairs_mean * p_local * (1 - p_remote))
    n_remote = rng.poisson(n_pairs_mean * (1 - p_local) * p_remote)
    both = rng.uniform(0, T_ps, n_both)
    local = np.concatenate([both, rng.uniform(0, T_ps, n_local)])
    remote_birth = np.concatenate([both, rng.uniform(0, T_ps, n_remote)])
    delay = s.delay_ps + s.velocity_m_s / SPEED_OF_LIGHT_M_S * remote_birth
    return local, remote_birth + delay


def _read(true_ps, s, rng, clock_drift, clock_offset_ps):
    """Add darks and jitter, apply the clock, floor to the resolution, sort -> int64 ps."""
    T_ps = s.acquisition_s * 1e12
    darks = rng.uniform(0, T_ps, rng.poisson(s.dark_hz * s.acquisition_s))
    t = np.concatenate([true_ps, darks])
    if s.jitter_fwhm_ps > 0:
        t = t + rng.normal(0.0, s.jitter_sigma_ps, t.size)
    reading = t * (1.0 + clock_drift) + clock_offset_ps
    res = int(s.resolution_ps)
    out = (np.floor(reading / res) * res).astype(np.int64)
    out.sort()
    return out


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
        offset_ps = rng.uniform(0.0, 1e6)
    a_local, b_remote = _one_direction(settings, "ab", rng)
    b_local, a_remote = _one_direction(settings, "ba", rng)
    ya = settings.drift
    yb = settings.drift + settings.relative_drift
    return TwoWayStreams(
        alice_local=_read(a_local, settings, rng, ya, 0.0),
        alice_remote=_read(a_remote, settings, rng, ya, 0.0),
        bob_local=_read(b_local, settings, rng, yb, offset_ps),
        bob_remote=_read(b_remote, settings, rng, yb, offset_ps),
        offset_ps=float(offset_ps),
        settings=settings,
    )
