"""Latency statistics shared by the benchmark scripts."""

from __future__ import annotations

import numpy as np


def latency_stats(samples_s) -> dict:
    """Median and 95th percentile (milliseconds) of a list of durations in seconds."""
    ms = np.asarray(samples_s, dtype=np.float64) * 1000.0
    return {"median_ms": round(float(np.median(ms)), 2), "p95_ms": round(float(np.percentile(ms, 95)), 2), "n": len(ms)}
