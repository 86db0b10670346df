"""Command-line interface: thin wrappers, one library call per command (no physics here)."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Optional

import typer

from .config import ConfigError, load_scenario, to_toml

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="qcsnet: satellite networks for quantum clock synchronization.")


@app.callback()
def _root():
    """qcsnet: satellite networks for quantum clock synchronization."""


class UserError(Exception):
    """Bad input: printed as one line, exit code 2."""


def parse_floats(text: Optional[str], field: str) -> Optional[list[float]]:
    """``"1,2,3"`` -> [1.0, 2.0, 3.0] with a one-line error naming the field."""
    if text is None:
        return None
    out = []
    for part in text.split(","):
        part = part.strip()
        try:
            v = float(part)
        except ValueError:
            raise UserError(f"{field} = {part!r} is not a number; expected comma-separated numbers") from None
        if not math.isfinite(v):
            raise UserError(f"{field} = {part!r} is not allowed; it must be finite")
        out.append(v)
    if not out:
        raise UserError(f"{field}: empty list")
    return out


def _fmt_loss(v):
    return "inf" if not math.isfinite(v) else f"{v:.0f}"


def _fmt_pct(v):
    return f"{v:.1f}" if v < 10 else f"{v:.0f}"


def format_network_table(rows: list[dict]) -> str:
    """The paper's table layout: one block per (altitude, R_c, tau)."""
    lines = []
    key = None
    for r in rows:
        k = (r["altitude_km"], r["rc_ebits_s"], r["tau_s"])
        if k != key:
            key = k
            lines.append("")
            lines.append(f"h = {k[0]:g} km, Rc = {k[1]:g} ebits/s, tau = {k[2]:g} s")
            lines.append(f"{'GS1/GS2':<10} {'uplink dB':>10} {'downlink dB':>12} {'% connected':>12} {'longest gap h':>14}")
        up = f"{_fmt_loss(r['uplink_loss_db_gs1'])}/{_fmt_loss(r['uplink_loss_db_gs2'])}"
        down = f"{_fmt_loss(r['downlink_loss_db_gs1'])}/{_fmt_loss(r['downlink_loss_db_gs2'])}"
        gap = "inf" if not math.isfinite(r["longest_gap_h"]) else f"{r['longest_gap_h']:.1f}"
        lines.append(f"{r['pair']:<10} {up:>10} {down:>12} {_fmt_pct(r['percent_connected']):>12} {gap:>14}")
    return "\n".join(lines).lstrip("\n")


@app.command()
def network(
    scenario: Optional[Path] = typer.Argument(None, help="TOML scenario file (see --print-config)."),
    altitude_km: Optional[str] = typer.Option(None, help="Orbit altitude(s) [km], comma-separated."),
    orbits: Optional[int] = typer.Option(None, help="Number of orbital planes."),
    sats_per_orbit: Optional[int] = typer.Option(None, help="Satellites per plane."),
    tilt_deg: Optional[str] = typer.Option(None, help="Tilt of each plane to Earth's axis [deg] (0 = polar)."),
    walker: Optional[str] = typer.Option(None, help="Walker delta i:t/p/f instead of tilts."),
    tau_s: Optional[str] = typer.Option(None, help="Satellite hold-over time(s) [s]."),
    rc: Optional[str] = typer.Option(None, help="Cut-off rate(s) [ebits/s], or 'auto' (from the photon level)."),
    rc_estimator: Optional[str] = typer.Option(None, help="With --rc auto: fft-emulated | fft | best."),
    stations: Optional[str] = typer.Option(None, help="Stations: codes or NAME:LAT:LON, comma-separated."),
    days: Optional[float] = typer.Option(None, help="Simulated span [days]."),
    step_s: Optional[float] = typer.Option(None, help="Time step [s]."),
    j2: Optional[bool] = typer.Option(None, "--j2/--no-j2", help="Secular J2 drift of the orbits."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON array of figure rows."),
    out: Optional[Path] = typer.Option(None, help="Write traces (netCDF) and figures (CSV, netCDF) here."),
    print_config: bool = typer.Option(False, "--print-config", help="Print the scenario as TOML and exit."),
):
    """Connection and sync traces and figures of merit of a constellation (paper's Table II)."""
    from .network_cli import run_network_command

    overrides = {
        "altitude_km": parse_floats(altitude_km, "altitude_km"),
        "orbits": orbits, "sats_per_orbit": sats_per_orbit,
        "tilt_deg": parse_floats(tilt_deg, "tilt_deg"), "walker": walker,
        "tau_s": parse_floats(tau_s, "tau_s"),
        "rc": ("auto" if rc is not None and rc.strip() == "auto" else parse_floats(rc, "rc")),
        "stations": [s.strip() for s in stations.split(",")] if stations is not None else None,
        "days": days, "step_s": step_s, "j2": j2,
    }
    if rc_estimator is not None:
        overrides["acquisition"] = {"estimator": rc_estimator}
    cfg = load_scenario(scenario, overrides)
    if print_config:
        typer.echo(to_toml(cfg), nl=False)
        return
    run_network_command(cfg, as_json=as_json, out=out)


def _register():
    from . import photon_cli, study_cli, sweep_cli  # noqa: F401  (register their commands)


def main(argv=None) -> int:
    """Entry point: run the CLI; bad input -> one line on stderr and exit code 2.

    Typer's click layer (vendored or not, by version) is handled by duck typing: usage
    errors carry ``format_message`` and exit code 2, exits carry ``exit_code``.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    _register()
    try:
        rv = app(args=args, prog_name="qcsnet", standalone_mode=False)
        if isinstance(rv, int) and not isinstance(rv, bool):
            return rv  # a command's typer.Exit(code), returned by click without standalone mode
    except (UserError, ConfigError, ValueError, KeyError, FileNotFoundError, OSError) as exc:
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc)
        typer.echo(f"qcsnet: error: {msg}", err=True)
        return 2
    except KeyboardInterrupt:
        typer.echo("qcsnet: interrupted; finished results are saved", err=True)
        return 130
    except Exception as exc:  # click/typer control flow
        kind = type(exc).__name__
        if kind == "NoArgsIsHelpError":
            ctx = getattr(exc, "ctx", None)
            typer.echo(ctx.get_help() if ctx is not None else str(exc))
            return 0
        if hasattr(exc, "format_message"):
            typer.echo(f"qcsnet: error: {exc.format_message()}", err=True)
            return 2
        if kind == "Abort":
            typer.echo("qcsnet: interrupted", err=True)
            return 130
        if hasattr(exc, "exit_code"):
            return int(exc.exit_code)
        raise
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
