"""Scenario files: read TOML (with CLI overrides), validate, write TOML back, and turn
pydantic's errors into one line naming the field, the value and what is allowed."""

from __future__ import annotations

import re
from pathlib import Path

from pydantic import BaseModel, ValidationError

from qcsnet.errors import InputError
from qcsnet.scenario.schema import NetworkScenario
from qcsnet.tomlfile import read_toml  # the one TOML reader (size, depth and value limits)

_UNION_BRANCHES = {"str", "int", "float", "bool", "list", "dict"}  # pydantic's names of union members
# Keys an earlier qcsnet read, refused with the place their value has now (dotted key -> new key and unit)
MOVED_KEYS = {
    "acquisition.acquisition_ms": "acquisition.acquisition_s, in s (0.25 s = 250 ms)",
    "acquisition.detector_efficiency": "acquisition.efficiency",
    "hardware.zenith_transmittance": "channel.zenith_transmittance (the atmosphere is the channel's)",
    "hardware.elevation_mask_deg": "channel.elevation_mask_deg (the mask is the channel's)",
    "channel.model": "channel.atmosphere (the model 'plane-parallel' is now 'paper')",
}
_TYPE_ERRORS = {"string_type", "model_type", "dict_type", "list_type", "model_attributes_type"}


def _field_path(loc) -> str:
    """The dotted key of an error, without pydantic's union-member and validator labels."""
    return ".".join(str(x) for x in loc if isinstance(x, int) or (x not in _UNION_BRANCHES and "[" not in x))


def _shown_value(v) -> str | None:
    """The value given, as the message shows it: None for a whole table (the message names
    the key that failed), long values shortened so the error stays one readable line."""
    if isinstance(v, (dict, BaseModel)) or (isinstance(v, list) and any(isinstance(x, (dict, list)) for x in v)):
        return None
    text = repr(v)
    return text if len(text) <= 80 else text[:77] + "..."


def _message(e) -> str:
    msg = e["msg"].removeprefix("Value error, ")
    for key in ("gt", "ge", "lt", "le"):  # 1e+12, not 1000000000000
        limit = (e.get("ctx") or {}).get(key)
        if isinstance(limit, (int, float)) and not isinstance(limit, bool) and abs(limit) >= 1e5:
            msg = msg.replace(str(limit), f"{limit:g}")
    return msg


def format_validation_error(exc: ValidationError) -> str:
    """One line for all of pydantic's errors: the dotted field, the value given and what is allowed.

    For a union (a station as a code string or as a table) only the member that matched the
    input's shape reports, so the user reads why their table is wrong, not that it is not
    a string. A whole table's value is never printed (the message names the key).
    """
    errors = exc.errors()
    paths = [_field_path(e["loc"]) for e in errors]
    specific = {p for p, e in zip(paths, errors, strict=True) if e["type"] not in _TYPE_ERRORS}

    def superseded(loc):
        return any(p == loc or p.startswith(loc + ".") or not loc for p in specific)

    parts = []
    for loc, e in zip(paths, errors, strict=True):
        if e["type"] in _TYPE_ERRORS and specific and superseded(loc):
            continue
        msg = _message(e)
        shown = _shown_value(e.get("input")) if "input" in e and e["type"] != "missing" else None
        if e["type"] == "extra_forbidden" and loc in MOVED_KEYS:
            parts.append(f"{loc}: this key has moved; give {MOVED_KEYS[loc]}")
        elif e["type"] == "extra_forbidden":
            parts.append(f"{loc}: unknown key (allowed keys are listed by `qcsnet network --print-config`)")
        elif e["type"] == "value_error" and isinstance(e.get("input"), (dict, BaseModel)):
            # a whole table failed its core object's check; the message names the key
            parts.append(f"{loc}.{msg}" if loc and re.match(r"\w+ = ", msg) else f"{loc}: {msg}" if loc else msg)
        elif shown is not None:
            parts.append(f"{loc} = {shown}: {msg}")
        else:
            parts.append(f"{loc}: {msg}" if loc else msg)
    return "; ".join(dict.fromkeys(parts))


def validate_scenario(data: dict) -> NetworkScenario:
    """A scenario from a dict (a TOML file's tables), or a one-line InputError."""
    try:
        return NetworkScenario(**data)
    except ValidationError as exc:
        raise InputError(format_validation_error(exc)) from None


def load_scenario(path: str | Path | None, overrides: dict | None = None) -> NetworkScenario:
    """Read a TOML scenario (or the defaults), apply CLI overrides, validate."""
    data = read_toml(path) if path is not None else {}
    for k, v in (overrides or {}).items():
        if isinstance(v, dict) and isinstance(data.get(k), dict):
            base = data[k]
            if k == "sky" and v.get("model", "weather") != "weather":  # --sky other than weather: no clouds
                base = {key: value for key, value in base.items() if key not in _WEATHER_KEYS}
            data[k] = {**base, **v}  # a CLI flag changes one key of a table
        elif v is not None:
            data[k] = v
            data.pop(_REPLACES.get(k), None)  # --stations FILE.csv replaces the file's stations list, and back
    return validate_scenario(data)


_REPLACES = {"stations": "stations_csv", "stations_csv": "stations"}  # one station source at a time
_WEATHER_KEYS = ("clear_fraction", "cloud_correlation_km", "weather_seeds")  # [sky] keys of the weather sky alone
_TOML_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}


def _toml_string(text: str) -> str:
    """A TOML basic string: quotes, backslashes and control characters escaped (U+0000-U+001F
    and U+007F, which TOML forbids raw), everything else as UTF-8 (JSON's surrogate-pair
    escapes are not valid TOML)."""
    out = []
    for ch in text:
        if ch in _TOML_ESCAPES:
            out.append(_TOML_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        elif 0xD800 <= ord(ch) <= 0xDFFF:
            raise InputError(f"{text!r} cannot be written as TOML: it is not valid Unicode text")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return _toml_string(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_toml_string(str(k))} = {_toml_value(x)}" for k, x in v.items()) + " }"
    return repr(v)


def to_toml(model: BaseModel) -> str:
    """Write a model as TOML (scalars and lists first, then one table per sub-model).

    A :class:`NetworkScenario` is written as the run it describes, complete and nothing more:
    the keys its constellation form ignores are left out (a Walker string's orbits and
    tilts), and the tilt design's ``tilt_deg`` is written out when the paper's default
    stands for it (as a comment where the default repeats a tilt, which a file may not).
    Reading the text back gives the same run.
    """
    lines, tables = [], []
    for k, v in _toml_items(model):
        if k is None:
            lines.append(v)
        elif isinstance(v, dict):
            tables.append((k, v))
        else:
            lines.append(f"{k} = {_toml_value(v)}")
    for name, t in tables:
        lines.append(f"\n[{name}]")
        lines.extend(f"{k} = {_toml_value(v)}" for k, v in t.items())
    return "\n".join(lines) + "\n"


def _toml_items(model: BaseModel):
    """(key, value) of what :func:`to_toml` writes, in field order; a ``(None, comment)`` pair
    for a comment line."""
    d = model.model_dump(exclude_none=True)
    if not isinstance(model, NetworkScenario):
        yield from d.items()
        return
    ignored = set(model.ignored_keys())
    for k in type(model).model_fields:
        if k in ignored or (k == "stations" and model.stations_csv is not None):
            continue
        if k == "tilt_deg" and model.tilt_deg is None and model.walker is None and model.planes is None:
            tilts = model.tilts_deg()
            if len(set(tilts)) == len(tilts) or len(tilts) == 1:
                yield k, tilts
            else:  # the paper's alternating default for more than two orbits repeats a tilt
                yield None, (f"# tilt_deg: not given, so the paper's alternating +50/-50 deg "
                             f"({', '.join(f'{t:g}' for t in tilts)}; planes of one tilt coincide)")
        elif k in d:
            yield k, d[k]
