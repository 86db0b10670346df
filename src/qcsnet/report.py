"""``qcsnet reproduce``: regenerate the paper's tables and figures that qcsnet covers, and
write one HTML page with ours beside the paper's values (shipped in ``qcsnet.data``).

Each comparison states its tolerance; :func:`reproduce` returns the checks, and the CLI
exits non-zero when one fails. Tolerances (and why) are those of the validation tests:
network losses RMS <= 2.5 dB, percent connected mean |error| <= 3 points, longest gap
mean |error| <= 4.5 h (tests/test_validation_network.py); static tables: success within
10 points and SNR within 20% on the median row (the issue's aim for every row; rows that
miss are shown and explained in docs/design.md); ``best``: >= 90% success at 48 dB with
100 ps jitter and RMS error <= 1.3x the Cramér-Rao bound at 40 dB.
"""

from __future__ import annotations

import csv
import html
import math
import time
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from .io import atomic_write_text, ensure_dir, write_netcdf

LOSS = ["uplink_loss_db_gs1", "uplink_loss_db_gs2", "downlink_loss_db_gs1", "downlink_loss_db_gs2"]


@dataclass
class Check:
    """One reproduced quantity against its tolerance."""

    name: str
    value: float
    limit: float
    unit: str
    passed: bool


def reference_table(name):
    text = resources.files("qcsnet.data").joinpath(f"reference/{name}").read_text()
    return list(csv.DictReader(line for line in text.splitlines() if not line.startswith("#")))


def _num(text):
    return math.inf if text == "inf" else float(text)


def _fmt(v, digits=1):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    if isinstance(v, float) and math.isinf(v):
        return "never"
    return f"{v:.{digits}f}"


def _table(head, rows, classes=None):
    out = ["<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>"]
    for i, r in enumerate(rows):
        cls = f' class="{classes[i]}"' if classes and classes[i] else ""
        out.append(f"<tr{cls}>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>")
    return "\n".join(out + ["</table>"])


def network_section(folder: Path):
    """Paper Table II (contiguous US): ours vs the paper's, with the aggregate checks."""
    from .config import NetworkScenario
    from .scenario import run_network

    cfg = NetworkScenario()
    res = run_network(cfg.build_constellations(), cfg.build_stations(), cfg.hardware.build(), rc_hz=cfg.rc,
                      tau_s=cfg.tau_s, duration_s=cfg.days * 86400, step_s=cfg.step_s, keep_traces=False)
    ours = {(r["rc_ebits_s"], r["tau_s"], r["pair"]): r for r in res.figures}
    rows, loss_err, pct_err, gap_err = [], [], [], []
    for p in reference_table("leo_conus_figures_of_merit.csv"):
        o = ours[(float(p["rc_ebits_s"]), float(p["tau_s"]), p["pair"])]
        for k in LOSS:
            if p[k] != "inf" and np.isfinite(o[k]):
                loss_err.append(o[k] - float(p[k]))
        pct_err.append(o["percent_connected"] - float(p["percent_connected"]))
        if p["longest_gap_h"] != "inf" and np.isfinite(o["longest_gap_h"]):
            gap_err.append(o["longest_gap_h"] - float(p["longest_gap_h"]))
        rows.append([p["rc_ebits_s"], p["tau_s"], p["pair"],
                     f"{_fmt(o['uplink_loss_db_gs1'], 0)} / {p['uplink_loss_db_gs1']}",
                     f"{_fmt(o['downlink_loss_db_gs1'], 0)} / {p['downlink_loss_db_gs1']}",
                     f"{_fmt(o['percent_connected'])} / {p['percent_connected']}",
                     f"{o['percent_connected'] - float(p['percent_connected']):+.1f}",
                     f"{_fmt(o['longest_gap_h'])} / {_fmt(_num(p['longest_gap_h']))}"])
    rms = float(np.sqrt(np.mean(np.square(loss_err))))
    checks = [Check("network: loss RMS error (dB)", rms, 2.5, "dB", rms <= 2.5),
              Check("network: percent connected, mean |error|", float(np.mean(np.abs(pct_err))), 3.0, "points",
                    float(np.mean(np.abs(pct_err))) <= 3.0),
              Check("network: longest gap, mean |error|", float(np.mean(np.abs(gap_err))), 4.5, "h",
                    float(np.mean(np.abs(gap_err))) <= 4.5)]
    head = ["R_c", "tau s", "pair", "uplink loss GS1 dB (ours / paper)", "downlink loss GS1 dB",
            "% connected", "Δ points", "longest gap h"]
    body = (f"<p>Default scenario (2 orbits tilted ±50°, 5 satellites each, 500 km, 3 days at 10 s). "
            f"{len(loss_err)} loss cells compared.</p>" + _table(head, rows))
    return "Network level: contiguous-US figures of merit (paper Table II)", body, checks


def static_section(folder: Path, trials=100):
    """The paper's static tables with ``fft-emulated`` (the paper's method), ours vs paper."""
    from .photons import AcquisitionSettings
    from .static import static_row

    rows, classes, d_success, ratios = [], [], [], []
    for p in reference_table("static_offset_estimation.csv"):
        s = AcquisitionSettings(link_loss_db=float(p["link_loss_db"]), jitter_fwhm_ps=float(p["jitter_fwhm_ps"]))
        r = static_row(s, trials=trials, method="fft-emulated", seed=1, offset_per="trial")
        ds = r["success_pct"] - float(p["success_pct"])
        ratio = r["snr_mean"] / float(p["snr_mean"])
        d_success.append(abs(ds))
        ratios.append(ratio)
        ok = abs(ds) <= 10 and abs(ratio - 1) <= 0.2
        classes.append("" if ok else "miss")
        rows.append([p["jitter_fwhm_ps"], p["link_loss_db"], f"{r['mean_ebit_rate']:.0f} / {p['mean_ebit_rate']}",
                     f"{r['success_pct']:.0f} / {p['success_pct']}", f"{ds:+.0f}",
                     f"{r['snr_mean']:.1f} / {p['snr_mean']}", f"{ratio:.2f}", "yes" if ok else "no"])
    med_s = float(np.median(d_success))
    med_r = float(np.median(np.abs(np.array(ratios) - 1)))
    checks = [Check("static: median |success error|", med_s, 10.0, "points", med_s <= 10.0),
              Check("static: median |SNR ratio - 1|", med_r, 0.2, "", med_r <= 0.2)]
    n_ok = classes.count("")
    head = ["jitter ps", "loss dB", "ebit/s (ours / paper)", "success %", "Δ points", "SNR", "SNR ratio",
            "within aim"]
    body = (f"<p>fft-emulated, {trials} trials per row, true offset drawn per trial. {n_ok} of {len(rows)} rows "
            f"within the aim (success ±10 points, SNR ±20%); misses are explained in docs/design.md.</p>"
            + _table(head, rows, classes))
    return "Photon level: static offset estimation (paper's static tables)", body, checks


def best_section(folder: Path):
    """Our estimator against the Cramér-Rao bound, and the paper's method, across loss."""
    from .photons import AcquisitionSettings
    from .plots import new_figure, save
    from .static import static_row

    losses = [36.0, 40.0, 44.0, 46.0, 48.0, 50.0]
    rows, fft_ok, best_ok, rms, crb = [], [], [], [], []
    for loss in losses:
        s = AcquisitionSettings(link_loss_db=loss, jitter_fwhm_ps=100)
        b = static_row(s, trials=100, method="best", seed=2, offset_per="trial")
        f = static_row(s, trials=50, method="fft-emulated", seed=2, offset_per="trial")
        best_ok.append(b["success_pct"])
        fft_ok.append(f["success_pct"])
        rms.append(b["err_ok_rms_ps"])
        crb.append(b["crb_ps"])
        rows.append([f"{loss:g}", f"{s.ebit_rate_hz:.0f}", f"{f['success_pct']:.0f}", f"{b['success_pct']:.0f}",
                     _fmt(b["err_ok_rms_ps"]), _fmt(b["crb_ps"]), f"{b['err_ok_rms_ps'] / b['crb_ps']:.2f}"])
    fig = new_figure(9, 3.6)
    ax1, ax2 = fig.subplots(1, 2)
    ax1.plot(losses, fft_ok, "s-", label="fft-emulated (paper's method)")
    ax1.plot(losses, best_ok, "o-", label="best (joint two-way search)")
    ax1.set_xlabel("link loss [dB]")
    ax1.set_ylabel("success (|error| <= 1 ns) [%]")
    ax1.legend(fontsize=8)
    ax2.semilogy(losses, rms, "o-", label="best RMS error")
    ax2.semilogy(losses, crb, "k--", label="Cramér-Rao bound")
    ax2.set_xlabel("link loss [dB]")
    ax2.set_ylabel("offset error [ps]")
    ax2.legend(fontsize=8)
    save(fig, folder / "best_vs_fft.png")
    i48, i40 = losses.index(48.0), losses.index(40.0)
    checks = [Check("best: success at 48 dB, 100 ps", best_ok[i48], 90.0, "% (at least)", best_ok[i48] >= 90.0),
              Check("best: RMS / CRB at 40 dB", rms[i40] / crb[i40], 1.3, "", rms[i40] / crb[i40] <= 1.3)]
    head = ["loss dB", "ebit/s", "fft-emulated success %", "best success %", "best RMS ps", "CRB ps", "RMS/CRB"]
    body = ('<p>100 ps jitter, 250 ms, the paper\'s hardware; no paper values (beyond the paper).</p>'
            '<img src="best_vs_fft.png" alt="success and error against link loss">' + _table(head, rows))
    return "Photon level: the best estimator against the Cramér–Rao bound", body, checks


def studies_section(folder: Path):
    """The paper's study figures: dual link, shadows (tau 0, 225, 450 s), traces and panels."""
    from .config import load_scenario
    from .dual_link import dual_link
    from .plots import plot_dual_link, plot_shadow, plot_traces
    from .shadow import shadow
    from .stations import get_station
    from .trace_study import pair_traces

    parts = []
    dl = dual_link()
    write_netcdf(dl, folder / "dual_link.nc")
    plot_dual_link(dl, folder / "dual_link.png")
    crit = ", ".join(f"{h:g} km: {float(dl['critical_distance_km'].sel(altitude_km=h)):g} km"
                     for h in dl["altitude_km"].values)
    parts.append(f"<h3>Two equatorial stations, one equatorial satellite</h3><p>Largest distance ever both "
                 f"connected (R_c = 200): {crit}.</p><img src=\"dual_link.png\" alt=\"dual link study\">")
    marks = [get_station(c) for c in ("NYC", "LA", "SEA", "ATL")]
    for tau in (0.0, 225.0, 450.0):
        ds = shadow(500.0, 200.0, tau)
        name = f"shadow_tau{tau:g}.png"
        plot_shadow(ds, folder / name, marks)
        parts.append(f"<h3>Shadow, tau = {tau:g} s</h3><p>{ds.attrs['angular_diameter_deg']:.1f}° across, "
                     f"{ds.attrs['angular_length_deg']:.1f}° along track.</p><img src=\"{name}\" alt=\"shadow\">")
    cfg = load_scenario(None, {"days": 2.0, "stations": ["NYC", "LA", "SEA", "ATL"], "tau_s": [600.0]})
    for panel, values, pair in ((None, None, ("NYC", "LA")), ("tau_s", [0, 100, 200, 600], ("NYC", "LA")),
                                ("sats_per_orbit", [1, 2, 3, 5], ("ATL", "NYC")),
                                ("orbits", [1, 2, 3], ("NYC", "LA")), ("tilt_deg", [0, 30, 50], ("NYC", "LA"))):
        ds = pair_traces(cfg, pair, panel, values)
        name = f"traces_{panel or 'base'}.png"
        plot_traces(ds, folder / name)
        what = "connection and sync traces (tau = 600 s)" if panel is None else f"effect of {panel}"
        parts.append(f"<h3>{pair[0]}/{pair[1]}: {what}</h3><img src=\"{name}\" alt=\"traces\">")
    return "Studies (paper figures)", "\n".join(parts), []


SECTIONS = (network_section, static_section, best_section, studies_section)


def reproduce(out="reproduce", progress=True, sections=SECTIONS):
    """Regenerate everything into ``out``; write ``out/index.html``; return the checks."""
    folder = ensure_dir(out)
    it = sections
    if progress:
        import sys

        from tqdm import tqdm

        it = tqdm(sections, desc="reproduce", unit="section", file=sys.stderr)
    blocks, checks, t0 = [], [], time.perf_counter()
    for section in it:
        title, body, c = section(folder)
        blocks.append(f"<section><h2>{html.escape(title)}</h2>\n{body}</section>")
        checks.extend(c)
    rows = [[c.name, f"{c.value:.3g}", f"{c.limit:g} {c.unit}", "pass" if c.passed else "FAIL"] for c in checks]
    summary = _table(["check", "ours", "tolerance", ""], rows, ["" if c.passed else "miss" for c in checks])
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>qcsnet: reproduced results</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}}
table{{border-collapse:collapse;margin:1em 0;font-size:90%}}td,th{{border:1px solid #bbb;padding:2px 6px}}
tr.miss{{background:#fde0dc}}img{{max-width:100%}}</style></head><body>
<h1>qcsnet: the paper's tables and figures, reproduced</h1>
<p>Ours beside the paper's values ("ours / paper") where qcsnet ships them. Generated in
{time.perf_counter() - t0:.0f} s by <code>qcsnet reproduce</code>.</p>
<h2>Checks</h2>{summary}
{''.join(blocks)}
</body></html>
"""
    atomic_write_text(folder / "index.html", page)
    return checks
