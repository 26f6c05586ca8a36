"""Shared pieces of the event-type effects: Poisson events in distance and pulse shapes."""
from __future__ import annotations

import numpy as np


def ramped_in_from_m(inputs, track: str) -> float:
    """First grid position at which ``track``'s terrain is fully faded in (the wheels and
    tools start at rest on flat soil; events before this point would hit the static start)."""
    full = np.flatnonzero(inputs.taper[track] >= 1.0)
    return float(inputs.x_m[full[0]]) if full.size else float(inputs.x_m[-1])


def poisson_positions(rng: np.random.Generator, rate_per_m: float, x_lo: float, x_hi: float) -> np.ndarray:
    """Event positions of a homogeneous Poisson process of ``rate_per_m`` on [x_lo, x_hi), sorted."""
    n = rng.poisson(rate_per_m * max(x_hi - x_lo, 0.0))
    return np.sort(rng.uniform(x_lo, x_hi, n))


def add_hann_bumps(x: np.ndarray, centres, heights, lengths) -> np.ndarray:
    """Sum of raised-cosine bumps (height h, base length L, centred at c) on the sorted grid ``x``."""
    dz = np.zeros_like(x)
    for c, h, ln in zip(centres, heights, lengths):
        i0, i1 = np.searchsorted(x, (c - ln / 2, c + ln / 2))
        dz[i0:i1] += h * 0.5 * (1.0 + np.cos(2.0 * np.pi * (x[i0:i1] - c) / ln))
    return dz
