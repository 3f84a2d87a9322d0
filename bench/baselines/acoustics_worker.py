"""Baseline worker, run in the python-acoustics venv: its Filterbank on 31 bands 10 Hz-10 kHz.

Usage: acoustics_worker.py N_CHANNELS SECONDS FS REPEATS  -> JSON {"msamples_per_s": x}
"""
import json
import sys
import time

import numpy as np
from acoustics.signal import Filterbank, OctaveBand

n_ch, seconds, fs, repeats = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
x = np.random.default_rng(1).standard_normal((n_ch, int(fs * seconds)))
times = []
for _ in range(repeats):
    t0 = time.perf_counter()
    bank = Filterbank(OctaveBand(fstart=10.0, fstop=10000.0, fraction=3), sample_frequency=fs)
    for ch in x:
        list(bank.lfilter(ch))
    times.append(time.perf_counter() - t0)
print(json.dumps({"msamples_per_s": x.size / sorted(times)[len(times) // 2] / 1e6}))
