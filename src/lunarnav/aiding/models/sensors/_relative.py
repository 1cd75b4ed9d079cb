"""Rows measured against a cloned pose (family ``relative_position``): the visual odometry's
baselines and the zero-displacement update's rests (:mod:`lunarnav.aiding.models.rover`).

Both measure the ground-fixed displacement from the clone at ``k0`` to ``k1`` in the clone's
body axes, ``C_bi(t0) (Rz(-w (t1 - t0)) r_i(t1) - r_i(t0))``, against the six augmented clone
states :data:`VO_CLONE_STATES` (stochastic cloning, Roumeliotis & Burdick 2002, ICRA).
"""

import numpy as np

from lunarnav.aiding.models.sensors._spec import no_extra
from lunarnav.core.constants import OMEGA_MOON

__all__ = ["VO_CLONE_STATES", "relative_parameters", "relative_rows"]

#: The clone of the pose, position then attitude error, that the relative-position rows measure
#: against: the visual odometry's at each baseline start, the zero-displacement update's at the
#: start of each rest (one set of states for both: :func:`lunarnav.aiding.models.sensors.zdu.clone_plan`).
VO_CLONE_STATES = tuple(f"vo_clone_{q}_{a}" for q in ("dr", "psi") for a in "xyz")


def relative_rows(ctx, k0, k1, sig, ty):
    """Rows of the ground-fixed displacement from the clone at ``k0`` to ``k1`` in the
    clone's body axes (the visual odometry's and the zero-displacement update's)."""
    names, dt, C_bi, track = ctx.names, ctx.dt, ctx.C_bi, ctx.track
    clone = [names.index(c) for c in VO_CLONE_STATES]
    ang = -OMEGA_MOON * (k1 - k0) * dt
    ca, sa = np.cos(ang), np.sin(ang)
    rot = np.zeros((k1.size, 3, 3))  # Rz(-w (t1 - t0))
    rot[:, 0, 0], rot[:, 0, 1], rot[:, 1, 0], rot[:, 1, 1], rot[:, 2, 2] = ca, -sa, sa, ca, 1.0
    D = np.einsum("nij,nj->ni", rot, track.r_i[k1]) - track.r_i[k0]
    for axis in range(3):
        c = C_bi[k0, axis, :]  # start body axis, inertial components
        hn = np.zeros((k1.size, 9))
        hn[:, 0:3] = np.einsum("nj,nji->ni", c, rot)  # c^T Rz on dr(t1)
        idx, val = no_extra(k1.size, ctx.K)
        idx[:, 0:6] = clone
        val[:, 0:3] = -c  # on the cloned dr(t0)
        val[:, 3:6] = np.cross(D, c)  # on the cloned psi(t0): c_nav = c + c x psi
        ctx.add(k1, ty, hn, idx, val, sig, axis)


def relative_parameters(track, sched, k, axis):
    """``rs`` the start's body axis; ``vs[0]`` the sample the clone was taken at (the latest
    copy of :data:`VO_CLONE_STATES` before ``k``)."""
    st = sched.states
    starts = np.unique(st.copy_step[st.copy_dst == st.index(VO_CLONE_STATES[0])])
    vs = np.zeros((k.size, 3))
    vs[:, 0] = starts[np.searchsorted(starts, k) - 1]
    return np.eye(3)[axis], vs
