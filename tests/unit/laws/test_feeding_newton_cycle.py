"""The paper-route clamp solve does not cycle: safeguarded Newton against scipy's brentq.

The batch Newton of ``adhesion_coefficient_batch`` once bounced between two points on
either side of the root and returned a depth 26 % off after 100 evaluations, silently
(design 2675 of a 4,000-design random sweep). The bisection safeguard of
``feeding._increasing_roots`` (a Newton step is replaced by the bracket's midpoint when
the last evaluation neither halved |g| nor halved the bracket) must converge there, and
on any design agree with an independent brentq root of the same residual
``σ⊥·ΣA_t(h0) − F_s``. Both stop at ~1e-12 relative, so 1e-9 relative is asserted.

Numbers the fix moved (measured against the tree before it, a2bcb75):
- the 4,000-design random sweep (/tmp/imports_tools/batch_dump.py's designs): 3,728
  depths bit-identical, 271 within 6.5e-12 relative (a bisection step now and then where
  Newton made slow progress), and design 2675 from 0.006965 m (wrong) to 0.005534 m;
- studies/optimise.yaml and studies/sobol.yaml: optimum bit-identical; Sobol indices
  and statistics within 3.1e-11 relative;
- studies/robust.yaml: scenario depths move by <= 1.3e-12 relative, yet SLSQP on the
  finite-difference, sample-based objective takes another path: fresh-sample P(stall)
  0.2046 -> 0.2214, sample mean traction margin 9,618 -> 7,857 N (the robust route is
  that sensitive; its design was infeasible before and after).
"""

import numpy as np
from hypothesis import assume, given, reject, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from headopt.laws.feeding import (
    RollerGeometry,
    adhesion_coefficient_batch,
    roller_contact_areas,
    spike_clamp_capacity,
)
from headopt.laws.feeding.roots import _increasing_roots

SIGMA_PERP = 2.2e7
SIGMA_PAR = 1.2e7


def _brentq_depth(fs, trunk, roller):
    def g(h):
        return SIGMA_PERP * roller_contact_areas(h, trunk, roller)[0] - fs
    return brentq(g, 1e-15, float(roller.spike_height), xtol=1e-16, rtol=1e-15, maxiter=500)


def test_the_cycling_design_converges_to_the_brentq_root():
    roller = RollerGeometry(diameter=0.15772212723484463, width=0.2503941258897181, rows=27,
                            spikes_per_row_odd=3, spikes_per_row_even=2,
                            phase=-0.20513765889838453, spike_diameter=0.019365724701898113,
                            spike_height=0.014306117261287003,
                            front_cut_angle=0.2703803244668614,
                            back_cut_angle=0.814263860390442)
    fs, trunk = 5578.994198420028, 0.3744524382509644
    batch = adhesion_coefficient_batch(fs, trunk, roller, SIGMA_PERP, SIGMA_PAR)
    h0 = float(batch.reference_depth[0])
    expected = _brentq_depth(fs, trunk, roller)
    assert abs(expected - 0.005534) < 1e-6  # the root the bug report gives
    assert abs(h0 - expected) <= 1e-9 * expected, (h0, expected)  # was 0.006965


def test_newton_two_cycle_of_arctan_is_broken_by_bisection():
    # Newton on arctan(x) from x0 ~ 1.3917452 alternates between +-x0 forever (the
    # classic two-cycle); the slope is positive and every step lies inside the bracket
    # [-2, 2], so only the progress safeguard can stop it
    x0 = 1.3917452002707350

    def residual(x, active):
        return np.arctan(x[active]), 1.0 / (1.0 + x[active] ** 2)

    root = _increasing_roots(residual, np.array([-2.0]), np.array([2.0]),
                             np.array([np.arctan(-2.0)]), np.array([np.arctan(2.0)]),
                             np.array([x0]), np.array([0]), np.ones(1), np.full(1, 4.0),
                             1e-14, 100)
    assert abs(root[0]) < 1e-13


@settings(max_examples=60, deadline=None)
@given(diameter=st.floats(0.12, 0.40), width=st.floats(0.15, 0.30),
       rows=st.integers(12, 40), odd=st.integers(1, 5), even=st.integers(1, 5),
       phase=st.floats(-0.3, 0.3), spike_d=st.floats(0.012, 0.024),
       spike_h=st.floats(0.008, 0.020), front=st.floats(0.2, 0.6), back=st.floats(0.7, 1.2),
       load=st.floats(0.02, 0.98), trunk=st.floats(0.08, 0.6))
def test_batch_depth_matches_brentq(diameter, width, rows, odd, even, phase, spike_d,
                                    spike_h, front, back, load, trunk):
    try:
        roller = RollerGeometry(diameter=diameter, width=width, rows=rows,
                                spikes_per_row_odd=odd, spikes_per_row_even=even, phase=phase,
                                spike_diameter=spike_d, spike_height=spike_h,
                                front_cut_angle=front, back_cut_angle=back)
    except ValueError:
        reject()  # not a valid spike (e.g. its front face drops below the drum)
    cap = float(spike_clamp_capacity(trunk, roller, SIGMA_PERP))
    assume(cap > 0)  # some spike reaches the trunk
    fs = load * cap  # strictly inside the spikes' capacity

    def g_at(h):
        return SIGMA_PERP * roller_contact_areas(h, trunk, roller)[0] - fs
    # the independent route needs a sign change on (0, hs) (the law's own bracket)
    assume(g_at(1e-15) < 0 < g_at(float(roller.spike_height)))
    batch = adhesion_coefficient_batch(fs, trunk, roller, SIGMA_PERP, SIGMA_PAR)
    h0 = float(batch.reference_depth[0])
    expected = _brentq_depth(fs, trunk, roller)
    # where sum A_t is flat (a fully embedded row) the root is an interval: compare g
    g = SIGMA_PERP * roller_contact_areas(h0, trunk, roller)[0] - fs
    assert abs(h0 - expected) <= 1e-9 * expected or abs(g) <= 1e-9 * fs, (h0, expected, g)
