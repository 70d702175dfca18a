"""The EDMD's record of what the particles exchange with the base (beads and floor).

Conservation laws that hold exactly in a chute whose particle-particle collisions are elastic:
every kinetic energy lost is lost at the base, and the particles' x-momentum changes only by
gravity and the base's impulse.
"""

import math

import numpy as np

from hardspheres import _edmd_kernels as K
from hardspheres.edmd import chute_system


def _chute(e_pp: float, e_base: float, seed: int = 5):
    return chute_system(
        n1=40,
        n2=40,
        radius_ratio=1.0,
        density_ratio=0.5,
        restitution=e_pp,
        restitution_base=e_base,
        beta_deg=20.0,
        box_width=10.0,
        base_bead_radius=0.5,
        base_layout="square",
        lid_height=None,
        seed=seed,
        base_spacing=1.4,
    )


def test_with_elastic_pairs_every_loss_is_a_base_loss_and_momentum_balances():
    sys_ = _chute(1.0, 0.8)
    m = sys_.mass
    p0 = float(m @ sys_.vel[:, 0])
    sys_.run(t_stop=30.0)
    sys_.synchronize()
    fs = sys_.fstats
    assert fs[K.F_BASE_N] > 500  # the bed has been hitting the base
    # energy: all dissipation happens at the base (pairs are elastic) ...
    assert math.isclose(-fs[K.F_BASE_DE], fs[K.F_ELOSS], rel_tol=1e-12)
    # ... and x-momentum: P_x(t) - P_x(0) = M g sin(beta) t + (base impulse along x)
    p1 = float(m @ sys_.vel[:, 0])
    gravity = m.sum() * math.sin(math.radians(20.0)) * sys_.time
    assert math.isclose(p1 - p0, gravity + fs[K.F_BASE_DPX], rel_tol=1e-9, abs_tol=1e-9)
    assert fs[K.F_BASE_DPX] < 0  # the base drags the flow


def test_elastic_base_exchanges_no_energy_but_momentum():
    sys_ = _chute(0.9, 1.0)
    sys_.run(t_stop=20.0)
    sys_.synchronize()
    fs = sys_.fstats
    assert abs(fs[K.F_BASE_DE]) < 1e-12 * max(1.0, fs[K.F_ELOSS])
    assert fs[K.F_ELOSS] > 0  # the pairs dissipate
    assert np.isfinite(fs[K.F_BASE_VX] / fs[K.F_BASE_N])
