"""A scenario run as CZML, the time-dynamic scene of Cesium (and read by STK and Orekit),
written and validated with czml3.

The document (``network.czml``; docs/exports.md):

- ``document``: the clock over the run, from the epoch to the end of the last sample;
- ``satellite/<i>``: each satellite's position sampled every ``orbit_step_s`` in the
  **FIXED** (Earth-fixed) frame, the frame of the model (:mod:`qcsnet.exports.run`), with
  Lagrange interpolation of degree 5, a point, a label and its path over one orbit;
- ``station/<g>``: each station at its latitude and longitude on the viewer's globe (WGS-84;
  the model's sphere puts it up to 21 km higher or lower, which only shifts the drawing);
- ``links/rc<R>``, with children ``link/rc<R>/sat<i>/station<g>``: a line satellite-station
  whose availability is the intervals where the link is above R_c (the uplink passes the
  cut-off, as in the figures), one group per cut-off rate;
- ``sync/rc<R>/tau<T>``, with children ``sync/rc<R>/tau<T>/station<a>-station<b>``: a line
  between the two stations whose availability is the intervals where the first station's
  sync trace for the pair is non-zero (the figures' percent connected), one group per
  (R_c, tau);
- under the weather sky, ``clouds``, with children ``clouds/station<g>``: a grey ring and the
  label "cloudy" on the station while its sky is cloudy (its links cut).

Under a sky other than the paper's (:mod:`qcsnet.scenario.sky_samples`) the links and pairs are judged
as the network run judges them (R_c at the link's background) and the clock starts at the
sky's date of t = 0; the paper's sky's document is unchanged.

Intervals are sample and hold: a run of samples i..j covers [t_i, t_j + step_s), so their
total length is the connected time the figures count. Ids use indices, not names (a
station's name may hold characters CZML references reserve); names and descriptions carry
the names.
"""

from __future__ import annotations

import datetime as dt

import numpy as np

from qcsnet.errors import InputError
from qcsnet.exports.run import DEFAULT_ORBIT_STEP_S, as_export_run, intervals
from qcsnet.exports.sizes import ExportResult, check_export_size
from qcsnet.network.geometry import mean_motion_rad_s
from qcsnet.network.metrics import runs
from qcsnet.output.files import atomic_write_text, number_label, output_set

CZML_FILE = "network.czml"
INTERPOLATION_DEGREE = 5
BYTES_PER_NUMBER = 22  # a sampled coordinate in the JSON text
BUILD_FACTOR = 6.0  # memory while the document is built (pydantic models, lists, text) per byte of text
INTERVAL_BYTES = 60  # an availability interval in the text
PACKET_BYTES = 600  # a packet's fixed part in the text
COLORS = {"satellite": [255, 215, 0, 255], "station": [0, 200, 255, 255], "link": [0, 255, 120, 200],
          "sync": [255, 80, 200, 220], "cloudy": [160, 160, 160, 230]}


def _iso(when: dt.datetime) -> str:
    return when.astimezone(dt.UTC).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


def _availability(run, spans):
    from czml3.types import TimeInterval, TimeIntervalCollection

    start = run.epoch.utc
    return TimeIntervalCollection(values=[
        TimeInterval(start=_iso(start + dt.timedelta(seconds=a)), end=_iso(start + dt.timedelta(seconds=b)))
        for a, b in spans])


def _size(run) -> tuple[int, int]:
    """Packets and availability intervals of the document at most (before it is built): the
    link intervals exactly, and for each pair's sync trace the link intervals of both its
    stations (per satellite, the trace is one station's links cut by the other's dilated
    links, and the runs of an intersection or a union are at most the sum of their runs)."""
    S, G, _ = run.samples.shape
    pairs = G * (G - 1) // 2
    packets = 1 + S + G + len(run.rc_hz) * (1 + S * G + len(run.tau_s) * (1 + pairs))
    n = 0
    if run.sky is not None and run.sky.cloudy is not None:
        packets += 1 + G
        n += sum(len(runs(c)[0]) for c in run.sky.cloudy)
    for rc in run.rc_hz:
        per_station = np.array([sum(len(runs(c)[0]) for c in run.connected(rc)[:, g]) for g in range(G)])
        n += int(per_station.sum()) + len(run.tau_s) * int(per_station.sum()) * max(0, G - 1)  # each in G-1 pairs
    return packets, n


def czml_document(run, orbit_step_s: float = DEFAULT_ORBIT_STEP_S):
    """The CZML document of an :class:`~qcsnet.exports.run.ExportRun` (module docstring).

    Returns
    -------
    czml3.Document
    """
    from czml3 import Document, Packet
    from czml3.enums import ClockRanges, ClockSteps, InterpolationAlgorithms, ReferenceFrames
    from czml3.properties import (
        Clock,
        Color,
        Label,
        Path,
        Point,
        Polyline,
        PolylineMaterial,
        Position,
        PositionList,
        SolidColorMaterial,
    )
    from czml3.types import Cartesian2Value, TimeInterval

    epoch = run.epoch.utc
    span = run.span_s
    whole = TimeInterval(start=_iso(epoch), end=_iso(epoch + dt.timedelta(seconds=span)))
    t = run.orbit_times_s(orbit_step_s)
    fixed = run.fixed_positions(t)  # (T, S, 3)
    rad, inc, raan, u0, plane = run.constellation.elements()
    packets = [Packet(id="document", name=f"qcsnet: {run.constellation.n_satellites} satellites, "
                                          f"{len(run.stations)} stations", version="1.0",
                      clock=Clock(interval=whole, currentTime=_iso(epoch), multiplier=60,
                                  range=ClockRanges.LOOP_STOP, step=ClockSteps.SYSTEM_CLOCK_MULTIPLIER))]

    def line(rgba):
        return PolylineMaterial(solidColor=SolidColorMaterial(color=Color(rgba=rgba)))

    for i in range(run.constellation.n_satellites):
        samples = np.column_stack([t, fixed[:, i, :]]).ravel().tolist()
        period = 2.0 * np.pi / float(mean_motion_rad_s(rad[i]))
        packets.append(Packet(
            id=f"satellite/{i}", name=f"satellite {i} (plane {int(plane[i])})", availability=whole,
            description=(f"circular orbit, radius {rad[i] / 1e3:.3f} km, inclination {np.degrees(inc[i]):.3f} deg, "
                         f"node longitude at t = 0 {np.degrees(raan[i]):.3f} deg, argument of latitude at t = 0 "
                         f"{np.degrees(u0[i]):.3f} deg{', secular J2' if run.cfg.j2 else ''}"),
            position=Position(referenceFrame=ReferenceFrames.FIXED, epoch=_iso(epoch), cartesian=samples,
                              interpolationAlgorithm=InterpolationAlgorithms.LAGRANGE,
                              interpolationDegree=INTERPOLATION_DEGREE),
            point=Point(pixelSize=6, color=Color(rgba=COLORS["satellite"])),
            label=Label(text=f"sat {i}", show=False),
            path=Path(leadTime=0, trailTime=min(period, span), width=1, material=line(COLORS["satellite"]))))
    for g, st in enumerate(run.stations):
        packets.append(Packet(id=f"station/{g}", name=st.name, availability=whole,
                              description=f"{st.name}: latitude {st.lat_deg:g} deg, longitude {st.lon_deg:g} deg",
                              position=Position(cartographicDegrees=[st.lon_deg, st.lat_deg, st.altitude_m]),
                              point=Point(pixelSize=8, color=Color(rgba=COLORS["station"])),
                              label=Label(text=st.name)))
    if run.sky is not None and run.sky.cloudy is not None:
        packets.append(Packet(id="clouds", name=f"stations under cloud ([sky] seed {run.cfg.sky.seed})"))
        for g, st in enumerate(run.stations):
            spans = intervals(run.sky.cloudy[g], run.time_s, run.step_s)
            if not spans:
                continue
            packets.append(Packet(
                id=f"clouds/station{g}", parent="clouds", name=f"{st.name}: cloudy",
                description=f"{st.name}: cloudy {100.0 * np.mean(run.sky.cloudy[g]):.1f}% of the time (links cut)",
                availability=_availability(run, spans),
                position=Position(cartographicDegrees=[st.lon_deg, st.lat_deg, st.altitude_m]),
                point=Point(pixelSize=16, color=Color(rgba=[0, 0, 0, 0]), outlineColor=Color(rgba=COLORS["cloudy"]),
                            outlineWidth=3),
                label=Label(text="cloudy", show=True, pixelOffset=Cartesian2Value(values=[0, 16]))))
    for rc in run.rc_hz:
        group = f"links/rc{number_label(rc)}"
        packets.append(Packet(id=group, name=f"links above R_c = {rc:g} ebits/s"))
        connected = run.connected(rc)
        for i in range(connected.shape[0]):
            for g in range(connected.shape[1]):
                spans = intervals(connected[i, g], run.time_s, run.step_s)
                if not spans:
                    continue
                packets.append(Packet(
                    id=f"link/rc{number_label(rc)}/sat{i}/station{g}", parent=group,
                    name=f"satellite {i} - {run.stations[g].name}", availability=_availability(run, spans),
                    polyline=Polyline(positions=PositionList(references=[f"satellite/{i}#position",
                                                                         f"station/{g}#position"]),
                                      width=2, material=line(COLORS["link"]))))
        for tau in run.tau_s:
            group = f"sync/rc{number_label(rc)}/tau{number_label(tau)}"
            packets.append(Packet(id=group, name=f"pairs in sync, R_c = {rc:g} ebits/s, tau = {tau:g} s"))
            for (a, b), on in run.synced(rc, tau).items():
                spans = intervals(on, run.time_s, run.step_s)
                if not spans:
                    continue
                pair = f"{run.stations[a].name}/{run.stations[b].name}"
                packets.append(Packet(
                    id=f"{group}/station{a}-station{b}", parent=group, name=pair,
                    description=f"{pair}: {run.stations[a].name}'s sync trace non-zero "
                                f"{100.0 * np.mean(on):.1f}% of the time",
                    availability=_availability(run, spans),
                    polyline=Polyline(positions=PositionList(references=[f"station/{a}#position",
                                                                         f"station/{b}#position"]),
                                      width=3, material=line(COLORS["sync"]))))
    return Document(packets=packets)


def export_czml(source=None, out=None, date=None, orbit_step_s: float = DEFAULT_ORBIT_STEP_S) -> ExportResult:
    """Write a scenario run as CZML (``network.czml``) and its ``scenario.toml`` into ``out`` as
    one output set (module docstring).

    Parameters
    ----------
    source : NetworkScenario, ExportRun or None
        The scenario (run now; None: the paper's) or a prepared run.
    out : path
        The folder (created if missing).
    date : str, optional
        ISO 8601 UTC date of t = 0 (default 2026-01-01T00:00Z).
    orbit_step_s : float
        Sampling of the orbits [s], in [1, 600]; default 60.

    Returns
    -------
    ExportResult
        ``records``: the document's packets.
    """
    if out is None:
        raise InputError("out is required: the folder the CZML document is written to")
    run = as_export_run(source, date)
    n_orbit = len(run.orbit_times_s(orbit_step_s))
    n_packets, n_intervals = _size(run)
    text_bytes = (4.0 * n_orbit * run.constellation.n_satellites * BYTES_PER_NUMBER + n_intervals * INTERVAL_BYTES
                  + n_packets * PACKET_BYTES)
    check_export_size(out, f"the CZML document ({run.constellation.n_satellites:,} satellites x {n_orbit:,} orbit "
                      f"samples, {n_packets:,} packets)", text_bytes * BUILD_FACTOR, text_bytes)
    doc = czml_document(run, orbit_step_s)
    text = doc.model_dump_json(exclude_none=True, indent=None)
    from qcsnet.scenario import to_toml

    with output_set(out, "export czml") as staged:
        atomic_write_text(staged / "scenario.toml", to_toml(run.cfg))
        atomic_write_text(staged / CZML_FILE, text)
    return ExportResult("czml", out, sorted([CZML_FILE, "scenario.toml"]), len(doc.packets))
