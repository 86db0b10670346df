from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
TIMESTAMPS = SHARED / "reference" / "timestamps"


@pytest.fixture
def timestamp_dir():
    if not TIMESTAMPS.is_dir():
        pytest.skip("../shared/reference/timestamps is absent (real time-tagger files)")
    return TIMESTAMPS
