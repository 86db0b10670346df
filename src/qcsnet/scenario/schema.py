"""The scenario schema: pydantic models of everything a scenario file (and the CLI's
flags) can hold, extra keys forbidden.

The tables mirror the core's parameter objects, so names, units, defaults and allowed
ranges are defined once, in the core: ``[hardware]`` is
:class:`~qcsnet.network.hardware.LinkHardware` (with the wavelength in nm), ``[channel]``
is :class:`~qcsnet.network.channel.Channel` (the atmosphere and the elevation mask), and
``[acquisition]`` is :class:`~qcsnet.photon.acquisition.AcquisitionSettings` (the
settings of one acquisition that the network's cut-off rate ``rc = "auto"`` is derived
from). Each table's values are checked by building the core object.

Every value is checked strictly (``orbits = true`` or ``orbits = "2"`` is refused, not
coerced; an int is accepted where a float is expected) and against a documented range
with a physical ceiling, so that nothing absurd reaches the numerics and no list or array
is sized from an unchecked number. The ranges are never written here: they are the
constants of :mod:`qcsnet.constants` and of the core module that owns the concept
(:mod:`qcsnet.network.constellation`, :mod:`qcsnet.network.hardware`), checked with
:func:`qcsnet.bounds.within`; a value outside reads ``<key> = <value>: it must be
<range>``:

=========================  =============================================================
key                        allowed
=========================  =============================================================
altitude_km                1 to 100 distinct values, each in [100, 100,000] km (Karman line up)
orbits                     integer in [1, 10,000]
sats_per_orbit             integer in [1, 100,000]; orbits x sats_per_orbit <= 100,000
tilt_deg                   1 or ``orbits`` values, each in [-90, 90] deg; not with walker/planes
walker                     "i:t/p/f", i in [0, 180], t <= 100,000; not with planes
planes                     1 to 10,000 tables; altitude_km [100, 100,000], inclination_deg
                           [0, 180], raan_deg / phase_deg [-360, 360], satellites [1, 100,000]
shells                     1 to 10,000 Walker tables; altitude_km [100, 100,000], inclination_deg
                           [0, 180], total [1, 100,000], planes p dividing total, phasing
                           [0, p - 1], pattern delta or star; 100,000 satellites and 10,000
                           planes in all; not with planes, walker or the tilt design
raan_deg, phase_deg        [-360, 360] deg
tau_s                      "auto" or 1 to 100 values in [0, 1e8] s (three years)
rc                         "auto" or 1 to 100 values in [0, 1e12] ebits/s
days                       (0, 3660] (ten years)
step_s                     [0.001, 86,400] s (and at most the span)
stations                   2 to 10,000 (a pass or a study takes fewer); names as
                           :func:`qcsnet.network.stations.check_station_name`, distinct
                           ignoring case; ``"grid:<N>deg[:all]"`` is a grid's land (or all)
                           points (:mod:`qcsnet.network.station_grid`), N in (0, 90] deg
stations_csv               a CSV file (name, lat_deg, lon_deg[, altitude_m]) of at most 10,000
                           rows instead of stations (:mod:`qcsnet.network.station_files`)
tle_catalogue              a TLE file (2LE or 3LE, at most 100,000 satellites) instead of the
                           circular orbits, for a culled network run
                           (:mod:`qcsnet.network.catalogue`); not with tle, j2 or the orbit keys
hardware                   :class:`LinkHardware`'s ranges (source_rate_hz in (0, 1e10], apertures in
                           (0, 100] m, ...), and wavelength_nm in [100, 100,000]
channel                    :class:`Channel`'s: atmosphere paper, kasten-young or table,
                           zenith_transmittance in (0, 1], elevation_mask_deg in [-90, 90),
                           turbulence none, hv57 or a Cn2 CSV, ground_cn2 in [0, 1e-11] m^-2/3,
                           rms_wind_m_s in [0, 200], pointing jitter and bias in [0, 1e4] µrad
acquisition                :class:`AcquisitionSettings`' ranges, and trials in [1, 100,000],
                           precision_ns in [0.001, 1e6], round_trip_tol_ps in [0, 1e6]
timing.warmup_days         [0, 30]; timing.seed integer in [0, 2**64)
=========================  =============================================================
"""

from __future__ import annotations

from dataclasses import fields
from typing import Annotated, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, field_validator, model_validator

from qcsnet.bounds import allowed_range, within
from qcsnet.constants import (
    MAX_CUTOFF_TRIALS,
    MAX_DAYS,
    MAX_LIST_VALUES,
    MAX_RC_EBITS_S,
    MAX_ROUND_TRIP_TOL_PS,
    MAX_SEED,
    MAX_STATIONS,
    MAX_STEP_S,
    MAX_TAU_S,
    MAX_WARMUP_DAYS,
    MIN_STEP_S,
    PRECISION_RANGE_NS,
)
from qcsnet.cutoff import MAX_PRECISION_NS, NETWORK_PRECISION_NS, NETWORK_TRIALS
from qcsnet.errors import InputError
from qcsnet.network.channel import ATMOSPHERES, Channel
from qcsnet.network.clouds import DEFAULT_CLOUD_SPELL_H, check_clouds
from qcsnet.network.constellation import (
    ANGLE_LIMIT_DEG,
    INCLINATION_RANGE_DEG,
    MAX_ALTITUDE_KM,
    MAX_PLANES,
    MAX_SATELLITES,
    MIN_ALTITUDE_KM,
    PAPER_TILT_DEG,
    TILT_LIMIT_DEG,
    Constellation,
    OrbitalPlane,
    alternating_tilts,
)
from qcsnet.network.hardware import (
    APERTURE_READINGS,
    PAPER_WAVELENGTH_NM,
    WAVELENGTH_RANGE_M,
    LinkHardware,
)
from qcsnet.network.link_budget import LinkBudget
from qcsnet.network.metrics import DEFAULT_LOSS_AVERAGE, LOSS_AVERAGES
from qcsnet.network.sky import SKY_MODELS, sky_epoch
from qcsnet.network.station_grid import grid_stations, is_grid_spec
from qcsnet.network.stations import GroundStation, parse_station
from qcsnet.network.weather import check_weather_seeds
from qcsnet.photon.acquisition import REALISTIC_JITTER_FWHM_PS, AcquisitionSettings
from qcsnet.photon.estimators import ESTIMATOR_CHOICES, ROUND_TRIP_TOL_PS
from qcsnet.timing.clocks import PRESETS, load_clock
from qcsnet.timing.kinematics import TLEOrbit
from qcsnet.timing.network_time import DEFAULT_WARMUP_S, FILTER_METHODS, TIMING_VISIBILITY
from qcsnet.timing.schmidt_filter import DEFAULT_BACKBONE_STATIONS


def _field_default(model, name):
    """The default of a pydantic field (its default factory's value where it has one)."""
    f = model.model_fields[name]
    return f.default_factory() if f.default_factory is not None else f.default


def _default(cls, name):
    """The default of dataclass field ``name`` (the one place it is defined)."""
    return next(f.default for f in fields(cls) if f.name == name)


WAVELENGTH_RANGE_NM = tuple(x * 1e9 for x in WAVELENGTH_RANGE_M)  # LinkHardware's range, in nm
ANGLE_RANGE_DEG = (-ANGLE_LIMIT_DEG, ANGLE_LIMIT_DEG)  # RAAN and phase: one full turn either way


def _in(lo=None, hi=None, *, lo_open=False, hi_open=False, integer=False, unit="", fmt="g", note=""):
    """A field's range check (after pydantic's strict type check): the value as it is, or
    pydantic's ValueError "it must be <range> <unit> <note>" (``files`` adds key and value).
    None passes (an optional key left out)."""
    rule = allowed_range(lo, hi, lo_open=lo_open, hi_open=hi_open, integer=integer, unit=unit, fmt=fmt)
    rule = f"it must be {rule} {note}" if note else f"it must be {rule}"

    def check(v):
        if v is not None and not within(v, lo, hi, lo_open=lo_open, hi_open=hi_open, integer=integer):
            raise ValueError(rule)
        return v

    return AfterValidator(check)


def _number_list(values, what, plural, lo=None, hi=None, *, lo_open=False, unit="", fmt="g"):
    """A non-empty list of at most MAX_LIST_VALUES distinct numbers each in the range; pydantic's ValueError
    otherwise."""
    if not values:
        raise ValueError(f"give at least one {what}")
    if len(values) > MAX_LIST_VALUES:
        raise ValueError(f"{len(values)} values given; at most {MAX_LIST_VALUES} are allowed")
    for v in values:
        if not within(v, lo, hi, lo_open=lo_open):
            raise ValueError(f"{v} is not allowed; {plural} must be "
                             f"{allowed_range(lo, hi, lo_open=lo_open, unit=unit, fmt=fmt)}")
    if len(set(values)) != len(values):
        dup = sorted({v for v in values if values.count(v) > 1})
        raise ValueError(f"{', '.join(f'{v:g}' for v in dup)} given more than once; give distinct values")
    return values


def _plain(v):
    """NumPy scalars as the Python numbers they hold (strict mode takes np.float64 but not np.int64),
    inside lists and tables too; everything else unchanged."""
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if type(v).__module__ == "numpy" and getattr(v, "ndim", None) == 0:
        return v.item()
    return v


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True, strict=True)

    @model_validator(mode="before")
    @classmethod
    def _numpy_scalars(cls, data):
        return _plain(data) if isinstance(data, dict) else data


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

    wavelength_nm: Annotated[float, _in(*WAVELENGTH_RANGE_NM, unit="nm", fmt=",g")] = PAPER_WAVELENGTH_NM
    source_rate_hz: float = _default(LinkHardware, "source_rate_hz")
    satellite_aperture_m: float = _default(LinkHardware, "satellite_aperture_m")
    ground_aperture_m: float = _default(LinkHardware, "ground_aperture_m")
    satellite_fill_factor: float = _default(LinkHardware, "satellite_fill_factor")
    ground_fill_factor: float = _default(LinkHardware, "ground_fill_factor")
    satellite_detector_efficiency: float = _default(LinkHardware, "satellite_detector_efficiency")
    ground_detector_efficiency: float = _default(LinkHardware, "ground_detector_efficiency")
    aperture_reading: Literal[APERTURE_READINGS] = _default(LinkHardware, "aperture_reading")
    satellite_fov_urad: float = _default(LinkHardware, "satellite_fov_urad")
    ground_fov_urad: float = _default(LinkHardware, "ground_fov_urad")
    satellite_filter_nm: float = _default(LinkHardware, "satellite_filter_nm")
    ground_filter_nm: float = _default(LinkHardware, "ground_filter_nm")

    def build(self) -> LinkHardware:
        d = self.model_dump()
        d["wavelength_m"] = d.pop("wavelength_nm") * 1e-9
        return LinkHardware(**d)


class ChannelConfig(_CoreTable):
    """The medium between the telescopes: the fields of :class:`~qcsnet.network.channel.Channel`
    (the atmosphere, turbulence, the terminals' pointing errors, the elevation mask). File
    paths (``atmosphere_table``, a ``turbulence`` profile) are read relative to the working
    directory."""

    atmosphere: Literal[ATMOSPHERES] = _default(Channel, "atmosphere")
    zenith_transmittance: float = _default(Channel, "zenith_transmittance")
    atmosphere_table: str | None = _default(Channel, "atmosphere_table")
    elevation_mask_deg: float = _default(Channel, "elevation_mask_deg")
    turbulence: str = _default(Channel, "turbulence")
    ground_cn2: float = _default(Channel, "ground_cn2")
    rms_wind_m_s: float = _default(Channel, "rms_wind_m_s")
    satellite_pointing_jitter_urad: float = _default(Channel, "satellite_pointing_jitter_urad")
    satellite_pointing_bias_urad: float = _default(Channel, "satellite_pointing_bias_urad")
    ground_pointing_jitter_urad: float = _default(Channel, "ground_pointing_jitter_urad")
    ground_pointing_bias_urad: float = _default(Channel, "ground_pointing_bias_urad")

    def build(self) -> Channel:
        return Channel(**self.model_dump())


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
    round_trip_tol_ps: Annotated[float | None, _in(0, MAX_ROUND_TRIP_TOL_PS, unit="ps")] = ROUND_TRIP_TOL_PS
    trials: Annotated[int, _in(1, MAX_CUTOFF_TRIALS, integer=True, fmt=",")] = NETWORK_TRIALS
    precision_ns: Annotated[float, _in(*PRECISION_RANGE_NS, unit="ns")] = NETWORK_PRECISION_NS

    def build(self, source_rate_hz: float = _default(AcquisitionSettings, "source_rate_hz")) -> AcquisitionSettings:
        """The :class:`AcquisitionSettings` of one acquisition with this table's values."""
        d = self.model_dump(exclude={"estimator", "round_trip_tol_ps", "trials", "precision_ns"})
        return AcquisitionSettings(source_rate_hz=source_rate_hz, **d)


class SkyConfig(_Model):
    """The sky over the links (:mod:`qcsnet.network.sky`): ``model`` "paper" (the detectors'
    dark counts alone, the paper's), "night" (a moonless night over the whole run) or
    "day-night" (the Sun at its real place from ``start_utc``, ISO 8601 UTC, default
    2026-01-01T00:00Z, within the Sun's years 1950 to 2050) or "weather" (the Sun and each
    station's clouds, :mod:`qcsnet.network.clouds`: ``clear_fraction`` in [0, 1], one for all
    stations or one per station, each one number or 12 by calendar month (January first; left
    out: the shipped NOAA table of 15 U.S. cities, ``data/clear_fraction.csv``),
    ``cloud_spell_h`` the mean cloudy spell [h], ``cloud_correlation_km`` the e-folding length of
    the correlation between stations [km] (left out: independent stations), ``seed``, and
    ``weather_seeds`` the number of cloud draws the figures are the mean and spread of, seeds
    ``seed`` ... ``seed + weather_seeds - 1``, :mod:`qcsnet.network.weather`). The receivers'
    fields of view and filters are ``[hardware]``'s ``*_fov_urad`` and ``*_filter_nm``."""

    model: Literal[SKY_MODELS] = "paper"
    start_utc: str | None = None
    clear_fraction: float | list[float | list[float]] | None = None
    cloud_spell_h: float = DEFAULT_CLOUD_SPELL_H
    cloud_correlation_km: float | None = None
    seed: Annotated[int, _in(0, MAX_SEED, integer=True, fmt=",")] = 0
    weather_seeds: int = 1

    @model_validator(mode="after")
    def _clouds(self):
        if self.model != "weather":
            for key, unset in (("clear_fraction", None), ("cloud_correlation_km", None), ("weather_seeds", 1)):
                if getattr(self, key) != unset:
                    raise ValueError(f'{key} is not allowed with model = "{self.model}"; clouds are the '
                                     f'"weather" sky\'s (give model = "weather", or leave {key} out)')
            return self
        try:  # clear_fraction None: the shipped climatology, which covers every place
            if self.clear_fraction is not None:
                check_clouds(self.clear_fraction, self.cloud_spell_h, self.cloud_correlation_km)
            check_clouds(0.5, self.cloud_spell_h, self.cloud_correlation_km)
            check_weather_seeds(self.weather_seeds, self.seed, MAX_SEED)
        except InputError as exc:
            raise ValueError(str(exc)) from None
        return self

    @field_validator("start_utc")
    @classmethod
    def _start(cls, v):
        if v is not None:
            try:
                sky_epoch(v)
            except InputError as exc:
                raise ValueError(str(exc)) from None
        return v


class TimingConfig(_Model):
    """The network time-error run (``qcsnet timing``): the reference station (default the
    first), the ground stations' clock, the filter's warm-up before statistics start, the
    seed, the clock ``filter`` ("dense", "schmidt" with ``backbone_stations`` stations
    besides the reference in its backbone, or "auto": dense up to 100 clocks) and how the link
    samples are found (``visibility``: "dense", "culled" or "auto": culled from 2e8 satellite x
    station x time samples on the paper's sky). The satellite clock is the scenario's
    ``satellite_clock`` and the precision ``acquisition.precision_ns``."""

    reference: str | None = None
    ground_clock: str = "hmaser"
    warmup_days: Annotated[float, _in(0, MAX_WARMUP_DAYS, unit="days")] = DEFAULT_WARMUP_S / 86_400.0
    seed: Annotated[int, _in(0, MAX_SEED, integer=True, fmt=",")] = 0
    filter: Literal[FILTER_METHODS] = "auto"
    backbone_stations: Annotated[int, _in(0, MAX_STATIONS, integer=True, fmt=",")] = DEFAULT_BACKBONE_STATIONS
    visibility: Literal[TIMING_VISIBILITY] = "auto"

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
    altitude_km: Annotated[float, _in(MIN_ALTITUDE_KM, MAX_ALTITUDE_KM, unit="km", fmt=",.0f")]  # names km
    inclination_deg: Annotated[float, _in(*INCLINATION_RANGE_DEG, unit="deg")]
    raan_deg: Annotated[float, _in(*ANGLE_RANGE_DEG, unit="deg")] = 0.0
    phase_deg: Annotated[float, _in(*ANGLE_RANGE_DEG, unit="deg")] = 0.0
    satellites: Annotated[int, _in(1, MAX_SATELLITES, integer=True, fmt=",")] = 1

    def build(self) -> OrbitalPlane:
        return OrbitalPlane(self.altitude_km * 1e3, self.inclination_deg, self.raan_deg, self.phase_deg,
                            self.satellites)


class ShellConfig(_CoreTable):
    """One Walker shell of a ``[[shells]]`` constellation: i:t/p/f at its own altitude
    (:meth:`~qcsnet.network.constellation.Constellation.walker`): ``total`` satellites t in
    ``planes`` p equally spaced planes, ``phasing`` f in [0, p - 1] (adjacent planes offset by
    360 f / t deg), ``pattern`` delta (planes over 360 deg of RAAN) or star (180 deg)."""

    altitude_km: Annotated[float, _in(MIN_ALTITUDE_KM, MAX_ALTITUDE_KM, unit="km", fmt=",.0f")]
    inclination_deg: Annotated[float, _in(*INCLINATION_RANGE_DEG, unit="deg")]
    total: Annotated[int, _in(1, MAX_SATELLITES, integer=True, fmt=",")]
    planes: Annotated[int, _in(1, MAX_PLANES, integer=True, fmt=",")]
    phasing: Annotated[int, _in(0, MAX_PLANES - 1, integer=True, fmt=",")] = 0
    pattern: Literal["delta", "star"] = "delta"

    def build(self) -> Constellation:
        return Constellation.walker(self.altitude_km * 1e3, self.inclination_deg, self.total, self.planes,
                                    self.phasing, self.pattern)


class NetworkScenario(_Model):
    """A network run. Constellation: ``planes`` if given, else ``shells`` (``[[shells]]``,
    Walker shells each at its own altitude, flown as one constellation labelled with the first
    shell's altitude), else ``walker`` ("i:t/p/f"), else
    ``orbits`` x ``sats_per_orbit`` at ``tilt_deg`` (the paper's tilts; default alternating
    +50/-50) at each of ``altitude_km``. ``tau_s = "auto"`` derives the hold-over from
    ``satellite_clock`` (a preset or a TOML clock file) for ``acquisition.precision_ns``."""

    stations: list[str | StationConfig] = Field(default_factory=lambda: ["NYC", "LA", "SEA", "ATL"],
                                                max_length=MAX_STATIONS)
    stations_csv: str | None = None  # a CSV of stations instead of ``stations`` (qcsnet.network.station_files)
    altitude_km: list[float] = Field(default_factory=lambda: [500.0])
    orbits: Annotated[int, _in(1, MAX_PLANES, integer=True, fmt=",")] = 2
    sats_per_orbit: Annotated[int, _in(1, MAX_SATELLITES, integer=True, fmt=",")] = 5
    tilt_deg: list[float] | None = None
    walker: str | None = None
    planes: list[PlaneConfig] | None = Field(None, min_length=1, max_length=MAX_PLANES)
    shells: list[ShellConfig] | None = Field(None, min_length=1, max_length=MAX_PLANES)
    raan_deg: Annotated[float, _in(*ANGLE_RANGE_DEG, unit="deg")] = 0.0
    phase_deg: Annotated[float, _in(*ANGLE_RANGE_DEG, unit="deg")] = 0.0
    j2: bool = False
    tau_s: Literal["auto"] | list[float] = Field(default_factory=lambda: [100.0, 200.0, 500.0])
    satellite_clock: str | None = None
    tle: list[str] | None = None  # the two element lines of a satellite for `qcsnet pass`
    tle_catalogue: str | None = None  # a TLE file of many satellites for a culled `qcsnet network` run
    rc: Literal["auto"] | list[float] = Field(default_factory=lambda: [200.0, 500.0])
    days: Annotated[float, _in(0, MAX_DAYS, lo_open=True, unit="days", note="(ten years)")] = 3.0
    step_s: Annotated[float, _in(MIN_STEP_S, MAX_STEP_S, unit="s", note="(1 ms to 1 day)")] = 10.0
    loss_average: Literal[LOSS_AVERAGES] = DEFAULT_LOSS_AVERAGE
    hardware: HardwareConfig = Field(default_factory=HardwareConfig)
    channel: ChannelConfig = Field(default_factory=ChannelConfig)
    acquisition: AcquisitionConfig = Field(default_factory=AcquisitionConfig)
    timing: TimingConfig = Field(default_factory=TimingConfig)
    sky: SkyConfig | None = None  # None: the paper's sky (left out of --print-config)

    @model_validator(mode="after")
    def _sky_wavelength(self):
        if self.sky is not None and self.sky.model != "paper":
            from qcsnet.network.sky import sky_wavelength_range_nm

            lo, hi = sky_wavelength_range_nm()
            if not lo <= self.hardware.wavelength_nm <= hi:
                raise ValueError(f"hardware.wavelength_nm = {self.hardware.wavelength_nm:g} is not allowed with sky "
                                 f"{self.sky.model!r}; the clear-sky model (SPECTRL2) covers {lo:g} to {hi:g} nm")
        return self

    @model_validator(mode="after")
    def _sky_stations(self):
        if self.sky is not None and isinstance(self.sky.clear_fraction, list) and self.stations_csv is None \
                and not any(is_grid_spec(s) for s in self.stations) \
                and len(self.sky.clear_fraction) not in (1, len(self.stations)):  # a CSV's, a grid's: at the run
            raise ValueError(f"sky.clear_fraction has {len(self.sky.clear_fraction)} values for "
                             f"{len(self.stations)} stations; give one per station (or one for all)")
        return self

    @property
    def sky_model(self) -> str:
        """The sky's model ("paper" when no ``[sky]`` table is given)."""
        return "paper" if self.sky is None else self.sky.model

    @field_validator("stations", mode="before")
    @classmethod
    def _one_station_string(cls, v):
        return [v] if isinstance(v, str) else v  # stations = "grid:5deg": a list of that one entry

    @field_validator("altitude_km")
    @classmethod
    def _altitudes(cls, v):
        return _number_list(v, "altitude", "altitudes", MIN_ALTITUDE_KM, MAX_ALTITUDE_KM, unit="km", fmt=",.0f")

    @field_validator("tau_s")
    @classmethod
    def _taus(cls, v):
        return v if v == "auto" else _number_list(v, "hold-over time", "hold-over times", 0, MAX_TAU_S, unit="s")

    @field_validator("rc")
    @classmethod
    def _rcs(cls, v):
        return v if v == "auto" else _number_list(v, "cut-off rate", "cut-off rates", 0, MAX_RC_EBITS_S,
                                                  unit="ebits/s")

    @field_validator("walker")
    @classmethod
    def _walker_text(cls, v):
        if v is not None and not v.strip():  # '' would pick the Walker form's checks and the tilt design's run
            raise ValueError("an empty Walker string is not allowed; give i:t/p/f (e.g. 53:24/3/1) or leave walker out")
        return v

    @field_validator("tilt_deg")
    @classmethod
    def _tilt_values(cls, v):
        if v is None:
            return v
        if not v:
            raise ValueError("give at least one tilt angle (or leave tilt_deg out for the paper's +50/-50)")
        if len(v) > MAX_PLANES:
            raise ValueError(f"{len(v)} tilts given; at most {MAX_PLANES:,} orbits are allowed")
        for t in v:
            if not within(t, -TILT_LIMIT_DEG, TILT_LIMIT_DEG):
                raise ValueError(f"{t} is not allowed; tilts must be "
                                 f"{allowed_range(-TILT_LIMIT_DEG, TILT_LIMIT_DEG, unit='deg')} (0 = polar)")
        # 0 may repeat: the paper's +T/-T family at T = 0 is polar planes sharing one RAAN
        repeated = sorted({t for t in v if t != 0 and v.count(t) > 1})
        if repeated:
            raise ValueError(f"{repeated} appear more than once; planes of one tilt share their RAAN and would "
                             "coincide (give one tilt for all orbits to spread them in RAAN)")
        return v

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
    def _rc_auto_precision(self):
        if self.rc == "auto" and self.acquisition.precision_ns > MAX_PRECISION_NS:
            raise ValueError(f"acquisition.precision_ns = {self.acquisition.precision_ns:g} is not allowed with "
                             f'rc = "auto"; the cut-off search needs precision_ns <= {MAX_PRECISION_NS:g} ns '
                             "(beyond, any estimate in the +-1.1 us prior window succeeds)")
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
        if self.planes is None and self.shells is None and self.walker is None and self.tilt_deg is not None:
            if len(self.tilt_deg) not in (1, self.orbits):
                raise ValueError(f"tilt_deg has {len(self.tilt_deg)} values for {self.orbits} orbits; "
                                 "give one per orbit (or one for all)")
        return self

    def ignored_keys(self) -> tuple[str, ...]:
        """The keys the chosen constellation form does not read (``planes``: every other
        constellation key; ``walker``: the tilt design's; ``tle_catalogue``: all of them), which a
        complete scenario file leaves out."""
        if self.tle_catalogue is not None:
            return ("walker", "shells", "planes", "tilt_deg", "orbits", "sats_per_orbit", "raan_deg", "phase_deg",
                    "altitude_km")
        if self.planes is not None:
            return ("walker", "shells", "tilt_deg", "orbits", "sats_per_orbit", "raan_deg", "phase_deg",
                    "altitude_km")
        if self.shells is not None:
            return ("walker", "tilt_deg", "orbits", "sats_per_orbit", "raan_deg", "phase_deg", "altitude_km")
        if self.walker is not None:
            return ("tilt_deg", "orbits", "sats_per_orbit", "raan_deg", "phase_deg")
        return ()

    @model_validator(mode="after")
    def _one_constellation_form(self):
        """``planes``, ``walker`` and the tilt design exclude each other: a key of another form
        given with a value other than its default is refused, not silently ignored."""
        form = ("tle_catalogue" if self.tle_catalogue is not None else "planes" if self.planes is not None
                else "shells" if self.shells is not None
                else "walker" if self.walker is not None else None)
        for key in self.ignored_keys():
            if key in self.model_fields_set and getattr(self, key) != _field_default(type(self), key):
                what = {"planes": "the planes carry their own", "shells": "each shell carries its own",
                        "tle_catalogue": "its element sets are the orbits"}.get(
                    form, "a Walker i:t/p/f sets its own planes")
                value = getattr(self, key)
                shown = f"[{len(value)} tables]" if key == "shells" else repr(value)
                raise ValueError(f"{key} = {shown} is not allowed with {form} ({what}); remove {key} or {form}")
        return self

    @model_validator(mode="after")
    def _constellation(self):
        """Build the constellation of the first altitude now, so that its errors (Walker
        notation, counts, tilts) are reported at load time, before anything is allocated."""
        try:
            self._build_constellation(self.altitude_km[0])
        except InputError as exc:
            raise ValueError(str(exc)) from None
        return self

    @model_validator(mode="after")
    def _link(self):
        """Build the link budget now: a transmittance table must cover the hardware's
        wavelength and the elevations above the mask (both tables' keys together)."""
        try:
            self.build_link()
        except InputError as exc:
            raise ValueError(str(exc)) from None
        return self

    @model_validator(mode="after")
    def _stations(self):
        try:
            self.build_stations()
        except InputError as exc:
            raise ValueError(str(exc)) from None
        return self

    @model_validator(mode="after")
    def _one_orbit_source(self):
        if self.tle_catalogue is not None and (self.tle is not None or self.j2):  # SGP4 carries J2 (and more)
            key = "tle" if self.tle is not None else "j2 = true"
            raise ValueError(f"{key} is not allowed with tle_catalogue = {self.tle_catalogue!r} (its element sets "
                             "are the orbits, propagated by SGP4 with J2); remove it or tle_catalogue")
        return self

    def build_catalogue(self):
        """``(label_km, TLECatalogue)`` of ``tle_catalogue`` (read relative to the working directory).

        t = 0 is ``[sky] start_utc`` if given, else the catalogue's latest element-set epoch;
        the Earth's rotation angle at t = 0 is GMST 1982 at that UTC (UT1 = UTC). The span
        may take no element set further than ``MAX_ELEMENT_AGE_DAYS`` from its epoch. The label,
        the figures' ``altitude_km``, is the median mean altitude of the satellites [km],
        rounded to 0.1 km.
        """
        import numpy as np

        from qcsnet.frames import julian_date, parse_utc
        from qcsnet.network.catalogue import read_tle_catalogue

        start = self.sky.start_utc if self.sky is not None else None
        epoch = julian_date(parse_utc(start, "start_utc")) if start is not None else None
        cat = read_tle_catalogue(self.tle_catalogue, epoch_jd=epoch)
        try:
            cat.check_span(self.days * 86400.0)  # each element set within MAX_ELEMENT_AGE_DAYS of its epoch
        except InputError as exc:
            raise InputError(f"tle_catalogue = {self.tle_catalogue!r}, {exc}") from None
        return round(float(np.median(cat.mean_altitude_m())) / 1e3, 1), cat

    @model_validator(mode="after")
    def _one_station_source(self):
        if self.stations_csv is not None and "stations" in self.model_fields_set:
            raise ValueError(f"stations and stations_csv = {self.stations_csv!r} are both given; give the stations "
                             "as a list or as a CSV file, not both")
        return self

    def build_stations(self) -> list[GroundStation]:
        """The stations: ``stations_csv``'s rows (read relative to the working directory) if given,
        else ``stations`` (codes, NAME:LAT:LON or tables)."""
        if self.stations_csv is not None:
            from qcsnet.network.station_files import read_stations_csv

            return read_stations_csv(self.stations_csv)
        out = []
        for s in self.stations:  # "grid:5deg" is many stations (qcsnet.network.station_grid)
            out.extend(grid_stations(s) if is_grid_spec(s) else [parse_station(s) if isinstance(s, str) else s.build()])
        if len(out) > MAX_STATIONS:
            raise InputError(f"stations: {len(out):,} stations is not allowed; at most {MAX_STATIONS:,}")
        names = [s.name for s in out]
        folded = [n.casefold() for n in names]
        dup = {n for n, f in zip(names, folded, strict=True) if folded.count(f) > 1}
        if dup:
            raise InputError(f"stations: {sorted(dup)} appear more than once (names are compared ignoring case: "
                             "they name files)")
        return out

    def build_constellations(self) -> dict[float, Constellation]:
        """Altitude label [km] -> Constellation, one per ``altitude_km`` (``planes`` carry their own);
        ``shells``: one constellation of all shells, labelled with the first shell's altitude.
        Refused with ``tle_catalogue`` (:meth:`build_catalogue` gives its satellites)."""
        if self.tle_catalogue is not None:
            raise InputError(f"tle_catalogue = {self.tle_catalogue!r}: this command runs circular orbits "
                             "(altitude_km, walker, planes or shells) and would ignore the catalogue, which only "
                             "`qcsnet network --visibility culled` reads; remove tle_catalogue, or run that")
        if self.shells:
            return {self.shells[0].altitude_km: self._build_constellation(self.shells[0].altitude_km)}
        return {alt_km: self._build_constellation(alt_km) for alt_km in self.altitude_km}

    def _build_constellation(self, alt_km: float) -> Constellation:
        alt_m = alt_km * 1e3
        if self.planes:
            return Constellation(tuple(p.build() for p in self.planes))
        if self.shells:
            return Constellation.union(s.build() for s in self.shells)
        if self.walker:
            return Constellation.from_notation(self.walker, alt_m)
        if self.orbits * self.sats_per_orbit > MAX_SATELLITES:
            raise InputError(f"orbits x sats_per_orbit = {self.orbits} x {self.sats_per_orbit} is not allowed; a "
                             f"constellation holds at most {MAX_SATELLITES:,} satellites")
        tilts = self.tilts_deg()
        if not self.tilt_deg and len(set(tilts)) < len(tilts):
            import warnings

            warnings.warn(f"orbits = {self.orbits} with tilt_deg left to the paper's alternating +50/-50 deg: planes "
                          "of one tilt share their RAAN, so they coincide (give tilt_deg, one per orbit, or one tilt "
                          "for all to spread them in RAAN)", stacklevel=1)  # one location: shown once
        if len(tilts) == 1 and self.orbits > 1:
            return Constellation.from_common_tilt(alt_m, tilts[0], self.orbits, self.sats_per_orbit,
                                                  self.raan_deg, self.phase_deg)
        return Constellation.from_tilts(alt_m, tilts, self.sats_per_orbit, self.raan_deg, self.phase_deg)

    def tilts_deg(self) -> list[float]:
        """The tilt of each plane of the tilt design [deg]: ``tilt_deg``, or the paper's
        alternating +50/-50 when it is not given."""
        return list(self.tilt_deg) if self.tilt_deg else alternating_tilts(PAPER_TILT_DEG, self.orbits)

    def build_link(self) -> LinkBudget:
        """The link budget of every satellite-station link: ``[hardware]`` and ``[channel]``."""
        return LinkBudget(self.hardware.build(), self.channel.build())

    def build_acquisition(self) -> AcquisitionSettings:
        """The acquisition settings, with the hardware's source rate."""
        return self.acquisition.build(self.hardware.source_rate_hz)
