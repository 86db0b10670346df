"""The memory budget (qcsnet.budget): sizes, precedence, refusal before allocation."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from qcsnet.budget import (
    ENV_VAR,
    MemoryBudgetError,
    available_bytes,
    check_allocation,
    format_bytes,
    max_memory_bytes,
    parse_size,
    set_max_memory,
)
from qcsnet.errors import InputError


@pytest.fixture(autouse=True)
def _clean(monkeypatch):
    monkeypatch.delenv(ENV_VAR, raising=False)
    set_max_memory(None)
    yield
    set_max_memory(None)


@pytest.mark.parametrize("text, nbytes", [("4GiB", 4 * 2**30), ("500MB", 500e6), ("2e9", 2e9), ("1.5 gib", 1.5 * 2**30),
                                          ("3t", 3e12), ("64MiB", 64 * 2**20)])
def test_parse_size(text, nbytes):
    assert parse_size(text) == int(nbytes)


@pytest.mark.parametrize("text", ["abc", "-1GiB", "4 GiB GiB", "", "0%", "150%", "1kb", "nan", "inf", "1e400",
                                  "1e400GiB"])
def test_bad_sizes_are_one_line_input_errors(text):
    with pytest.raises(InputError) as exc:
        parse_size(text)
    assert "\n" not in str(exc.value) and "max_memory" in str(exc.value)


def test_percentage_is_of_the_available_memory():
    assert parse_size("50%") == pytest.approx(0.5 * available_bytes(), rel=0.05)


def test_precedence_override_then_environment_then_default(monkeypatch):
    assert max_memory_bytes() == pytest.approx(0.5 * available_bytes(), rel=0.05)
    monkeypatch.setenv(ENV_VAR, "2GiB")
    assert max_memory_bytes() == 2 * 2**30
    set_max_memory("1GiB")
    assert max_memory_bytes() == 2**30
    set_max_memory(None)
    assert max_memory_bytes() == 2 * 2**30


def test_refusal_names_the_estimate_and_the_budget():
    set_max_memory("1GiB")
    check_allocation("a small array", 2**29)
    with pytest.raises(MemoryBudgetError, match=r"^the grid would need an estimated 2 GiB, above the memory "
                                                r"budget of 1 GiB .*; use a larger step$"):
        check_allocation("the grid", 2**31, "use a larger step")
    for unbounded in (float("inf"), float("nan")):
        with pytest.raises(MemoryBudgetError, match="an unbounded amount"):
            check_allocation("the grid", unbounded)


@given(st.floats(2**20, 1e18))
def test_format_bytes_round_trips_within_its_three_digits(n):
    assert parse_size(format_bytes(n).replace(" ", "")) == pytest.approx(n, rel=5e-3)
