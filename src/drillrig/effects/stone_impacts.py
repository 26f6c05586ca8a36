"""Stone impacts at the openers: short draft and lift pulses from buried stones.

Physics
-------
A hoe opener working 25-50 mm deep meets stones now and then.  The tip pushes the stone
forward and rides up over it: a short collision (milliseconds) whose horizontal impulse is of
the order of the momentum given to the stone, (1 + e) m_s v (e the restitution), and whose
vertical impulse lifts the tip.  Stones are scattered in the field, so impacts arrive at
random positions (Poisson in distance); at higher speed they arrive more often per second and
each is harder, so the force process' variance grows like v^3 and the response shows a
broadband excess that grows with speed, with rare large events (a heavy-tailed, high-kurtosis
signal, unlike the Gaussian terrain response).

Model
-----
Per opener, impacts at Poisson positions (``stones_per_m``) along its path; stone masses
m_s ~ Exponential(``mean_stone_mass_kg``); each impact a half-sine force pulse of duration
``pulse_duration_s`` with horizontal impulse J_x = (1 + e) m_s v, e = 0.5, acting rearward
(against travel, on opener_k_x) and vertical impulse ``vertical_ratio`` J_x upward (on
opener_k_z).  The discrete pulse is normalised so that its sum times dt is exactly the
impulse.  By Campbell's theorem the added mean draft is rate v E[J_x] (rate v: impacts per
second).

Range
-----
Each parameter's range holds with the others at their defaults (tests/effects/test_effect_ranges.py).
Not all upper bounds at once at high speed: stones of 20 kg mean mass every half metre, met at
4.4 m/s with twice the impulse upward (~260 N s on a row unit, about 2.3 kN on average), throw
the row units beyond their travel and the run stops ("left its range", at the same moment with
half the time step: the machine's end, not a numerical instability).  A real opener trips or
breaks there; the model has no trip mechanism.  The same holds for single stones: at a mean of
20 kg the exponential tail holds stones of 100 kg and more (one in 150), and over a run of tens
of seconds at 4.4 m/s one such hit (a pulse above 100 kN) can throw a row unit out of its travel;
the run stops saying so ("an effect's force on it reached ... kN").  With a 10-kg mean none of
twelve 40-s runs at 3.3-4.4 m/s on the packaged baseline did.

References: the thesis lists stone impacts among the candidate missing effects (DESIGN.md §7);
impact mechanics: Goldsmith (1960), Impact: the theory and physical behaviour of colliding
solids (half-sine contact pulses, restitution).
"""
from __future__ import annotations

import numpy as np

from drillrig.effects._events import poisson_positions, ramped_in_from_m
from drillrig.simulation.effects import Effect

RESTITUTION = 0.5     # stone-steel collision in soil: partly plastic


def half_sine_pulse(n_samples: int, dt_s: float, impulse_ns: float) -> np.ndarray:
    """Half-sine force samples (N) spanning ``n_samples`` steps whose sum x dt is ``impulse_ns``."""
    shape = np.sin(np.pi * (np.arange(n_samples) + 0.5) / n_samples)
    return impulse_ns * shape / (shape.sum() * dt_s)


class StoneImpacts(Effect):
    """Half-sine draft and lift pulses at the openers at Poisson positions (stones)."""

    name = "stone_impacts"
    description = "impulsive draft and lift at the openers from buried stones"
    parameters = {
        "stones_per_m": (0.05, 0.0, 2.0, "1/m"),         # encounters per m of travel, per opener
        "mean_stone_mass_kg": (1.0, 0.0, 20.0, "kg"),    # exponential mass distribution
        "pulse_duration_s": (0.01, 0.005, 0.1, "s"),     # collision time (>= 2 kernel steps)
        "vertical_ratio": (0.5, 0.0, 2.0, ""),           # vertical / horizontal impulse
    }

    def apply(self, inputs, params, conditions, rng):
        v, dt, n_steps = conditions.speed_mps, inputs.dt_s, inputs.n_steps
        n_pulse = max(int(round(params["pulse_duration_s"] / dt)), 2)
        for k in (1, 2, 3):
            # distance travelled by the opener; the first TAPER length is the static start
            track = f"opener_{k}"
            start_m = ramped_in_from_m(inputs, track) - float(inputs.x_m[np.flatnonzero(inputs.taper[track] > 0)[0]])
            s_m = poisson_positions(rng, params["stones_per_m"], start_m, v * n_steps * dt)
            mass = rng.exponential(params["mean_stone_mass_kg"], s_m.size)
            fx = np.zeros(n_steps + n_pulse)
            for i0, m_s in zip(np.round(s_m / (v * dt)).astype(int), mass):
                fx[i0:i0 + n_pulse] += half_sine_pulse(n_pulse, dt, (1.0 + RESTITUTION) * m_s * v)
            inputs.add_external_force(f"opener_{k}_x", -fx[:n_steps])                         # rearward
            inputs.add_external_force(f"opener_{k}_z", params["vertical_ratio"] * fx[:n_steps])  # lifts the tip
