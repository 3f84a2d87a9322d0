"""spectral: per-channel streaming PSD and 1/3-octave levels, rail->sleeper transmissibility.

Subscribes ``blocks``; every ``hop_s`` of message time publishes, per channel, a
``spectrum`` (PSD) and ``band_levels`` (PSD integration, and the IEC 61260-1 filter bank
when ``filter_bank`` is true), and for each rail/sleeper pair the H1 transmissibility and
coherence on ``transmissibility``; the filter bank's class check goes to /diagnostics.
"""
from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from std_msgs.msg import Header
from trackvib_msgs.msg import AccelerationBlock, BandLevels, Spectrum

from ..core.signal.bands import PsdBandIntegrator, band_set
from ..core.blocks import Block
from ..core.signal.filterbank import FilterBank
from ..core.signal.levels import level_db
from ..core.signal.spectra import StreamingWelch, WelchConfig
from .conversions import band_levels_to_msg, block_from_msg, spectrum_to_msg
from .params import ParamNode, ParamSpec
from .qos import stream_qos

SPECS = [
    ParamSpec("segment_length", 4096, "Welch segment length, samples (read-only: sizes the "
              "estimators).", 64, 1 << 20, read_only=True),
    ParamSpec("window", "hann", "Welch window.", choices=("hann", "hamming", "blackmanharris",
                                                          "flattop", "boxcar")),
    ParamSpec("hop_s", 1.0, "Interval between published spectra (message time), s; each "
              "estimate averages the data of one interval.", 0.05, 3600.0),
    ParamSpec("f_low_hz", 10.0, "Lowest 1/3-octave mid-band frequency, Hz.", 0.5, 20000.0),
    ParamSpec("f_high_hz", 10000.0, "Highest 1/3-octave mid-band frequency, Hz (capped at "
              "fs/2.5).", 1.0, 40000.0),
    ParamSpec("filter_bank", True, "Also publish IEC 61260-1 filter-bank band levels."),
    ParamSpec("queue_depth", 200, "History depth of the block subscription.", 10, 100000,
              read_only=True),
    ParamSpec("reliable", False, "Reliable instead of best-effort stream QoS.", read_only=True),
]


class _Station:
    def __init__(self, node: "SpectralNode", block: Block):
        p = node.p
        fs = block.sample_rate_hz
        self.key = (tuple(c.id for c in block.channels), fs)
        self.channels = block.channels
        rails = [i for i, c in enumerate(block.channels) if c.location.is_rail]
        supports = [i for i, c in enumerate(block.channels) if c.location.is_support]
        self.pairs = tuple((r, s) for r, s in zip(rails, supports))
        seg = min(p["segment_length"], 1 << int(np.log2(max(64, fs * p["hop_s"]))))
        self.config = WelchConfig(sample_rate_hz=fs, segment_length=seg, window=p["window"])
        self.welch = StreamingWelch(self.config, len(block.channels), self.pairs)
        f_high = min(p["f_high_hz"], fs / 2.5)
        nyq_band = self.config.resolution_hz * (seg // 2) / 1.13
        self.bands = band_set(min(p["f_low_hz"], f_high), min(f_high, nyq_band))
        self.integrator = PsdBandIntegrator(self.bands, self.config.resolution_hz, seg // 2 + 1)
        self.bank = FilterBank(fs, self.bands, len(block.channels)) if p["filter_bank"] else None
        self.grade = self.bank.grade(1) if self.bank else None
        self.window_start_ns = block.stamp_ns


class SpectralNode(ParamNode):
    def __init__(self, **kwargs):
        super().__init__("spectral", **kwargs)
        self.declare_specs(SPECS)
        qos = stream_qos(self.p["queue_depth"], self.p["reliable"])
        self.pub_spec = self.create_publisher(Spectrum, "spectrum", qos)
        self.pub_bands = self.create_publisher(BandLevels, "band_levels", qos)
        self.pub_tr = self.create_publisher(Spectrum, "transmissibility", qos)
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_subscription(AccelerationBlock, "blocks", self.on_block, qos)
        self.stations: dict[str, _Station] = {}
        self.published = 0

    def on_params_changed(self, names):
        self.stations.clear()        # rebuilt with the new settings on the next block

    def on_block(self, msg: AccelerationBlock) -> None:
        block = block_from_msg(msg)
        st = self.stations.get(block.station_id)
        if st is None or st.key != (tuple(c.id for c in block.channels), block.sample_rate_hz):
            st = self.stations[block.station_id] = _Station(self, block)
            self._diagnose(block.station_id, st)
        st.welch.feed(block.samples)
        if st.bank:
            st.bank.feed(block.samples)
        if (block.end_stamp_ns - st.window_start_ns) * 1e-9 >= self.p["hop_s"]:
            self._publish(block.station_id, st, block.end_stamp_ns)

    def _publish(self, station: str, st: _Station, stamp_ns: int) -> None:
        if st.welch.segments == 0:
            return
        psd = st.welch.psd()
        ms = st.integrator.mean_square(psd)
        span = (stamp_ns - st.window_start_ns) * 1e-9
        avg = st.welch.effective_averages
        overall = level_db(psd.sum(axis=1) * st.config.resolution_hz)
        fb = level_db(st.bank.mean_square()) if st.bank else None
        for c, ch in enumerate(st.channels):
            self.pub_spec.publish(spectrum_to_msg(stamp_ns, station, ch.id, psd[c], st.config,
                                                  avg, Spectrum.QUANTITY_PSD))
            self.pub_bands.publish(band_levels_to_msg(
                stamp_ns, station, ch.id, st.bands, level_db(ms[c]),
                BandLevels.METHOD_PSD_INTEGRATION, span, overall[c]))
            if fb is not None:
                self.pub_bands.publish(band_levels_to_msg(
                    stamp_ns, station, ch.id, st.bands, fb[c], BandLevels.METHOD_FILTER_BANK,
                    span, overall[c]))
        for k, (i, j) in enumerate(st.pairs):
            a, b = st.channels[i].id, st.channels[j].id
            self.pub_tr.publish(spectrum_to_msg(stamp_ns, station, a, st.welch.transmissibility(k),
                                                st.config, avg, Spectrum.QUANTITY_TRANSMISSIBILITY,
                                                b, unit="1"))
            self.pub_tr.publish(spectrum_to_msg(stamp_ns, station, a, st.welch.coherence(k),
                                                st.config, avg, Spectrum.QUANTITY_COHERENCE,
                                                b, unit="1"))
        st.welch.reset()
        if st.bank:
            st.bank.reset_levels()
        st.window_start_ns = stamp_ns
        self.published += 1

    def _diagnose(self, station: str, st: _Station) -> None:
        status = DiagnosticStatus(name=f"trackvib/{station}/filter_bank", hardware_id=station)
        if st.grade is None:
            status.level, status.message = DiagnosticStatus.OK, "filter bank off"
        else:
            ok = st.grade.passed
            status.level = DiagnosticStatus.OK if ok else DiagnosticStatus.WARN
            status.message = (f"IEC 61260-1 class 1 {'met' if ok else 'NOT met'}: worst margin "
                              f"{st.grade.worst_margin_db:.2f} dB over {len(st.grade.bands)} bands")
            status.values = [KeyValue(key=f"{b.mid_hz:.1f} Hz margin dB",
                                      value=f"{b.worst_margin_db:.2f}") for b in st.grade.bands]
        self.pub_diag.publish(DiagnosticArray(header=Header(stamp=self.get_clock().now().to_msg()),
                                              status=[status]))
