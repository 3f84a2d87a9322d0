"""A self-contained HTML report of ``trackvib analyze`` results (figures inline as PNG).

Per station: PSD per channel, overall 1/3-octave levels, band-level spectrogram, EN 13231
wavelength-band RMS per pass, the pass table and the alert timeline. Nothing is fetched
from the network; the file opens anywhere.
"""
from __future__ import annotations

import base64
import html
import io
import json

import numpy as np

SEV_Y = {"OK": 0, "INFO": 1, "WARNING": 2, "ALARM": 3}


def _plain(text: str) -> str:
    """Text from a bag shown as it is in a figure (matplotlib would read $...$ as maths and
    fail on what it cannot parse)."""
    return str(text).replace("\\", "\\\\").replace("$", r"\$")


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    return f'<img src="data:image/png;base64,{base64.b64encode(buf.getvalue()).decode()}">'


def _figures(st: dict) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = []
    for k, seg in enumerate(st["segments"]):
        if "psd_m2_s4_per_hz" not in seg:
            continue
        fig, ax = plt.subplots(1, 2, figsize=(12, 3.6))
        df = seg["psd_resolution_hz"]
        for cid, p in seg["psd_m2_s4_per_hz"].items():
            f = np.arange(len(p)) * df
            ax[0].loglog(f[1:], np.maximum(np.asarray(p[1:]), 1e-30), label=_plain(cid), lw=0.8)
        ax[0].set(xlabel="frequency (Hz)", ylabel="PSD ((m/s$^2$)$^2$/Hz)",
                  title=f"segment {k + 1}: PSD ({seg['sample_rate_hz']:g} Hz)")
        ax[0].legend(fontsize=7)
        mids = seg["band_mid_hz"]
        width = 0.8 / max(1, len(seg["band_levels_db_re_1e_6_m_s2"]))
        for j, (cid, lv) in enumerate(seg["band_levels_db_re_1e_6_m_s2"].items()):
            ax[1].bar(np.arange(len(mids)) + j * width, [v if v is not None else 0 for v in lv],
                      width, label=_plain(cid))
        ax[1].set_xticks(np.arange(len(mids))[::3], seg["band_labels"][::3], rotation=90,
                         fontsize=7)
        ax[1].set(ylabel="dB re 1e-6 m/s$^2$", title="1/3-octave levels (whole record)")
        out.append(_png(fig))
        plt.close(fig)
        frames = [f for f in st.get("band_frames", [])
                  if seg["start_ns"] <= f["start_ns"] and f["stamp_ns"] <= seg["end_ns"]]
        chans = list(dict.fromkeys(f["channel"] for f in frames))
        if len(frames) >= 2 * max(1, len(chans)):
            fig, axes = plt.subplots(1, len(chans), figsize=(4 * len(chans), 3.2), squeeze=False)
            for ax1, cid in zip(axes[0], chans):
                mine = [f for f in frames if f["channel"] == cid]
                t = (np.array([f["start_ns"] for f in mine]) - mine[0]["start_ns"]) * 1e-9
                z = np.array([[np.nan if v is None else v for v in f["psd_levels_db"]]
                              for f in mine])
                im = ax1.pcolormesh(t, np.arange(z.shape[1]), z.T, shading="nearest")
                ax1.set(xlabel="time (s)", title=f"{_plain(cid)}: band levels")
                fig.colorbar(im, ax=ax1, label="dB re 1e-6 m/s$^2$")
            out.append(_png(fig))
            plt.close(fig)
    reps = [r for r in st["corrugation_reports"]
            if any(b["rms_m_s2"] for b in r["wavelength_bands"])]   # none: speed unknown
    if reps:
        fig, ax = plt.subplots(figsize=(7, 3.2))
        for r in reps:
            bands = r["wavelength_bands"]
            ax.plot([f"{b['lower_mm']:g}-{b['upper_mm']:g}" for b in bands],
                    [b["rms_m_s2"] or 0 for b in bands], marker="o",
                    label=f"pass {r['pass_id']} {_plain(r['channel'])}")
        ax.set(xlabel="wavelength band (mm)", ylabel="RMS (m/s$^2$)", yscale="log",
               title="EN 13231 wavelength bands per pass")
        ax.legend(fontsize=6, ncol=2)
        out.append(_png(fig))
        plt.close(fig)
    alerts = st["alerts"]
    if alerts:
        fig, ax = plt.subplots(figsize=(7, 2.6))
        t0 = min(a["stamp_ns"] for a in alerts)
        for kind in sorted({a["kind"] for a in alerts}):
            sel = [a for a in alerts if a["kind"] == kind]
            ax.scatter([(a["stamp_ns"] - t0) * 1e-9 for a in sel],
                       [SEV_Y.get(a["severity"], 0) for a in sel], label=kind)
        ax.set_yticks(list(SEV_Y.values()), list(SEV_Y))
        ax.set(xlabel="time from first alert (s)", title="alert timeline")
        ax.legend(fontsize=7)
        out.append(_png(fig))
        plt.close(fig)
    return out


def _table(rows: list[dict], cols: list[str]) -> str:
    head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(r.get(c, '')))}</td>" for c in cols)
                   + "</tr>" for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def write_report(path, results: dict) -> None:
    parts = ["<!doctype html><meta charset='utf-8'><title>trackvib analysis</title>",
             "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse;"
             "font-size:12px}td,th{border:1px solid #ccc;padding:2px 6px}</style>",
             "<h1>trackvib analysis</h1>",
             f"<p>{len(results['bags'])} bag(s), {len(results['stations'])} station(s); "
             f"generated by trackvib {html.escape(results['version'])}. Levels in dB re "
             "1e-6 m/s<sup>2</sup>; SI units throughout.</p>"]
    if results["errors"]:
        parts.append("<h2>Files that could not be read</h2>" +
                     _table(results["errors"], ["file", "error"]))
    for st in results["stations"]:
        parts.append(f"<h2>Station {html.escape(st['station'])}</h2>")
        parts.append(f"<p>{st['blocks']} blocks; ingest counters: "
                     f"{html.escape(json.dumps(st['ingest_counters']))}</p>")
        parts += _figures(st)
        if st["passes"]:
            parts.append("<h3>Passes</h3>" + _table(st["passes"], ["pass_id", "speed_m_s",
                                                                    "speed_source", "axles",
                                                                    "start_ns", "end_ns"]))
        if st["corrugation_reports"]:
            parts.append("<h3>Corrugation reports</h3>" + _table(
                st["corrugation_reports"], ["pass_id", "channel", "risk", "verdict",
                                            "mechanism"]))
        if st["alerts"]:
            parts.append("<h3>Alerts</h3>" + _table(st["alerts"], ["stamp_ns", "kind",
                                                                  "severity", "source",
                                                                  "pass_id", "reason"]))
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("\n".join(parts))
