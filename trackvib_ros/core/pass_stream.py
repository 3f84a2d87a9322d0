"""Streaming pass-by detection over a block stream (the same code live and offline).

Blocks of one station are appended to a rolling buffer of at most ``max_buffer_s``; the
reference (rail) channel's envelope is kept window by window (windows continue across
blocks). Every ``check_every_s`` of new data the envelope is searched for passes
(passby.passes_in_envelope); a pass is complete once it ended at least ``merge_gap_s``
before the newest data, and is emitted once, with the samples of every channel over it.
A gap in the stream (a stamp that does not continue the previous block) restarts the
buffer: no pass is ever stitched across missing data.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .blocks import Block
from .passby import PassBy, PassbyConfig, passes_in_envelope


@dataclass(frozen=True)
class CompletedPass:
    pass_id: int
    start_ns: int
    end_ns: int
    axle_times_ns: tuple[int, ...]
    speed_m_s: float
    speed_std_m_s: float
    sample_rate_hz: float
    channel_ids: tuple[str, ...]
    samples: np.ndarray          # (channels, n) over [start, end], m/s^2
    detection: PassBy


class PassStream:
    def __init__(self, config: PassbyConfig = PassbyConfig(), max_buffer_s: float = 90.0,
                 check_every_s: float = 0.5, stamp_tolerance_s: float = 0.002,
                 reference: int = 0) -> None:
        self.config = config
        self.max_buffer_s = max_buffer_s
        self.check_every_s = check_every_s
        self.stamp_tolerance_s = stamp_tolerance_s
        self.reference = reference
        self.next_pass_id = 1
        self.restarts = 0
        self._reset(None)

    def _reset(self, block: Block | None) -> None:
        self._chunks: list[np.ndarray] = []
        self._n = 0
        self._start_ns = block.stamp_ns if block else 0
        self._fs = block.sample_rate_hz if block else 0.0
        self._ids = tuple(c.id for c in block.channels) if block else ()
        self._env: list[float] = []
        self._carry = np.empty(0)
        self._expected_ns: int | None = None
        self._since_check = 0
        self._emitted_until_s = -np.inf

    @property
    def window_samples(self) -> int:
        return max(1, int(round(self.config.window_s * self._fs)))

    def feed(self, block: Block, reference: int | None = None) -> list[CompletedPass]:
        ref = self.reference if reference is None else reference
        ids = tuple(c.id for c in block.channels)
        continues = (self._expected_ns is not None and ids == self._ids and
                     block.sample_rate_hz == self._fs and
                     abs(block.stamp_ns - self._expected_ns) * 1e-9 <= self.stamp_tolerance_s)
        if not continues:
            if self._expected_ns is not None:
                self.restarts += 1
            self._reset(block)
        self._expected_ns = block.end_stamp_ns
        x = block.samples.astype(np.float64)
        self._chunks.append(x)
        self._n += x.shape[1]
        self._append_envelope(x[ref])
        self._since_check += x.shape[1]
        out = []
        if self._since_check >= self.check_every_s * self._fs:
            self._since_check = 0
            out = self._check()
            self._trim()
        return out

    def _append_envelope(self, ref: np.ndarray) -> None:
        n = self.window_samples
        y = np.concatenate([self._carry, ref])
        k = y.size // n
        if k:
            w = y[:k * n].reshape(k, n)
            self._env.extend(np.sqrt(np.mean((w - w.mean(axis=1, keepdims=True)) ** 2, axis=1)))
        self._carry = y[k * n:]

    def _check(self) -> list[CompletedPass]:
        env = np.asarray(self._env)
        if env.size < 10:
            return []
        dt = self.window_samples / self._fs
        buffer_end_s = env.size * dt
        out = []
        for p in passes_in_envelope(env, dt, self.config):
            if p.end_s > buffer_end_s - self.config.merge_gap_s or p.start_s <= \
                    self._emitted_until_s or p.start_s <= 0:
                continue   # still running, already emitted, or cut by the buffer start
            out.append(self._complete(p))
            self._emitted_until_s = p.end_s
        return out

    def _complete(self, p: PassBy) -> CompletedPass:
        data = np.concatenate(self._chunks, axis=1)
        self._chunks = [data]
        i0, i1 = int(p.start_s * self._fs), int(p.end_s * self._fs)
        to_ns = lambda s: self._start_ns + int(round(s * 1e9))   # noqa: E731
        cp = CompletedPass(self.next_pass_id, to_ns(p.start_s), to_ns(p.end_s),
                           tuple(to_ns(t) for t in p.axle_times_s), p.speed_m_s,
                           p.speed_std_m_s, self._fs, self._ids, data[:, i0:i1].copy(), p)
        self.next_pass_id += 1
        return cp

    def _trim(self) -> None:
        excess_s = self._n / self._fs - self.max_buffer_s
        if excess_s <= 0:
            return
        # drop whole windows from the front, keeping envelope and samples aligned
        n_win = int(excess_s * self._fs) // self.window_samples
        drop = n_win * self.window_samples
        if drop <= 0:
            return
        data = np.concatenate(self._chunks, axis=1)[:, drop:]
        self._chunks = [data]
        self._n = data.shape[1]
        self._env = self._env[n_win:]
        shift_s = drop / self._fs
        self._start_ns += int(round(shift_s * 1e9))
        self._emitted_until_s -= shift_s
