"""Acceleration recordings as CSV or NPY files: one column per channel, m/s^2.

CSV: comma, semicolon, tab or space separated; an optional first row of channel names.
NPY: a 2-D array (samples, channels) or 1-D (one channel).
"""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from ..core.errors import InputError


def load_columns(path: str | Path) -> tuple[np.ndarray, list[str]]:
    """(samples of shape (channels, n), channel names) from a CSV or NPY file."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    if path.suffix.lower() == ".npy":
        try:
            data = np.load(path, allow_pickle=False)
        except (ValueError, OSError) as exc:
            raise InputError(f"{path}: not a readable .npy array ({exc})") from None
        if data.ndim == 1:
            data = data[:, None]
        if data.ndim != 2:
            raise InputError(f"{path}: expected a 2-D array (samples, channels), got {data.shape}")
        names = [f"ch{i}" for i in range(data.shape[1])]
    else:
        data, names = _read_csv(path)
    if not np.issubdtype(data.dtype, np.number):
        raise InputError(f"{path}: numeric data expected, got {data.dtype}")
    data = data.astype(np.float64, copy=False)
    if data.shape[0] == 0:
        raise InputError(f"{path}: no samples")
    return np.ascontiguousarray(data.T), names


def _read_csv(path: Path) -> tuple[np.ndarray, list[str]]:
    text = path.read_text(encoding="utf-8", errors="replace")
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise InputError(f"{path}: empty file")
    try:
        dialect = csv.Sniffer().sniff(lines[0], delimiters=",;\t ")
        delim = dialect.delimiter
    except csv.Error:
        delim = ","
    rows = list(csv.reader(lines, delimiter=delim, skipinitialspace=True))
    names = None
    try:
        [float(v) for v in rows[0] if v != ""]
    except ValueError:
        names, rows = [v.strip() for v in rows[0]], rows[1:]
    try:
        data = np.array([[float(v) for v in r if v != ""] for r in rows], dtype=float)
    except ValueError as exc:
        raise InputError(f"{path}: non-numeric value ({exc})") from None
    if data.ndim != 2:
        raise InputError(f"{path}: rows have different numbers of columns")
    names = names if names and len(names) == data.shape[1] else \
        [f"ch{i}" for i in range(data.shape[1])]
    return data, names
