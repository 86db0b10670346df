"""The memory budget: every large array is sized before it is allocated.

A computation that would allocate more than the budget is refused with one line giving
the estimate and the budget (:class:`MemoryBudgetError`, an :class:`~qcsnet.errors.InputError`,
so the CLI exits 2). The budget is, in order of precedence: :func:`set_max_memory` (the
CLI's ``--max-memory``), the environment variable ``QCSNET_MAX_MEMORY``, or
:data:`DEFAULT_FRACTION` of the memory available when first asked (``MemAvailable`` of
``/proc/meminfo``; physical memory where that is missing).

Sizes are written as ``"4GiB"``, ``"500MB"``, ``"2e9"`` (bytes) or ``"50%"`` (of the
available memory).
"""

from __future__ import annotations

import math
import os
import re

from qcsnet.errors import InputError

ENV_VAR = "QCSNET_MAX_MEMORY"
DEFAULT_FRACTION = 0.5  # of the available memory
FALLBACK_AVAILABLE_BYTES = 4 * 2**30  # when the system does not say
MIN_BUDGET_BYTES = 2**20  # 1 MiB: nothing useful runs below this

_UNITS = {"": 1, "b": 1, "k": 1e3, "kb": 1e3, "m": 1e6, "mb": 1e6, "g": 1e9, "gb": 1e9, "t": 1e12, "tb": 1e12,
          "kib": 2**10, "mib": 2**20, "gib": 2**30, "tib": 2**40}
_SIZE = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([A-Za-z%]*)\s*$")
_STATE: dict = {"override": None}


class MemoryBudgetError(InputError):
    """A computation would need more memory than the budget allows."""


def available_bytes() -> int:
    """Memory the system can give this process now [bytes] (``MemAvailable``)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return FALLBACK_AVAILABLE_BYTES


def parse_size(text: str, field: str = "max_memory") -> int:
    """``"4GiB"``, ``"500MB"``, ``"2e9"`` or ``"50%"`` -> bytes, with a one-line error."""
    m = _SIZE.match(str(text))
    unit = m.group(2).lower() if m else None
    if m is None or (unit not in _UNITS and unit != "%"):
        raise InputError(f"{field} = {text!r} is not a size; give bytes with a unit, e.g. 4GiB, 500MB, 2e9, "
                         "or a percentage of the available memory, e.g. 50%")
    value = float(m.group(1))
    if unit == "%":
        if not 0 < value <= 100:
            raise InputError(f"{field} = {text!r} is not allowed; a percentage must be in (0, 100]")
        nbytes = value / 100 * available_bytes()
    else:
        nbytes = value * _UNITS[unit]
    if not math.isfinite(nbytes):
        raise InputError(f"{field} = {text!r} is not allowed; the budget must be finite")
    if nbytes < MIN_BUDGET_BYTES:
        raise InputError(f"{field} = {text!r} is not allowed; the budget must be at least 1MiB")
    return int(nbytes)


def set_max_memory(text: str | None) -> None:
    """Set (or, with None, clear) the budget for this process, as ``--max-memory`` does."""
    _STATE["override"] = None if text is None else parse_size(text)


def max_memory_bytes() -> int:
    """The budget [bytes]: the override, ``QCSNET_MAX_MEMORY``, or a fraction of what is available."""
    if _STATE["override"] is not None:
        return _STATE["override"]
    env = os.environ.get(ENV_VAR, "").strip()
    if env:
        return parse_size(env, ENV_VAR)
    return int(DEFAULT_FRACTION * available_bytes())


def format_bytes(nbytes: float) -> str:
    """A size as people read it: ``"1.5 GiB"``."""
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if abs(nbytes) >= size:
            return f"{nbytes / size:.3g} {unit}"
    return f"{nbytes:.0f} B"


def check_allocation(what: str, nbytes: float, hint: str = "") -> None:
    """Refuse, before allocating, a computation estimated at ``nbytes`` above the budget.

    Parameters
    ----------
    what : str
        What would be allocated, as the user would name it (``"the time grid (1e12 samples)"``).
    nbytes : float
        Estimated peak size [bytes]; may be inf (an unbounded request).
    hint : str
        What to change instead (``"use a larger --step-s"``), appended to the message.
    """
    budget = max_memory_bytes()
    if not nbytes <= budget:  # also catches nan
        size = "an unbounded amount" if nbytes != nbytes or nbytes == float("inf") else \
            f"an estimated {format_bytes(nbytes)}"
        tail = f"; {hint}" if hint else ""
        raise MemoryBudgetError(f"{what} would need {size}, above the memory budget of {format_bytes(budget)} "
                                f"(raise it with --max-memory or {ENV_VAR}){tail}")
