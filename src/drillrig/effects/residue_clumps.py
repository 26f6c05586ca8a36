"""Plant residue clumps passing under the packer wheels (thesis §4.3.3, Figs. 4.14-4.18).

Physics
-------
In minimum-tillage fields straw left on the surface collects on the front of the hoe opener,
is released as a clump, passes alongside the opener and under the packer wheel, and lifts the
row unit (the thesis' video at 2.2 m/s, Figs. 4.16-4.18); the packer then meets the bump the
lifted opener left behind (the opener-packer feedback of Eq. 3.3).  The thesis' model had no
residue; §5.2 suggests that, as far as the row unit is concerned, residue may act as a larger
effective terrain input to the packer wheels.  That is what this effect adds.

Model
-----
Per row unit, independent clumps along the packer track: a homogeneous Poisson process in
distance (``clumps_per_m``), each clump a raised-cosine bump of height h ~ Gamma(shape 2,
mean ``mean_height_m``) and base length L ~ U(0.5, 1.5) x ``mean_length_m``.  The bumps are
added to the packer tracks' ``extra_height`` (so they are compressed by the packer like soil,
with the tilled soil's pressure-sinkage law, and are seen once: the opener does not meet them).
By Campbell's theorem the added height has mean rate E[h] E[L]/2 and variance
rate E[h^2] E[L] 3/8 (the integral of a raised cosine squared is 3L/8), E[h^2] = 1.5 mean^2.

Because the clumps are spatial, their temporal content scales with speed: at higher speed
the same bumps arrive faster and drive the row unit harder (broadband excess growing with
speed), the diagnostic signature §4.3.3 suggests.

Range
-----
Each parameter's range holds with the others at their defaults (tests/effects/test_effect_ranges.py).
Not all upper bounds at once: 5 clumps per metre, 1.5 m long, overlap 7.5-fold into a mat about
0.3 m deep, which is no longer clumps; on it the row units rise beyond their travel and the run
stops ("ru_link_1 left its range", at the same moment with half the time step: the machine's
end, not a numerical instability).  Keep ``clumps_per_m * mean_length_m`` (the share of the
track covered) below about 1.  At the top of ``mean_height_m`` (8 cm; the gamma tail holds clumps
of 25 cm) and 4.4 m/s a row unit on the thesis diagnosis' second-round baseline (packer tires
stiff and lightly damped) was thrown out of its travel after 10 s, at the same moment with half
the step; the run stops saying what the row unit did.

References: thesis §4.3.3 and §5.2; Figs. 4.14-4.18.
"""
from __future__ import annotations

from drillrig.effects._events import add_hann_bumps, poisson_positions, ramped_in_from_m
from drillrig.simulation.effects import Effect

GAMMA_SHAPE = 2.0          # clump heights: many small, some large (E[h^2] = (1 + 1/shape) mean^2)
LENGTH_SPREAD = 0.5        # lengths uniform within +-50 % of the mean


class ResidueClumps(Effect):
    """Residue clumps: random raised-cosine bumps on each packer track (thesis 4.3.3)."""

    name = "residue_clumps"
    description = "plant residue clumps passing under the packer wheels (thesis 4.3.3)"
    parameters = {
        "clumps_per_m": (0.2, 0.0, 5.0, "1/m"),            # Poisson rate in distance, per row unit
        "mean_height_m": (0.008, 0.0, 0.08, "m"),          # mean clump height above the packer track
        "mean_length_m": (0.3, 0.05, 1.5, "m"),            # mean base length along travel
    }

    def apply(self, inputs, params, conditions, rng):
        x = inputs.x_m
        mean_h, mean_l = params["mean_height_m"], params["mean_length_m"]
        for k in (1, 2, 3):
            # clumps only where the opener's terrain is faded in: the packer starts behind it
            x_lo = ramped_in_from_m(inputs, f"opener_{k}")
            centres = poisson_positions(rng, params["clumps_per_m"], x_lo, float(x[-1]))
            heights = rng.gamma(GAMMA_SHAPE, mean_h / GAMMA_SHAPE, centres.size)
            lengths = mean_l * rng.uniform(1.0 - LENGTH_SPREAD, 1.0 + LENGTH_SPREAD, centres.size)
            inputs.add_height(f"packer_{k}", add_hann_bumps(x, centres, heights, lengths))
