"""The scenario schema: pydantic models of everything a scenario file (and the CLI's
flags) can hold, extra keys forbidden.

The tables mirror the core's parameter objects, so names, units, defaults and allowed
ranges are defined once, in the core: ``[hardware]`` is
:class:`~qcsnet.network.hardware.LinkHardware` (with the wavelength in nm) and
``[acquisition]`` is :class:`~qcsnet.photon.acquisition.AcquisitionSettings` (the
settings of one acquisition that the network's cut-off rate ``rc = "auto"`` is derived
from). Each table's values are checked by building the core object.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from qcsnet.cutoff import NETWORK_PRECISION_NS, NETWORK_TRIALS
from qcsnet.errors import InputError
from qcsnet.network.constellation import PAPER_TILT_DEG, Constellation, OrbitalPlane, alternating_tilts
from qcsnet.network.hardware import APERTURE_READINGS, PAPER_WAVELENGTH_NM, LinkHardware
from qcsnet.network.metrics import DEFAULT_LOSS_AVERAGE, LOSS_AVERAGES
from qcsnet.network.stations import GroundStation, parse_station
from qcsnet.photon.acquisition import REALISTIC_JITTER_FWHM_PS, AcquisitionSettings
from qcsnet.photon.estimators import ESTIMATOR_CHOICES, ROUND_TRIP_TOL_PS
from qcsnet.timing.clocks import PRESETS, load_clock
from qcsnet.timing.kinematics import TLEOrbit
from qcsnet.timing.network_time import DEFAULT_WARMUP_S


def _default(cls, name):
    """The default of dataclass field ``name`` (the one place it is defined)."""
    return next(f.default for f in fields(cls) if f.name == name)


def _number_list(values, what, rule, ok):
    """A non-empty list of numbers each passing ``ok``; pydantic's ValueError otherwise."""
    if not values:
        raise ValueError(f"give at least one {what}")
    for v in values:
        if not ok(v):
            raise ValueError(f"{v} is not allowed; {rule}")
    return values


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class _CoreTable(_Model):
    """A table that mirrors a core object: valid exactly when :meth:`build` succeeds, so the
    allowed ranges are the core's own (its InputError becomes a pydantic error)."""

    @model_validator(mode="after")
    def _valid(self):
        try:
            self.build()
        except InputError as exc:
            raise ValueError(str(exc)) from None
        return self

    def build(self):
        raise NotImplementedError


class HardwareConfig(_CoreTable):
    """Link hardware: the fields of :class:`~qcsnet.network.hardware.LinkHardware` (the
    wavelength in nm)."""

    wavelength_nm: float = PAPER_WAVELENGTH_NM
    source_rate_hz: float = _default(LinkHardware, "source_rate_hz")
    satellite_aperture_m: float = _default(LinkHardware, "satellite_aperture_m")
    ground_aperture_m: float = _default(LinkHardware, "ground_aperture_m")
    satellite_fill_factor: float = _default(LinkHardware, "satellite_fill_factor")
    ground_fill_factor: float = _default(LinkHardware, "ground_fill_factor")
    zenith_transmittance: float = _default(LinkHardware, "zenith_transmittance")
    satellite_detector_efficiency: float = _default(LinkHardware, "satellite_detector_efficiency")
    ground_detector_efficiency: float = _default(LinkHardware, "ground_detector_efficiency")
    elevation_mask_deg: float = _default(LinkHardware, "elevation_mask_deg")
    aperture_reading: Literal[APERTURE_READINGS] = _default(LinkHardware, "aperture_reading")

    def build(self) -> LinkHardware:
        d = self.model_dump()
        d["wavelength_m"] = d.pop("wavelength_nm") * 1e-9
        return LinkHardware(**d)


class AcquisitionConfig(_CoreTable):
    """Photon-level settings of the network's acquisitions, from which ``rc = "auto"``
    derives the cut-off rate R_c (the lowest ebit rate at which 99% of two-way offsets
    land within 1 ns). Names, units and ranges are those of
    :class:`~qcsnet.photon.acquisition.AcquisitionSettings`; the jitter defaults to the
    paper's realistic 100 ps. ``estimator``, ``round_trip_tol_ps`` and ``trials`` set the
    search (:func:`qcsnet.cutoff.find_threshold`); ``precision_ns`` is the sync precision
    both ``rc = "auto"`` and ``tau_s = "auto"`` aim at [ns]."""

    jitter_fwhm_ps: float = REALISTIC_JITTER_FWHM_PS
    resolution_ps: int = _default(AcquisitionSettings, "resolution_ps")
    acquisition_s: float = _default(AcquisitionSettings, "acquisition_s")
    dark_hz: float = _default(AcquisitionSettings, "dark_hz")
    efficiency: float = _default(AcquisitionSettings, "efficiency")
    drift: float = _default(AcquisitionSettings, "drift")
    relative_drift: float = _default(AcquisitionSettings, "relative_drift")
    local_loss_db: float = _default(AcquisitionSettings, "local_loss_db")
    estimator: Literal[ESTIMATOR_CHOICES] = "fft-emulated"
    round_trip_tol_ps: float | None = Field(ROUND_TRIP_TOL_PS, ge=0)
    trials: int = Field(NETWORK_TRIALS, ge=1)
    precision_ns: float = Field(NETWORK_PRECISION_NS, gt=0, allow_inf_nan=False)

    def build(self, source_rate_hz: float = _default(AcquisitionSettings, "source_rate_hz")) -> AcquisitionSettings:
        """The :class:`AcquisitionSettings` of one acquisition with this table's values."""
        d = self.model_dump(exclude={"estimator", "round_trip_tol_ps", "trials", "precision_ns"})
        return AcquisitionSettings(source_rate_hz=source_rate_hz, **d)


class TimingConfig(_Model):
    """The network time-error run (``qcsnet timing``): the reference station (default the
    first), the ground stations' clock, the filter's warm-up before statistics start, the
    seed. The satellite clock is the scenario's ``satellite_clock`` and the precision
    ``acquisition.precision_ns``."""

    reference: str | None = None
    ground_clock: str = "hmaser"
    warmup_days: float = Field(DEFAULT_WARMUP_S / 86_400.0, ge=0, le=30, allow_inf_nan=False)
    seed: int = Field(0, ge=0)

    @model_validator(mode="after")
    def _clock(self):
        try:
            load_clock(self.ground_clock)
        except InputError as exc:
            raise ValueError(f"ground_clock: {exc}") from None
        return self


class StationConfig(_CoreTable):
    name: str
    lat_deg: float
    lon_deg: float
    altitude_m: float = 0.0

    def build(self) -> GroundStation:
        return GroundStation(**self.model_dump())


class PlaneConfig(_CoreTable):
    altitude_km: float = Field(gt=0)  # checked here too, so the message names the key in km
    inclination_deg: float
    raan_deg: float = 0.0
    phase_deg: float = 0.0
    satellites: int = 1

    def build(self) -> OrbitalPlane:
        return OrbitalPlane(self.altitude_km * 1e3, self.inclination_deg, self.raan_deg, self.phase_deg,
                            self.satellites)


class NetworkScenario(_Model):
    """A network run. Constellation: ``planes`` if given, else ``walker`` ("i:t/p/f"), else
    ``orbits`` x ``sats_per_orbit`` at ``tilt_deg`` (the paper's tilts; default alternating
    +50/-50) at each of ``altitude_km``. ``tau_s = "auto"`` derives the hold-over from
    ``satellite_clock`` (a preset or a TOML clock file) for ``acquisition.precision_ns``."""

    stations: list[str | StationConfig] = Field(default_factory=lambda: ["NYC", "LA", "SEA", "ATL"])
    altitude_km: list[float] = Field(default_factory=lambda: [500.0])
    orbits: int = Field(2, ge=1)
    sats_per_orbit: int = Field(5, ge=1)
    tilt_deg: list[float] | None = None
    walker: str | None = None
    planes: list[PlaneConfig] | None = None
    raan_deg: float = 0.0
    phase_deg: float = 0.0
    j2: bool = False
    tau_s: Literal["auto"] | list[float] = Field(default_factory=lambda: [100.0, 200.0, 500.0])
    satellite_clock: str | None = None
    tle: list[str] | None = None  # the two element lines of a satellite for `qcsnet pass`
    rc: Literal["auto"] | list[float] = Field(default_factory=lambda: [200.0, 500.0])
    days: float = Field(3.0, gt=0, allow_inf_nan=False)
    step_s: float = Field(10.0, gt=0, allow_inf_nan=False)
    loss_average: Literal[LOSS_AVERAGES] = DEFAULT_LOSS_AVERAGE
    hardware: HardwareConfig = Field(default_factory=HardwareConfig)
    acquisition: AcquisitionConfig = Field(default_factory=AcquisitionConfig)
    timing: TimingConfig = Field(default_factory=TimingConfig)

    @field_validator("altitude_km")
    @classmethod
    def _altitudes(cls, v):
        return _number_list(v, "altitude", "altitudes must be > 0 km", lambda a: a > 0)

    @field_validator("tau_s")
    @classmethod
    def _taus(cls, v):
        return v if v == "auto" else _number_list(v, "hold-over time", "hold-over times must be >= 0 s",
                                                  lambda t: t >= 0)

    @field_validator("rc")
    @classmethod
    def _rcs(cls, v):
        return v if v == "auto" else _number_list(v, "cut-off rate", "cut-off rates must be >= 0 ebits/s",
                                                  lambda r: r >= 0)

    @model_validator(mode="after")
    def _tle(self):
        if self.tle is not None:
            if len(self.tle) != 2:
                raise ValueError(f"tle has {len(self.tle)} lines; give the two element lines [line1, line2]")
            try:
                TLEOrbit.from_lines(*self.tle)
            except InputError as exc:
                raise ValueError(f"tle: {exc}") from None
        return self

    @model_validator(mode="after")
    def _clock(self):
        if self.satellite_clock is not None:
            try:
                load_clock(self.satellite_clock)
            except InputError as exc:
                raise ValueError(f"satellite_clock: {exc}") from None
        if self.tau_s == "auto" and self.satellite_clock is None:
            raise ValueError('tau_s = "auto" derives the hold-over from the satellite clock; give satellite_clock '
                             f"(a preset: {', '.join(PRESETS)}, or a TOML file with a [clock] table)")
        return self

    @model_validator(mode="after")
    def _tilts(self):
        if self.planes is None and self.walker is None and self.tilt_deg is not None:
            if len(self.tilt_deg) not in (1, self.orbits):
                raise ValueError(f"tilt_deg has {len(self.tilt_deg)} values for {self.orbits} orbits; "
                                 "give one per orbit (or one for all)")
        return self

    def build_stations(self) -> list[GroundStation]:
        out = [parse_station(s) if isinstance(s, str) else s.build() for s in self.stations]
        names = [s.name for s in out]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise InputError(f"stations: {sorted(dup)} appear more than once")
        return out

    def build_constellations(self) -> dict[float, Constellation]:
        """Altitude label [km] -> Constellation, one per ``altitude_km`` (``planes`` carry their own)."""
        out = {}
        for alt_km in self.altitude_km:
            alt_m = alt_km * 1e3
            if self.planes:
                c = Constellation(tuple(p.build() for p in self.planes))
            elif self.walker:
                c = Constellation.from_notation(self.walker, alt_m)
            else:
                tilts = self.tilt_deg or alternating_tilts(PAPER_TILT_DEG, self.orbits)
                if len(tilts) == 1 and self.orbits > 1:
                    c = Constellation.from_common_tilt(alt_m, tilts[0], self.orbits, self.sats_per_orbit,
                                                       self.raan_deg, self.phase_deg)
                else:
                    c = Constellation.from_tilts(alt_m, tilts, self.sats_per_orbit, self.raan_deg, self.phase_deg)
            out[alt_km] = c
        return out

    def build_acquisition(self) -> AcquisitionSettings:
        """The acquisition settings, with the hardware's source rate."""
        return self.acquisition.build(self.hardware.source_rate_hz)
