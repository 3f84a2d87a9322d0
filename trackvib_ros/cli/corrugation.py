"""``trackvib corrugation FILE... --fs HZ --speed-kmh V [--baseline FILE...] [--json]``.

Per file and channel: dominant peaks with wavelengths, EN 13231 band RMS, the corrugation
risk in [0, 1] with its terms, and a verdict (``corrugated`` when risk >= --risk-warning,
0.5 by default, as the risk_warning parameter). Baseline
files (known-normal sections) set the normal 1/3-octave levels.
"""
from __future__ import annotations

from ..core.pipeline.corrugation import judge_records
from ..io.arrays import load_table


def add_parser(sub) -> None:
    p = sub.add_parser("corrugation", help="corrugation analysis of CSV/NPY recordings")
    p.add_argument("files", nargs="+")
    p.add_argument("--fs", type=float, help="sample rate, Hz (default: from the time column)")
    sp = p.add_mutually_exclusive_group()
    sp.add_argument("--speed-kmh", type=float, help="train speed, km/h")
    sp.add_argument("--speed-column", help="column holding the speed (km/h unless its header "
                                           "says m/s; default: the recognised speed column)")
    p.add_argument("--columns", help="comma-separated columns to analyse (default: every "
                                     "acceleration column; time, position, speed and "
                                     "constant columns are recognised and left out)")
    p.add_argument("--decimal", choices=(".", ","), default=".", help="decimal mark of a CSV")
    p.add_argument("--baseline", nargs="*", default=[], help="known-normal recordings")
    p.add_argument("--preset", help="track preset whose resonances are matched")
    p.add_argument("--segment", type=int, help="Welch segment length, samples")
    p.add_argument("--risk-warning", type=float, default=0.5,
                   help="risk from which a channel is 'corrugated' (the risk_warning "
                        "parameter, default 0.5)")
    p.add_argument("--min-tone-db", type=float, default=40.0,
                   help="a peak counts as a tone only from this level, dB re 1e-6 m/s^2 "
                        "(the min_tone_level_db parameter, default 40)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def _columns(path, args):
    """(name, samples, speed m/s, sample rate Hz) of the file's acceleration columns (or
    those named in --columns)."""
    table = load_table(path, args.decimal)
    fs = table.sample_rate_hz(args.fs)
    if args.speed_kmh is not None:
        v = args.speed_kmh / 3.6
    else:
        v = table.speed_m_s(args.speed_column)
        if v is None:
            raise ValueError(f"{path}: no speed column: give --speed-kmh or --speed-column")
    for n in table.signals(args.columns.split(",") if args.columns else None):
        yield n, table.column(n), v, fs


def _channels(paths, args):
    rates = set()
    for path in paths:
        for n, x, v, fs in _columns(path, args):
            rates.add(fs)
            if len(rates) > 1:
                raise ValueError(f"{path}: sample rate {fs:g} Hz differs from the other files'")
            yield path, n, x, v


def _rate(args) -> float:
    for path in args.files:
        return load_table(path, args.decimal).sample_rate_hz(args.fs)
    raise ValueError("no file")


def _record_json(r) -> dict:
    a = r.analysis
    return {"file": r.file, "channel": r.channel, "speed_m_s": r.speed_m_s,
            "peaks": [{"frequency_hz": p.frequency_hz, "wavelength_m": p.wavelength_m,
                       "level_db_re_1e-6_m_s2": p.level_db, "snr_db": p.snr_db,
                       "polygon_order": p.polygon_order,
                       "nearest_resonance": p.nearest_resonance} for p in a.peaks],
            "wavelength_bands": [{"lower_m": lo, "upper_m": hi, "rms_m_s2": v} for lo, hi, v in
                                 zip(a.band_lower_m, a.band_upper_m, a.band_rms_m_s2)],
            "risk": r.risk.value, "risk_terms": dict(r.risk.terms),
            "verdict": "corrugated" if r.corrugated else "normal"}


def run(args) -> int:
    from ..core.validate import require_number
    from ..io.jsonio import dumps

    if args.fs is not None:
        require_number("--fs", args.fs, 0, 10e6, "Hz", open_low=True)
    if args.speed_kmh is not None:
        require_number("--speed-kmh", args.speed_kmh, 0, 540, "km/h", open_low=True)
    if args.segment is not None:
        require_number("--segment", args.segment, 16, 1 << 24, "samples", integer=True)

    resonances = None
    if args.preset:
        from ..core.pipeline.config import TwinConfig
        from ..core.pipeline.passes import corrugation_resonances
        from ..core.pipeline.twin import TwinStage
        from ..core.track.presets import preset
        resonances = corrugation_resonances(
            TwinStage(TwinConfig(), preset(args.preset)).resonances.items())
    baseline, verdicts = judge_records(
        _channels(args.files, args), _rate(args), _channels(args.baseline, args),
        resonances=resonances, segment_length=args.segment, risk_warning=args.risk_warning,
        min_tone_level_db=args.min_tone_db)
    out = [_record_json(r) for r in verdicts]
    if args.json:
        print(dumps({"baseline_records": baseline.passes, "results": out}, indent=2))
    else:
        for r in out:
            top = r["peaks"][0] if r["peaks"] else None
            peak = (f"{top['frequency_hz']:.2f} Hz / {top['wavelength_m'] * 1e3:.1f} mm, snr "
                    f"{top['snr_db']:.1f} dB" if top else "no peak")
            print(f"{r['file']} [{r['channel']}]: {r['verdict']:10s} risk {r['risk']:.2f}  {peak}")
    return 1 if any(r.corrugated for r in verdicts) else 0
