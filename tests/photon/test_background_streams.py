"""The photon streams with a background at the receiving detectors (a sky's light) and the
matched filter's coarse stage at the light-time lags of a pass under a bright sky."""

import math
from dataclasses import replace

import numpy as np
import pytest

from qcsnet.photon.acquisition import AcquisitionSettings
from qcsnet.photon.estimators import get_estimator
from qcsnet.photon.simulation import expected_events, simulate_streams

DELAY_PS = 1.8224e9  # the light time of a 546 km pass [ps]
OFFSET_PS = 4.2e5


def _streams(settings, seed, bg_ab=None, bg_ba=None):
    rng = np.random.default_rng(seed)
    return simulate_streams(settings, rng, (0.0, 0.0), (0.0, OFFSET_PS), lambda b: b + DELAY_PS,
                            lambda b: b + DELAY_PS, bg_ab, bg_ba)


def test_receiving_detectors_count_the_background_locals_do_not():
    """Each remote stream holds its direction's arrivals plus background x T (Poisson, 5 sigma); the
    local streams do not change; a background equal to the dark counts draws the same streams."""
    a = replace(AcquisitionSettings(), link_loss_db=30.0, link_loss_ba_db=25.0)
    base = _streams(a, 1)
    same = _streams(a, 1, a.dark_hz, a.dark_hz)
    for k in ("alice_local", "alice_remote", "bob_local", "bob_remote"):
        np.testing.assert_array_equal(getattr(base, k), getattr(same, k))
    bg_ab, bg_ba = 2e6, 5e6
    st = _streams(a, 2, bg_ab, bg_ba)
    for stream, direction, bg in ((st.bob_remote, "ab", bg_ab), (st.alice_remote, "ba", bg_ba)):
        mean = expected_events(a, direction, bg)[1]
        assert abs(stream.size - mean) < 5 * math.sqrt(mean)
        assert mean > expected_events(a, direction)[1] + 0.9 * bg * a.acquisition_s
    for stream, direction in ((st.alice_local, "ab"), (st.bob_local, "ba")):
        mean = expected_events(a, direction)[0]
        assert abs(stream.size - mean) < 5 * math.sqrt(mean)


@pytest.mark.parametrize("seed", [0, 1])
def test_coarse_stage_finds_a_light_time_lag_under_a_bright_sky(seed):
    """A prior of +-1.1 us at 1.8 ms of light time with 2e7 counts/s at the receiving detector holds
    ~1e8 pair lags, so the coarse FFT narrows it first: it must find the peak (a coarse period of twice
    the window used to fold every lag of the 0.25 s onto it, or miss a window away from zero)."""
    a = replace(AcquisitionSettings(), link_loss_db=15.4)
    st = _streams(a, seed, 2e7, 2e7)
    f = get_estimator("matched-filter")
    true = DELAY_PS + OFFSET_PS
    r = f(st.alice_local, st.bob_remote, lag_window_ps=(true - 1.1e6, true + 1.1e6), resolution_ps=a.resolution_ps,
          acquisition_s=a.acquisition_s, jitter_fwhm_ps=a.jitter_fwhm_ps, max_drift=2e-11, sorted_check=False)
    assert r.ok
    assert abs(r.lag_ps - true) < max(5 * r.lag_std_ps, 1.0)
