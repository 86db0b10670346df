"""The sky's background at each receiver of each link and time: clear daytime sky, twilight,
the moonless night, and the sunlit Earth seen from the satellite.

Models (``[sky] model``, :data:`SKY_MODELS`):

``"paper"``
    Haldar et al.'s: the background is the detectors' dark counts alone (nothing here is used).
``"night"``
    The whole run under a moonless night sky (to isolate the orbit): the ground receiver sees
    :data:`NIGHT_SKY_RADIANCE` and the satellite's the night Earth (the same airglow value).
``"day-night"``
    The Sun at its real position (:mod:`qcsnet.network.sun`) from the scenario's ``start_utc``.
``"weather"``
    The Sun and the clouds: ``"day-night"``'s backgrounds, and every link of a station cut
    while its sky is cloudy (:mod:`qcsnet.network.clouds`).

Ground receiver (downlink). Above the horizon the clear-sky spectral radiance in the view
direction (zenith angle Z, angle gamma to the Sun) is the CIE standard clear sky (CIE S 011/E:2003,
type 12, "CIE standard clear sky, low illuminance turbidity"; Kittler, Perez & Darula 1998) relative
distribution F = f(gamma) phi(Z), phi(Z) = 1 + a exp(b / cos Z), f(gamma) = 1 + c (exp(d gamma) -
exp(d pi / 2)) + e cos^2 gamma, (a, b, c, d, e) = (-1, -0.32, 10, -3, 0.45), scaled so that it
integrates over the sky hemisphere (cos Z dOmega) to the diffuse horizontal spectral irradiance
E_d(lambda, Z_sun) of SPECTRL2 (Bird & Riordan 1986; tabulated once by
``tools/make_sky_table.py`` for the ASTM G173-03 atmosphere, ``data/sky/spectrl2_diffuse.csv``):
L = E_d F / integral(F cos Z dOmega). Between the Sun's elevations 1 deg (the table's last angle)
and -18 deg (the end of
astronomical twilight, Astronomical Almanac's definition: the Sun no longer lights the sky) the
radiance falls log-linearly in the Sun's elevation from its value at sunset to the moonless night
sky, whose value it keeps from there on and never falls below: the I-band (about 800 nm) zenith
sky of a dark site, 19.9 mag arcsec^-2 (Benn & Ellison, La Palma Tech. Note 115 (1998)), with
Vega's I-band flux 1.126e-11 W m^-2 nm^-1 (Bessell, Castelli & Plez, A&A 333, 231 (1998)),
which is about 5e-9 W m^-2 sr^-1 nm^-1 (used at every wavelength: the airglow continuum; a
floor). The Sun's own disc (its direct beam in the field of view) is not added.

Satellite receiver (uplink). It points at the station and sees the ground around it as a
Lambertian reflector of the Earth's Bond albedo 0.29 (Stephens et al., Rev. Geophys. 53, 141
(2015)): L = albedo E_0(lambda) (1 au / R)^2 max(cos Z_sun, 0) / pi, Z_sun the Sun's zenith angle at
the station (the point in its field of view; the issue's "sub-satellite point" is where a
nadir-pointing receiver would look), E_0 SPECTRL2's extraterrestrial spectrum, and never below
the night value.

Counts. A receiver of radius r (the hardware's receive radius, read as the link budget reads
it), full field of view theta (solid angle pi (theta/2)^2), filter width d_lambda and detector
efficiency eta counts L d_lambda (pi r^2) Omega eta lambda / (h c) photons per second
(:func:`sky_count_rate_hz`), added to the detectors' dark counts.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from qcsnet.errors import InputError
from qcsnet.frames import Epoch, local_vertical, parse_utc
from qcsnet.network.geometry import eci_to_ecef, satellite_eci
from qcsnet.network.sun import ASTRONOMICAL_UNIT_M, check_sun_date, sun_ecef, sun_equatorial

SKY_MODELS = ("paper", "night", "day-night", "weather")
SKY_TABLE = "sky/spectrl2_diffuse.csv"  # in qcsnet/data, written by tools/make_sky_table.py
CIE_CLEAR_SKY = (-1.0, -0.32, 10.0, -3.0, 0.45)  # CIE S 011/E:2003 type 12: a, b, c, d, e
PLANCK_J_S = 6.626_070_15e-34  # exact, SI definition
SPEED_OF_LIGHT_M_S = 299_792_458.0
NIGHT_SKY_MAG_ARCSEC2 = 19.9  # moonless I-band zenith sky at a dark site (Benn & Ellison 1998)
VEGA_I_FLUX_W_M2_NM = 1.126e-11  # Vega's I-band f_lambda (Bessell, Castelli & Plez 1998, Table A2)
ARCSEC2_PER_SR = (180.0 / math.pi * 3600.0) ** 2
NIGHT_SKY_RADIANCE = VEGA_I_FLUX_W_M2_NM * 10 ** (-0.4 * NIGHT_SKY_MAG_ARCSEC2) * ARCSEC2_PER_SR  # W m^-2 sr^-1 nm^-1
ASTRONOMICAL_TWILIGHT_DEG = -18.0  # the Sun's elevation at which the night sky is reached
CIVIL_TWILIGHT_DEG = -6.0  # the Sun's elevation that ends civil twilight: a station's "day" (network --sky)
EARTH_BOND_ALBEDO = 0.29  # Stephens et al., Rev. Geophys. 53, 141 (2015)
SKY_CHUNK_SAMPLES = 1_000_000  # satellite-station-time samples per chunk of the sky geometry
_ZENITH_SAMPLES, _AZIMUTH_SAMPLES = 90, 180  # quadrature of the CIE normalisation over the hemisphere


def check_sky_model(model: str) -> str:
    """``model`` if it is one of :data:`SKY_MODELS`, else a one-line InputError."""
    if model not in SKY_MODELS:
        raise InputError(f"sky = {model!r} is not a known sky model; allowed are {', '.join(SKY_MODELS)}")
    return model


def sky_epoch(start_utc: str | None) -> Epoch:
    """The epoch of a sky model's t = 0 (default :data:`qcsnet.frames.SCENARIO_EPOCH_UTC`), in the Sun's years."""
    epoch = Epoch.at(parse_utc(start_utc, "start_utc") if start_utc is not None else None)
    check_sun_date(epoch.utc)
    return epoch


@lru_cache(maxsize=1)
def _table():
    from importlib import resources

    text = resources.files("qcsnet.data").joinpath(SKY_TABLE).read_text()
    rows = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    head = rows[0].split(",")
    data = np.array([[float(x) for x in r.split(",")] for r in rows[1:]])
    zen = np.array([float(h.removeprefix("dhi_z")) for h in head[2:]])
    return data[:, 0], data[:, 1], data[:, 2:], zen


def sky_wavelength_range_nm() -> tuple[float, float]:
    """The wavelengths the clear-sky table covers [nm]."""
    wl = _table()[0]
    return float(wl[0]), float(wl[-1])


def _check_wavelength(wavelength_m: float) -> float:
    nm = wavelength_m * 1e9
    lo, hi = sky_wavelength_range_nm()
    if not lo <= nm <= hi:
        raise InputError(f"wavelength_nm = {nm:g} is not allowed with a sky model other than paper; the clear-sky "
                         f"model (SPECTRL2) covers {lo:g} to {hi:g} nm")
    return nm


def extraterrestrial_w_m2_nm(wavelength_m: float) -> float:
    """The Sun's spectral irradiance at 1 au [W m^-2 nm^-1] at ``wavelength_m`` (SPECTRL2's)."""
    wl, extra, _, _ = _table()
    return float(np.interp(_check_wavelength(wavelength_m), wl, extra))


def diffuse_horizontal_w_m2_nm(wavelength_m: float, sun_zenith_deg):
    """Clear-sky diffuse horizontal spectral irradiance [W m^-2 nm^-1] at 1 au (the table's SPECTRL2),
    linear in wavelength and in the Sun's zenith angle, held at the table's last angle (89 deg) up to 90."""
    wl, _, dhi, zen = _table()
    nm = _check_wavelength(wavelength_m)
    i = int(np.clip(np.searchsorted(wl, nm) - 1, 0, len(wl) - 2))
    w = (nm - wl[i]) / (wl[i + 1] - wl[i])
    row = (1 - w) * dhi[i] + w * dhi[i + 1]
    return np.interp(np.asarray(sun_zenith_deg, dtype=float), zen, row)


def cie_relative(cos_view_zenith, cos_gamma):
    """CIE S 011/E:2003 type 12 relative sky radiance f(gamma) phi(Z) (module docstring)."""
    a, b, c, d, e = CIE_CLEAR_SKY
    cz = np.clip(cos_view_zenith, 1e-6, 1.0)
    gamma = np.arccos(np.clip(cos_gamma, -1.0, 1.0))
    phi = 1.0 + a * np.exp(b / cz)
    f = 1.0 + c * (np.exp(d * gamma) - math.exp(d * math.pi / 2)) + e * np.cos(gamma) ** 2
    return f * phi


@lru_cache(maxsize=512)
def _cie_norm(sun_zenith_deg: float) -> float:
    """Integral of :func:`cie_relative` cos Z dOmega over the sky hemisphere [sr], midpoint rule."""
    z = (np.arange(_ZENITH_SAMPLES) + 0.5) * (math.pi / 2) / _ZENITH_SAMPLES
    az = (np.arange(_AZIMUTH_SAMPLES) + 0.5) * 2 * math.pi / _AZIMUTH_SAMPLES
    zs = math.radians(sun_zenith_deg)
    cz, sz = np.cos(z)[:, None], np.sin(z)[:, None]
    cg = cz * math.cos(zs) + sz * math.sin(zs) * np.cos(az)[None, :]
    w = cz * sz * (math.pi / 2 / _ZENITH_SAMPLES) * (2 * math.pi / _AZIMUTH_SAMPLES)
    return float(np.sum(cie_relative(cz, cg) * w))


def _norm(sun_zenith_deg):
    """:func:`_cie_norm` on a 0.5 deg grid, interpolated."""
    zs = np.clip(np.asarray(sun_zenith_deg, dtype=float), 0.0, 90.0)
    grid = np.arange(0.0, 90.01, 0.5)
    vals = np.array([_cie_norm(float(g)) for g in grid])
    return np.interp(zs, grid, vals)


def clear_sky_radiance(wavelength_m: float, sun_elevation_deg, cos_view_zenith, cos_gamma, distance_au=1.0):
    """Spectral radiance of the clear sky in a view direction [W m^-2 sr^-1 nm^-1].

    Parameters
    ----------
    wavelength_m : float
        Wavelength [m], within :func:`sky_wavelength_range_nm`.
    sun_elevation_deg : array_like
        The Sun's elevation at the observer [deg].
    cos_view_zenith, cos_gamma : array_like
        Cosine of the view direction's zenith angle and of its angle to the Sun.
    distance_au : float or array_like
        Earth-Sun distance [au].

    Returns
    -------
    ndarray
        The CIE type 12 sky scaled to SPECTRL2's diffuse irradiance above the horizon, the
        log-linear twilight below it, the moonless night sky below -18 deg (module docstring).
    """
    h = np.asarray(sun_elevation_deg, dtype=float)
    z_last = float(_table()[3][-1])  # the table's last solar zenith (89 deg): the twilight starts there
    h0 = 90.0 - z_last
    zs = np.clip(90.0 - h, 0.0, z_last)
    e_d = diffuse_horizontal_w_m2_nm(wavelength_m, zs) / np.asarray(distance_au, dtype=float) ** 2
    day = e_d * cie_relative(cos_view_zenith, cos_gamma) / _norm(zs)
    # twilight: from the value at the table's last Sun angle (in this direction) down to the night sky at -18 deg
    sunset_zenith = e_d * cie_relative(1.0, np.cos(np.radians(zs))) / _norm(zs)
    frac = np.clip((h0 - h) / (h0 - ASTRONOMICAL_TWILIGHT_DEG), 0.0, 1.0)
    dim = (NIGHT_SKY_RADIANCE / np.maximum(sunset_zenith, NIGHT_SKY_RADIANCE)) ** frac
    twilight = np.where(h <= ASTRONOMICAL_TWILIGHT_DEG, NIGHT_SKY_RADIANCE, day * dim)
    return np.maximum(np.where(h >= h0, day, twilight), NIGHT_SKY_RADIANCE)


def earth_radiance(wavelength_m: float, sun_elevation_deg, distance_au=1.0, albedo=EARTH_BOND_ALBEDO):
    """Spectral radiance of the ground seen from above [W m^-2 sr^-1 nm^-1]: a Lambertian
    albedo x E_0 (1 au/R)^2 x max(sin elevation of the Sun, 0) / pi, at least the night sky's."""
    e0 = extraterrestrial_w_m2_nm(wavelength_m) / np.asarray(distance_au, dtype=float) ** 2
    lit = albedo * e0 * np.maximum(np.sin(np.radians(np.asarray(sun_elevation_deg, dtype=float))), 0.0) / math.pi
    return np.maximum(lit, NIGHT_SKY_RADIANCE)


def sky_count_rate_hz(radiance, filter_nm, receiver_radius_m, fov_urad, efficiency, wavelength_m):
    """Detected background photons per second, L d_lambda (pi r^2) (pi (theta/2)^2) eta lambda / (h c) [1/s].

    Parameters
    ----------
    radiance : array_like
        Spectral radiance [W m^-2 sr^-1 nm^-1].
    filter_nm : float
        Filter width [nm].
    receiver_radius_m : float
        Receiving aperture radius [m].
    fov_urad : float
        Full field of view [µrad].
    efficiency : float
        Detector efficiency.
    wavelength_m : float
        Wavelength [m].
    """
    area = math.pi * receiver_radius_m**2
    omega = math.pi * (0.5 * fov_urad * 1e-6) ** 2
    photons_per_j = wavelength_m / (PLANCK_J_S * SPEED_OF_LIGHT_M_S)
    return np.asarray(radiance, dtype=float) * filter_nm * area * omega * efficiency * photons_per_j


def _receiver(hw, side: str) -> dict:
    """:func:`sky_count_rate_hz`'s receiver keywords of the ground or the satellite receiver of ``hw``."""
    return dict(filter_nm=getattr(hw, f"{side}_filter_nm"), receiver_radius_m=getattr(hw, f"{side}_radius_m"),
                fov_urad=getattr(hw, f"{side}_fov_urad"), efficiency=getattr(hw, f"{side}_detector_efficiency"),
                wavelength_m=hw.wavelength_m)


def receiver_backgrounds_hz(model, hardware, dark_hz, sun_elevation_deg, cos_view_zenith, cos_gamma, distance_au=1.0):
    """Background count rates [1/s] at the satellite's (uplink) and the station's (downlink)
    receiver of one link, for any geometry (the pass level's windows; :func:`link_backgrounds`
    does the same for every link of a network on its grid).

    Parameters
    ----------
    model : {"night", "day-night", "weather"}
        The sky (``"weather"``'s clouds cut links; they add no background).
    hardware : LinkHardware
        Receive radii, fields of view, filters, efficiencies, wavelength.
    dark_hz : float
        The detectors' dark counts [1/s], added.
    sun_elevation_deg, cos_view_zenith, cos_gamma, distance_au : array_like
        The Sun's elevation at the station [deg], the cosines of the downlink view direction's
        zenith angle and of its angle to the Sun, and the Earth-Sun distance [au].

    Returns
    -------
    up_hz, down_hz : ndarray
    """
    check_sky_model(model)
    if model == "paper":
        raise InputError('sky = "paper" has no sky background; its receivers count the dark counts alone')
    hw = hardware
    _check_wavelength(hw.wavelength_m)
    h = np.asarray(sun_elevation_deg, dtype=float)
    if model == "night":
        h = np.full(np.broadcast(h, cos_view_zenith).shape, ASTRONOMICAL_TWILIGHT_DEG - 1.0)
    up = dark_hz + sky_count_rate_hz(earth_radiance(hw.wavelength_m, h, distance_au), **_receiver(hw, "satellite"))
    down = dark_hz + sky_count_rate_hz(clear_sky_radiance(hw.wavelength_m, h, cos_view_zenith, cos_gamma,
                                                          distance_au), **_receiver(hw, "ground"))
    return np.broadcast_to(up, down.shape).copy(), down


def station_sun_elevation_deg(stations, epoch: Epoch, t_s):
    """The Sun's elevation at each station [deg], shape (G, T) (the network level's sphere)."""
    up = local_vertical([s.lat_deg for s in stations], [s.lon_deg for s in stations])
    return np.degrees(np.arcsin(np.clip(up @ sun_ecef(epoch, t_s).T, -1.0, 1.0)))


def link_backgrounds(model, start_utc, constellation, stations, hardware, t_s, dark_hz, j2=False,
                     rotation_rad_s=None):
    """Background count rates at both receivers of every link and time.

    Parameters
    ----------
    model : {"night", "day-night", "weather"}
        The sky (:data:`SKY_MODELS`; ``"paper"`` needs none of this).
    start_utc : str or None
        ISO 8601 UTC date of t = 0 (None: the default epoch).
    constellation, stations, t_s
        As :func:`qcsnet.network.traces.connection_rates` takes them.
    hardware : LinkHardware
        Receive radii, fields of view, filters, efficiencies, wavelength.
    dark_hz : float
        The detectors' dark counts [1/s], added.

    Returns
    -------
    up_hz, down_hz : ndarray of float32, shape (S, G, T)
        The satellite's (uplink) and the station's (downlink) receiver background [1/s].
    sun_elevation_deg : ndarray, shape (G, T)
        The Sun's elevation at each station [deg] (-90 throughout under ``"night"``).
    """
    from qcsnet.constants import EARTH_ROTATION_RAD_S
    from qcsnet.network.stations import stations_ecef

    check_sky_model(model)
    hw = hardware
    S, G, T = constellation.n_satellites, len(stations), len(t_s)
    t = np.asarray(t_s, dtype=float)
    ground, space = _receiver(hw, "ground"), _receiver(hw, "satellite")
    _check_wavelength(hw.wavelength_m)
    if model == "night":  # "weather" is "day-night" here: its clouds cut links, they add no background
        up = dark_hz + sky_count_rate_hz(NIGHT_SKY_RADIANCE, **space)
        down = dark_hz + sky_count_rate_hz(NIGHT_SKY_RADIANCE, **ground)
        return (np.full((S, G, T), up, dtype=np.float32), np.full((S, G, T), down, dtype=np.float32),
                np.full((G, T), -90.0))
    epoch = sky_epoch(start_utc)
    sun = sun_ecef(epoch, t)  # (T, 3)
    day0, frac = epoch.jd_utc_split
    dist_au = sun_equatorial(day0 + frac + t / 86_400.0)[1] / ASTRONOMICAL_UNIT_M  # (T,)
    g = stations_ecef(stations)  # (G, 3)
    up_hat = g / np.linalg.norm(g, axis=-1)[:, None]
    sun_el = np.degrees(np.arcsin(np.clip(up_hat @ sun.T, -1.0, 1.0)))  # (G, T)
    up_rate = dark_hz + sky_count_rate_hz(earth_radiance(hw.wavelength_m, sun_el, dist_au[None, :]), **space)
    up_out = np.broadcast_to(up_rate.astype(np.float32)[None], (S, G, T)).copy()
    down_out = np.empty((S, G, T), dtype=np.float32)
    radius, inc, raan, u0, _ = constellation.elements()
    step = max(1, SKY_CHUNK_SAMPLES // max(1, S * G))
    for start in range(0, T, step):
        sl = slice(start, min(start + step, T))
        sat = eci_to_ecef(satellite_eci(radius, inc, raan, u0, t[sl], j2=j2), t[sl],
                          rotation_rad_s or EARTH_ROTATION_RAD_S)  # (Tc, S, 3)
        los = sat[:, :, None, :] - g[None, None, :, :]  # (Tc, S, G, 3)
        los /= np.linalg.norm(los, axis=-1, keepdims=True)
        cos_z = np.einsum("tsgk,gk->tsg", los, up_hat)
        cos_gamma = np.einsum("tsgk,tk->tsg", los, sun[sl])
        h = sun_el[:, sl].T[:, None, :]  # (Tc, 1, G)
        rad = clear_sky_radiance(hw.wavelength_m, h, cos_z, cos_gamma, dist_au[sl, None, None])
        down_out[:, :, sl] = (dark_hz + sky_count_rate_hz(rad, **ground)).transpose(1, 2, 0)
    return up_out, down_out, sun_el


__all__ = ["ASTRONOMICAL_TWILIGHT_DEG", "CIE_CLEAR_SKY", "CIVIL_TWILIGHT_DEG", "EARTH_BOND_ALBEDO",
           "NIGHT_SKY_RADIANCE", "SKY_MODELS", "check_sky_model", "cie_relative", "clear_sky_radiance",
           "diffuse_horizontal_w_m2_nm", "earth_radiance", "extraterrestrial_w_m2_nm", "link_backgrounds",
           "receiver_backgrounds_hz", "sky_count_rate_hz", "sky_epoch", "sky_wavelength_range_nm",
           "station_sun_elevation_deg"]


def samples_under_sky(samples, model, start_utc, constellation, stations, hardware, dark_hz, j2=False,
                      rotation_rad_s=None, clouds=None):
    """``samples`` (:class:`~qcsnet.links.LinkSamples` of the paper's sky) with the backgrounds of
    ``model`` at both receivers, and the Sun's elevation at each station (G, T) [deg]. Under
    ``"weather"``, ``clouds`` (a :class:`~qcsnet.network.clouds.CloudModel`, or the tuple (clear
    fraction(s), mean cloudy spell [h], seed)) cuts the links of cloudy stations under its first
    seed (:func:`qcsnet.network.clouds.cloud_mask`, in place); ``clouds = False`` leaves them (the
    Monte Carlo over weather seeds, :mod:`qcsnet.network.weather`, draws its own)."""
    from dataclasses import replace

    from qcsnet.network.link_budget import as_link_budget

    up, down, sun_el = link_backgrounds(model, start_utc, constellation, stations, as_link_budget(hardware).hardware,
                                        samples.time_s, dark_hz, j2, rotation_rad_s)
    epoch = sky_epoch(start_utc).utc.isoformat().replace("+00:00", "Z")
    if model == "weather":
        from qcsnet.network.clouds import cloud_mask

        if clouds is None:
            raise InputError('sky = "weather" needs the stations\' clear_fraction ([sky] clear_fraction)')
        if clouds is not False:
            cloud_mask(samples, clouds, stations, start_utc)
    return replace(samples, background_up_hz=up, background_down_hz=down, epoch_utc=epoch), sun_el


def pair_day(sun_elevation_deg, a: int, b: int, model: str):
    """The pair (a, b)'s day: either station's Sun above :data:`CIVIL_TWILIGHT_DEG`, shape (T,);
    None under a sky without the Sun."""
    if model not in ("day-night", "weather"):
        return None
    return (sun_elevation_deg[a] > CIVIL_TWILIGHT_DEG) | (sun_elevation_deg[b] > CIVIL_TWILIGHT_DEG)
