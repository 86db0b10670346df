"""Scenario files: pydantic models of everything the CLI flags hold (extra keys forbidden).

The numeric core never imports this module; :meth:`NetworkScenario.build` turns a validated
scenario into core objects.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Literal, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from .constellation import Constellation, OrbitalPlane
from .hardware import LinkHardware
from .stations import GroundStation, parse_station


def alternating_tilts(tilt_deg: float, orbits: int) -> list[float]:
    """The paper's design of ``orbits`` planes tilted alternately +T and -T [deg]."""
    return [tilt_deg if k % 2 == 0 else -tilt_deg for k in range(int(orbits))]


class ConfigError(ValueError):
    """A scenario value is not allowed; the message is one line naming field and value."""


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class HardwareConfig(_Model):
    """Link hardware; defaults and meaning as :class:`qcsnet.hardware.LinkHardware`."""

    wavelength_nm: float = Field(810.0, gt=0)
    source_rate_hz: float = Field(1e7, gt=0)
    satellite_aperture_m: float = Field(0.10, gt=0)
    ground_aperture_m: float = Field(0.60, gt=0)
    satellite_fill_factor: float = Field(0.8, gt=0, le=1)
    ground_fill_factor: float = Field(0.8, gt=0, le=1)
    zenith_transmittance: float = Field(0.6, gt=0, le=1)
    satellite_detector_efficiency: float = Field(0.5, gt=0, le=1)
    ground_detector_efficiency: float = Field(0.5, gt=0, le=1)
    elevation_mask_deg: float = Field(10.0, ge=-90, lt=90)
    aperture_reading: Literal["radius", "diameter"] = "radius"

    def build(self) -> LinkHardware:
        d = self.model_dump()
        d["wavelength_m"] = d.pop("wavelength_nm") * 1e-9
        return LinkHardware(**d)


class AcquisitionConfig(_Model):
    """Photon-level settings from which ``rc = "auto"`` derives the cut-off rate R_c
    (the lowest ebit rate where 99% of two-way offsets land within 1 ns)."""

    jitter_fwhm_ps: float = Field(100.0, ge=0)
    resolution_ps: int = Field(50, ge=1)
    acquisition_ms: float = Field(250.0, gt=0)
    dark_hz: float = Field(1000.0, ge=0)
    detector_efficiency: float = Field(0.5, gt=0, le=1)
    drift: float = 3e-10
    estimator: Literal["fft-emulated", "fft", "best"] = "fft-emulated"
    round_trip_tol_ps: float | None = Field(1000.0, ge=0)
    trials: int = Field(50, ge=1)


class StationConfig(_Model):
    name: str
    lat_deg: float = Field(ge=-90, le=90)
    lon_deg: float = Field(ge=-180, lt=360)
    altitude_m: float = 0.0


class PlaneConfig(_Model):
    altitude_km: float = Field(gt=0)
    inclination_deg: float = Field(ge=0, le=180)
    raan_deg: float = 0.0
    phase_deg: float = 0.0
    satellites: int = Field(1, ge=1)


class NetworkScenario(_Model):
    """A network run. Constellation: ``planes`` if given, else ``walker`` ("i:t/p/f"), else
    ``orbits`` x ``sats_per_orbit`` at ``tilt_deg`` (the paper's tilts; default alternating
    +50/-50) at each of ``altitude_km``."""

    stations: list[Union[str, StationConfig]] = Field(default_factory=lambda: ["NYC", "LA", "SEA", "ATL"])
    altitude_km: list[float] = Field(default_factory=lambda: [500.0])
    orbits: int = Field(2, ge=1)
    sats_per_orbit: int = Field(5, ge=1)
    tilt_deg: list[float] | None = None
    walker: str | None = None
    planes: list[PlaneConfig] | None = None
    raan_deg: float = 0.0
    phase_deg: float = 0.0
    j2: bool = False
    tau_s: list[float] = Field(default_factory=lambda: [100.0, 200.0, 500.0])
    rc: Union[Literal["auto"], list[float]] = Field(default_factory=lambda: [200.0, 500.0])
    days: float = Field(3.0, gt=0)
    step_s: float = Field(10.0, gt=0)
    loss_average: Literal["mean_db", "mean_rate"] = "mean_db"
    hardware: HardwareConfig = Field(default_factory=HardwareConfig)
    acquisition: AcquisitionConfig = Field(default_factory=AcquisitionConfig)

    @field_validator("altitude_km")
    @classmethod
    def _altitudes(cls, v):
        if not v:
            raise ValueError("give at least one altitude")
        for a in v:
            if not a > 0:
                raise ValueError(f"{a} is not allowed; altitudes must be > 0 km")
        return v

    @field_validator("tau_s")
    @classmethod
    def _taus(cls, v):
        if not v:
            raise ValueError("give at least one hold-over time")
        for t in v:
            if not t >= 0:
                raise ValueError(f"{t} is not allowed; hold-over times must be >= 0 s")
        return v

    @field_validator("rc")
    @classmethod
    def _rcs(cls, v):
        if v == "auto":
            return v
        if not v:
            raise ValueError("give at least one cut-off rate")
        for r in v:
            if not r >= 0:
                raise ValueError(f"{r} is not allowed; cut-off rates must be >= 0 ebits/s")
        return v

    @model_validator(mode="after")
    def _tilts(self):
        if self.planes is None and self.walker is None and self.tilt_deg is not None:
            if len(self.tilt_deg) not in (1, self.orbits):
                raise ValueError(f"tilt_deg has {len(self.tilt_deg)} values for {self.orbits} orbits; "
                                 "give one per orbit (or one for all)")
        return self

    def build_stations(self) -> list[GroundStation]:
        out = []
        for s in self.stations:
            out.append(parse_station(s) if isinstance(s, str) else GroundStation(**s.model_dump()))
        names = [s.name for s in out]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise ConfigError(f"stations: {sorted(dup)} appear more than once")
        return out

    def build_constellations(self) -> dict[float, Constellation]:
        out = {}
        for alt_km in self.altitude_km:
            alt_m = alt_km * 1e3
            if self.planes:
                c = Constellation(tuple(OrbitalPlane(p.altitude_km * 1e3, p.inclination_deg, p.raan_deg,
                                                     p.phase_deg, p.satellites) for p in self.planes))
            elif self.walker:
                c = walker_from_notation(self.walker, alt_m)
            else:
                tilts = self.tilt_deg or alternating_tilts(50.0, self.orbits)
                if len(tilts) == 1 and self.orbits > 1:
                    # one tilt for all: spread the planes evenly in RAAN
                    c = Constellation(tuple(OrbitalPlane(alt_m, 90.0 - tilts[0], self.raan_deg + 360.0 * k / self.orbits,
                                                         self.phase_deg, self.sats_per_orbit)
                                            for k in range(self.orbits)))
                else:
                    c = Constellation.from_tilts(alt_m, tilts, self.sats_per_orbit, self.raan_deg, self.phase_deg)
            out[alt_km] = c
        return out


def walker_from_notation(text: str, altitude_m: float) -> Constellation:
    """Parse Walker delta notation ``"i:t/p/f"`` (inclination deg : total / planes / phasing)."""
    try:
        inc, rest = text.split(":")
        t, p, f = rest.split("/")
        return Constellation.walker(altitude_m, float(inc), int(t), int(p), int(f))
    except ValueError as exc:
        if "walker:" in str(exc):
            raise
        raise ConfigError(f"walker = {text!r} is not Walker notation; expected i:t/p/f, e.g. 53:24/3/1") from None


def format_validation_error(exc: ValidationError) -> str:
    """One line per pydantic error: the dotted field, the value given and what is allowed."""
    parts = []
    for e in exc.errors():
        loc = ".".join(str(x) for x in e["loc"] if not isinstance(x, int) or True)
        msg = e["msg"].removeprefix("Value error, ")
        if e["type"] == "extra_forbidden":
            parts.append(f"{loc}: unknown key (allowed keys are listed by `qcsnet network --print-config`)")
        elif "input" in e and e["type"] != "missing":
            parts.append(f"{loc} = {e['input']!r}: {msg}")
        else:
            parts.append(f"{loc}: {msg}")
    return "; ".join(parts)


def read_toml(path, what="scenario") -> dict:
    """A TOML file as a dict, or a one-line ConfigError naming the file."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{what} file {str(p)!r} does not exist or is not a file")
    try:
        return tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{what} file {str(p)!r} is not valid TOML: {exc}") from None


def load_scenario(path: str | Path | None, overrides: dict | None = None) -> NetworkScenario:
    """Read a TOML scenario (or the defaults), apply CLI overrides, validate."""
    data = read_toml(path) if path is not None else {}
    for k, v in (overrides or {}).items():
        if isinstance(v, dict) and isinstance(data.get(k), dict):
            data[k] = {**data[k], **v}  # a CLI flag changes one key of a table
        elif v is not None:
            data[k] = v
    try:
        return NetworkScenario(**data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc)) from None


def to_toml(model: BaseModel) -> str:
    """Write a model as TOML (scalars and lists first, then one table per sub-model)."""

    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }"
        return repr(v)

    d = model.model_dump(exclude_none=True)
    lines, tables = [], []
    for k, v in d.items():
        if isinstance(v, dict):
            tables.append((k, v))
        else:
            lines.append(f"{k} = {value(v)}")
    for name, t in tables:
        lines.append(f"\n[{name}]")
        lines.extend(f"{k} = {value(v)}" for k, v in t.items())
    return "\n".join(lines) + "\n"
