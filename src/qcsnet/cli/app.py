"""The Typer application every command registers on, and the helpers the commands share
(list parsing, JSON output). Command modules import from here, never from the package."""

from __future__ import annotations

import json
import math
import os
import warnings
from pathlib import Path
from typing import Optional

import typer

from qcsnet.budget import set_max_memory
from qcsnet.errors import InputError
from qcsnet.output.files import json_number

BUG_HINT = ("this is a bug in qcsnet, not a problem with your input; please report it with the command line "
            "(rerun with --debug or QCSNET_DEBUG=1 for the traceback)")
STATE = {"debug": False}  # set by --debug / QCSNET_DEBUG=1; read by qcsnet.cli.main

app = typer.Typer(add_completion=False, no_args_is_help=True, rich_markup_mode=None,
                  help="qcsnet: satellite networks for quantum clock synchronization.")


@app.callback()
def _root(ctx: typer.Context,
          debug: bool = typer.Option(False, "--debug", help="Show the traceback of an internal error."),
          max_memory: Optional[str] = typer.Option(
              None, "--max-memory", help="Memory budget, e.g. 4GiB, 500MB or 50% of the available memory "
              "(default: QCSNET_MAX_MEMORY, else 50% of the available memory); larger runs are refused.")):
    """qcsnet: satellite networks for quantum clock synchronization."""
    if debug or os.environ.get("QCSNET_DEBUG", "") not in ("", "0"):
        STATE["debug"] = True
    set_max_memory(max_memory)
    if not STATE["debug"]:  # for this command only: restored when it ends
        previous = warnings.showwarning
        warnings.showwarning = one_line_warning
        ctx.call_on_close(lambda: setattr(warnings, "showwarning", previous))


def one_line_warning(message, category, filename, lineno, file=None, line=None):
    """Warnings (a large run, a numerical edge) as one line on stderr, without the source line."""
    typer.echo(f"qcsnet: warning: {printable(' '.join(str(message).split()))}", err=True)


def printable(text) -> str:
    """``text`` as qcsnet prints it in messages and tables: every character that is not
    printable (control characters such as ESC or a newline, and Unicode format characters
    such as U+202E, which reverses the text after it) written as its Python escape
    (``\\x1b``, ``\\n``, ``\\u202e``), so a name from the user or a file can neither move
    the cursor, recolour the terminal nor fake a second line. Printable text is unchanged."""
    s = str(text)
    if s.isprintable():
        return s
    return "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in s)


def path_value(text) -> Path:
    """A path option's value (Typer ``parser``): refused when empty or only whitespace, which
    would otherwise mean the current folder (``Path('')`` is ``.``); click names the option."""
    if not str(text).strip():
        raise typer.BadParameter(f"{str(text)!r} is not allowed; give a file or folder name, not an empty one "
                                 "(which would mean the current folder)")
    return Path(text)


def path_option(default, *names, help: str, **kwargs):
    """A Typer option whose value is a path (:func:`path_value`)."""
    return typer.Option(default, *names, parser=path_value, metavar="<path>", help=help, **kwargs)


def path_argument(default, help: str, **kwargs):
    """A Typer argument whose value is a path (:func:`path_value`)."""
    return typer.Argument(default, parser=path_value, help=help, **kwargs)


def scenario_default(key: str) -> str:
    """The default statement of an option that overrides scenario key ``key``: "default: the
    scenario's, else <the schema's default>" (the value written as the option takes it)."""
    from qcsnet.scenario.schema import NetworkScenario

    field = NetworkScenario.model_fields[key]
    value = field.default_factory() if field.default_factory is not None else field.default
    if isinstance(value, list):
        text = ",".join(f"{v:g}" if isinstance(v, float) else str(v) for v in value)
    else:
        text = f"{value:g}" if isinstance(value, float) else str(value)
    return f"default: the scenario's, else {text}"


SKY_HELP = ("Sky: paper (dark counts only) | night | day-night (the Sun from [sky] start_utc or --date) | "
            "weather (and [sky] clear_fraction clouds, the shipped climatology where left out)")


def sky_option(note: str = "", default: str = "the scenario's [sky], else paper"):
    """The ``--sky`` option (``[sky] model``) of every command that runs a scenario's links."""
    return typer.Option(None, help=f"{SKY_HELP}{'; ' + note if note else ''} (default: {default}).")


def date_option():
    """The ``--date`` option (``[sky] start_utc``): the date of t = 0 of the scenario's orbits."""
    return typer.Option(None, help="ISO 8601 UTC date of t = 0: where the Sun stands and the clouds' calendar "
                                   "month under a sky other than paper, a label under paper ([sky] start_utc; "
                                   "default: the scenario's, else 2026-01-01T00:00Z).")


def sky_overrides(sky=None, date=None, weather_seeds=None) -> dict | None:
    """The ``[sky]`` table's overrides of ``--sky``, ``--date`` and ``--weather-seeds`` (None: none given)."""
    table = {k: v for k, v in (("model", sky), ("start_utc", date), ("weather_seeds", weather_seeds)) if v is not None}
    return table or None


MAX_LIST = 1000  # values of one comma-separated option


def parse_floats(text: Optional[str], field: str, distinct: bool = False) -> Optional[list[float]]:
    """``"1,2,3"`` -> [1.0, 2.0, 3.0] with a one-line error naming the field (finite values, at
    most MAX_LIST of them; ``distinct``: no value twice)."""
    if text is None:
        return None
    parts = text.split(",")
    if len(parts) > MAX_LIST:
        raise InputError(f"{field}: {len(parts)} values given; at most {MAX_LIST} are allowed")
    out = []
    for part in parts:
        part = part.strip()
        try:
            v = float(part)
        except ValueError:
            raise InputError(f"{field} = {part!r} is not a number; expected comma-separated numbers") from None
        if not math.isfinite(v):
            raise InputError(f"{field} = {part!r} is not allowed; it must be finite")
        out.append(v)
    if not out:
        raise InputError(f"{field}: empty list")
    if distinct and len(set(out)) != len(out):
        dup = sorted({v for v in out if out.count(v) > 1})
        raise InputError(f"{field} = {text!r} is not allowed; {', '.join(f'{v:g}' for v in dup)} given more than "
                         "once (give distinct values)")
    return out


def parse_auto(text: Optional[str], field: str):
    """Comma-separated numbers, or ``auto`` (derived by the library)."""
    if text is not None and text.strip().lower() == "auto":
        return "auto"
    if text is not None and "auto" in text.lower():
        raise InputError(f"{field} = {text!r} is not allowed; give comma-separated numbers, or auto alone")
    return parse_floats(text, field)


def parse_rc(text: Optional[str]):
    """A ``--rc`` value: comma-separated cut-off rates [ebits/s], or ``auto``."""
    return parse_auto(text, "rc")


def clean_json(v):
    """Nested dicts/lists with non-finite floats as null (JSON has no inf or nan)."""
    if isinstance(v, dict):
        return {k: clean_json(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [clean_json(x) for x in v]
    if hasattr(v, "item") and getattr(v, "ndim", None) == 0:  # a NumPy scalar (float32, int64, bool_)
        v = v.item()
    return json_number(v)


def echo_json(obj) -> None:
    """One JSON document on stdout; non-finite numbers are null (strict JSON has no NaN or Infinity)."""
    typer.echo(json.dumps(clean_json(obj), allow_nan=False))


def scenario_overrides(*, altitude_km=None, orbits=None, sats_per_orbit=None, tilt_deg=None, walker=None, tau_s=None,
                       rc=None, satellite_clock=None, stations=None, days=None, step_s=None, j2=None,
                       rc_estimator=None) -> dict:
    """The scenario keys that the options ``network`` shares with other commands set (their
    comma-separated texts parsed, None where not given), for :func:`load_scenario_with`."""
    overrides = {
        "altitude_km": parse_floats(altitude_km, "altitude_km"),
        "orbits": orbits, "sats_per_orbit": sats_per_orbit,
        "tilt_deg": parse_floats(tilt_deg, "tilt_deg"), "walker": walker,
        "tau_s": parse_auto(tau_s, "tau_s"), "rc": parse_rc(rc), "satellite_clock": satellite_clock,
        "stations": [s.strip() for s in stations.split(",")] if stations is not None else None,
        "days": days, "step_s": step_s, "j2": j2,
    }
    if rc_estimator is not None:
        overrides["acquisition"] = {"estimator": rc_estimator}
    return overrides


def load_scenario_with(scenario, overrides: dict):
    """A scenario file (None: the paper's) with ``overrides``, refusing the options that would
    be ignored: ``--rc-estimator`` without ``--rc auto`` and ``--satellite-clock`` without
    ``--tau-s auto``."""
    from qcsnet.scenario import load_scenario

    cfg = load_scenario(scenario, overrides)
    estimator = (overrides.get("acquisition") or {}).get("estimator")
    if estimator is not None and cfg.rc != "auto":
        raise InputError(f"rc_estimator = {estimator!r} is not allowed with rc = {cfg.rc}; it chooses the estimator "
                         "of --rc auto (give --rc auto, or leave --rc-estimator out)")
    clock = overrides.get("satellite_clock")
    if clock is not None and cfg.tau_s != "auto":
        raise InputError(f"satellite_clock = {clock!r} is not allowed with tau_s = {cfg.tau_s}; it sets "
                         "the hold-over of --tau-s auto (give --tau-s auto, or leave --satellite-clock out)")
    return cfg
