"""Upper bounds of the terrain: its height over blocks of cells, and the highest elevation it can reach.

A source's height at a point is its Catmull-Rom interpolation of the 4 x 4 nodes around the
point's cell (:func:`lunarnav.terrain._interp_kernel.height_at`): weights ``w_ab = wx_a wy_b``
summing to one, whose absolute values sum to at most ``1.25^2`` (each 1-D set of weights at
most 1.25, at t = 0.5), so the negative ones sum to at most 0.28125 and the height is at most
``max + 0.28125 (max - min)`` of those nodes; a stack blends its sources with weights in
[0, 1] (a convex combination, :func:`lunarnav.terrain._interp_kernel.stack_height`), never
above the highest of them. :class:`HeightBlocks` keeps, per source and block of cells
(about 1 km; a cylindrical grid's blocks as many columns wider as its columns narrow at the
region's latitude), ``max + 0.3 (max - min)`` of the nodes any point of the block reads (NaN
nodes aside: a point that reads one is not covered by that source) and a cap (centre,
angular radius) holding the block's points on the sphere; a block where a source of higher
priority answers alone (weight 1, :func:`_answered_by`) is left out, its heights never read.

Seen from an observer at radius ``H0`` the elevation of a point at radius ``rho`` and central
angle theta from the observer's vertical is ``g = atan2(rho cos theta - H0, rho sin theta)``
(``docs/physics.md``, terrain): increasing in ``rho`` (d tan g / d rho = ``H0 / (rho^2 sin
theta)``) and in theta unimodal, largest at ``cos theta* = min(rho / H0, 1)``. Over a block
the points' theta lies in ``[theta_c - radius, theta_c + radius]``, so :func:`ray_bounds`
bounds, per azimuth ray of an anchor, the elevation of every terrain point the ray crosses:
a line of sight above it clears that terrain, whatever the rays would find (the far field of
the sky's masks, :meth:`lunarnav.sky.terrain_masks._Columns.far_bounds`).
"""

from __future__ import annotations

import math

import numpy as np

from lunarnav.core.constants import R_MOON
from lunarnav.core.jit import njit
from lunarnav.terrain import _interp_kernel as _k

__all__ = ["HeightBlocks", "height_blocks", "ray_bounds", "OVERSHOOT"]

#: The bound on the Catmull-Rom overshoot above the stencil's highest node, per unit of its
#: range (0.28125 exactly, see the module).
OVERSHOOT = 0.3
#: Slack of the bound: [m] on the heights, [rad] on the angle (its roundings are ~1e-15).
_SLACK_M = 0.01
_SLACK_RAD = 1e-9
#: Slack [rad] of :func:`_ray_bounds`' stop on the roundings of the two elevations it compares (~1e-14).
_STOP_SLACK = 1e-10


@njit(cache=True)
def _block_heights(h, b, bw, wraps):
    """Per block of ``b`` rows by ``bw`` columns of cells (by their first node), the bound of every
    point reading it."""
    ny, nx = h.shape
    nby = (ny + b - 1) // b
    nbx = (nx + bw - 1) // bw
    out = np.full((nby, nbx), -np.inf)
    for by in range(nby):
        for bx in range(nbx):
            hi = -np.inf
            lo = np.inf
            for jy in range(by * b - 1, by * b + b + 2):
                if jy < 0 or jy >= ny:
                    continue
                for jx0 in range(bx * bw - 1, bx * bw + bw + 2):
                    jx = jx0
                    if wraps:
                        jx = jx % nx
                    elif jx < 0 or jx >= nx:
                        continue
                    v = h[jy, jx]
                    if v != v:
                        continue
                    hi = max(hi, v)
                    lo = min(lo, v)
            if hi > -np.inf:
                out[by, bx] = hi + OVERSHOOT * (hi - lo)
    return out


def _block_size(g):
    """Cells per block side (rows): about 1 km of ground (at least one cell)."""
    cell = max(abs(g.dq1), abs(g.dq2)) * (g.radius if g.kind == _k.KIND_CYLINDRICAL else 1.0)
    return max(1, int(1000.0 // cell))


def _cap_images(g, centre, radius):
    """The discs (centre x, y, radius, in map units) that the caps ``(centre, radius)`` map to in a
    stereographic grid ``g`` (a circle on the sphere maps to a circle: the one through the images
    of three of its points); NaN where a cap holds the projection's far pole."""
    a = np.where(np.abs(centre[:, 2:3]) < 0.9, np.array([[0.0, 0.0, 1.0]]), np.array([[1.0, 0.0, 0.0]]))
    e1 = np.cross(centre, a)
    e1 /= np.linalg.norm(e1, axis=-1, keepdims=True)
    e2 = np.cross(centre, e1)
    cr, sr = np.cos(radius)[:, None], np.sin(radius)[:, None]
    pts = []
    for phi in (0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0):
        v = cr * centre + sr * (math.cos(phi) * e1 + math.sin(phi) * e2)
        q1, q2 = _k.project_many(g.kind, g.radius, g.lon0, np.ascontiguousarray(v))[:2]
        pts.append((q1, q2))
    (ax, ay), (bx, by), (cx, cy) = pts
    d = 2.0 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by))
    ux = ((ax**2 + ay**2) * (by - cy) + (bx**2 + by**2) * (cy - ay) + (cx**2 + cy**2) * (ay - by)) / d
    uy = ((ax**2 + ay**2) * (cx - bx) + (bx**2 + by**2) * (ax - cx) + (cx**2 + cy**2) * (bx - ax)) / d
    rad = np.hypot(ax - ux, ay - uy)
    far = np.array([0.0, 0.0, 1.0 if g.kind == _k.KIND_SOUTH else -1.0])  # the projection's point at infinity
    holds = centre @ far >= np.cos(radius) - 1e-9
    return np.where(holds, np.nan, ux), np.where(holds, np.nan, uy), np.where(holds, np.nan, rad)


def _answered_by(g, blend, centre, radius):
    """bool (n,): the caps lying where the stereographic grid ``g`` answers alone (weight 1, no NaN in
    the stencils, at least ``blend`` cells inside its edges): a later source is never read there."""
    if g.kind == _k.KIND_CYLINDRICAL or np.isnan(g.heights).any():
        return np.zeros(len(centre), dtype=bool)
    ny, nx = g.heights.shape
    ux, uy, rad = _cap_images(g, centre, radius)
    fx, fy = (ux - g.q1_0) / g.dq1, (uy - g.q2_0) / g.dq2
    rx, ry = rad / abs(g.dq1), rad / abs(g.dq2)
    m = 1e-6 * (1.0 + rx + ry)  # the circle's roundings
    lo, hx, hy = 1.0 + blend, nx - 2.0 - blend, ny - 2.0 - blend
    with np.errstate(invalid="ignore"):
        return (fx - rx - m >= lo) & (fx + rx + m <= hx) & (fy - ry - m >= lo) & (fy + ry + m <= hy)


class HeightBlocks:
    """The stack's blocks within ``reach`` [rad] of ``centre``: bound height [m], cap centre (unit
    vector) and radius [rad], the blocks a finer source answers alone over left out.

    Sorted by height, highest first. Blocks of about 1 km (:func:`_block_size`).
    """

    def __init__(self, stack, centre, reach):
        centre = np.asarray(centre, float)
        heights, centres, radii = [], [], []
        for n_g, g in enumerate(stack.grids):
            block = _block_size(g)
            # a cylindrical grid's columns narrow toward the poles: as many as make its rows' width
            wide = 1
            if g.kind == _k.KIND_CYLINDRICAL:
                wide = int(
                    min(max(1.0 / max(math.cos(math.asin(min(abs(centre[2]), 1.0))), 1e-3), 1.0), 16.0)
                )
            bw = block * wide
            hb = _block_heights(np.asarray(g.heights, float), block, bw, bool(g.wraps))
            nby, nbx = hb.shape
            ny, nx = g.heights.shape
            by, bx = np.nonzero(np.isfinite(hb))
            # a first look at the blocks' middles: keep those that can be within reach
            mid = _k.unproject_many(
                g.kind,
                g.radius,
                g.lon0,
                g.q1_0 + g.dq1 * np.minimum((bx + 0.5) * bw, nx),
                np.clip(g.q2_0 + g.dq2 * np.minimum((by + 0.5) * block, ny), -0.5 * math.pi, 0.5 * math.pi)
                if g.kind == _k.KIND_CYLINDRICAL
                else g.q2_0 + g.dq2 * np.minimum((by + 0.5) * block, ny),
            )
            size = (
                bw * max(abs(g.dq1), abs(g.dq2)) * (1.0 if g.kind == _k.KIND_CYLINDRICAL else 1.0 / g.radius)
            )
            near = np.arccos(np.clip(mid @ centre, -1.0, 1.0)) <= reach + 2.0 * size + 0.05
            by, bx = by[near], bx[near]
            # the cells' corners along each block's boundary, one cell apart (index space)
            t = np.arange(block + 1, dtype=float)
            tw = np.arange(bw + 1, dtype=float)
            xs = np.concatenate([tw, np.full(block + 1, bw), tw[::-1], np.zeros(block + 1)])
            ys = np.concatenate([np.zeros(bw + 1), t, np.full(bw + 1, block), t[::-1]])
            X = (bx * bw)[:, None] + xs[None, :]
            Y = np.minimum((by * block)[:, None] + ys[None, :], ny)  # the last row may be narrower
            X = X if g.wraps else np.minimum(X, nx)
            q1 = g.q1_0 + g.dq1 * X.ravel()
            q2 = g.q2_0 + g.dq2 * Y.ravel()
            if g.kind == _k.KIND_CYLINDRICAL:
                q2 = np.clip(q2, -0.5 * math.pi, 0.5 * math.pi)
            u = _k.unproject_many(g.kind, g.radius, g.lon0, q1, q2).reshape(len(bx), len(xs), 3)
            c = u.sum(axis=1)
            c /= np.linalg.norm(c, axis=-1, keepdims=True)
            ang = np.arccos(np.clip(np.einsum("bkc,bc->bk", u, c), -1.0, 1.0)).max(axis=1)
            # a point of the block lies within half a cell's side of a boundary sample (along the
            # boundary; the farthest point from the centre is on it); a side is at most
            # max(|dq|) of the map (cylindrical: radians; stereographic: metres, scale >= 1)
            cell = max(abs(g.dq1), abs(g.dq2))
            cell = 0.5 * (cell if g.kind == _k.KIND_CYLINDRICAL else cell / g.radius)
            rad = ang + cell + _SLACK_RAD
            keep = np.arccos(np.clip(c @ centre, -1.0, 1.0)) - rad <= reach
            for f in stack.grids[:n_g]:  # a source before this one answers alone there
                keep &= ~_answered_by(f, stack.blend_cells, c, rad)
            heights.append(hb[by, bx][keep])
            centres.append(c[keep])
            radii.append(rad[keep])
        h = np.concatenate(heights)
        order = np.argsort(-h, kind="stable")
        self.height = np.ascontiguousarray(h[order])
        self.centre = np.ascontiguousarray(np.concatenate(centres)[order])
        self.radius = np.ascontiguousarray(np.concatenate(radii)[order])


#: The regions built so far per stack, ``(centre, reach, HeightBlocks)``, newest last (at most
#: ``_KEEP`` per stack): the blocks depend on the DEM, not on the track asking.
_BUILT: dict = {}
_KEEP = 8


def height_blocks(stack, centre, reach) -> HeightBlocks:
    """The :class:`HeightBlocks` of ``stack`` holding every block within ``reach`` [rad] of the unit
    vector ``centre``: a region built before that holds this one (its centre within its reach less
    ``reach``), else a new one about the centre rounded to 0.005 rad, its reach up to 0.05 rad and
    0.02 rad of margin. More blocks than asked change no bound of :func:`ray_bounds` (a block its
    rays do not cross at their arcs raises none), so any region holding the asked one serves.
    """
    centre = np.asarray(centre, float) / np.linalg.norm(centre)
    built = _BUILT.setdefault(stack, [])
    for c0, r0, blocks in reversed(built):
        if math.acos(min(max(float(c0 @ centre), -1.0), 1.0)) + reach <= r0 - 1e-9:
            return blocks
    lat = round(math.asin(max(min(float(centre[2]), 1.0), -1.0)) / 0.005) * 0.005
    lon = round(math.atan2(float(centre[1]), float(centre[0])) / 0.005) * 0.005
    c = np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])
    r = math.ceil(reach / 0.05) * 0.05 + 0.02  # the centre is within 0.01 rad of the asked one
    blocks = HeightBlocks(stack, c, r)
    built.append((c, r, blocks))
    del built[:-_KEEP]
    return blocks


@njit(cache=True)
def _ray_bounds(up, east, north, n_az, th0, th1, H0, tau, height, centre, radius, slack_m, slack_rad):
    out = np.full(n_az, -0.5 * math.pi)
    step = 2.0 * math.pi / n_az
    # the blocks come highest first, and the most a block of radius rho can reach from such an
    # observer at any arc from lo_all on (every block's arcs lie there) grows with rho: once
    # that is below every ray's bound so far, no block left can raise one (checked every 32)
    # (a block whose bound is not above that lowest one raises none either: its rays not sought)
    lo_all = max(th0 - tau, 1e-12)
    floor = -0.5 * math.pi
    for b in range(height.shape[0]):
        if b % 32 == 0:
            floor = out.min()
            rho = R_MOON + height[b] + slack_m
            t = max(math.acos(min(rho / H0, 1.0)), lo_all)
            if math.atan2(rho * math.cos(t) - H0, rho * math.sin(t)) + slack_rad + _STOP_SLACK < floor:
                break
        cu = up[0] * centre[b, 0] + up[1] * centre[b, 1] + up[2] * centre[b, 2]
        th = math.acos(min(max(cu, -1.0), 1.0))
        lo_a = max(th - radius[b], th0)
        hi_a = min(th + radius[b], th1)
        if lo_a > hi_a:
            continue
        rho = R_MOON + height[b] + slack_m
        lo = max(lo_a - tau, 1e-12)
        hi = hi_a + tau
        t = min(max(math.acos(min(rho / H0, 1.0)), lo), hi)
        e = math.atan2(rho * math.cos(t) - H0, rho * math.sin(t)) + slack_rad
        if e <= floor:  # every ray's bound is at least floor already
            continue
        if th <= radius[b] + 1e-9 or math.sin(th) <= math.sin(radius[b]):
            k0, k1 = 0, n_az - 1
        else:
            d = math.asin(min(math.sin(radius[b]) / math.sin(th), 1.0))
            ce = east[0] * centre[b, 0] + east[1] * centre[b, 1] + east[2] * centre[b, 2]
            cn = north[0] * centre[b, 0] + north[1] * centre[b, 1] + north[2] * centre[b, 2]
            alpha = math.atan2(ce, cn)
            k0 = int(math.floor((alpha - d) / step - 0.5)) - 1
            k1 = int(math.ceil((alpha + d) / step - 0.5)) + 1
            if k1 - k0 + 1 >= n_az:
                k0, k1 = 0, n_az - 1
        # the bins k0..k1 modulo n_az, as runs of consecutive bins (one modulo per run, not per bin)
        k = k0
        while k <= k1:
            r0 = k % n_az
            n = min(k1 - k, n_az - 1 - r0) + 1
            for r in range(r0, r0 + n):
                if e > out[r]:
                    out[r] = e
            k += n
    return out


def ray_bounds(blocks: HeightBlocks, C, n_az, theta_0, theta_1, H0, tau):
    """Per ray of an anchor (``n_az`` bins from the north axis of the frame ``C`` (3, 3), centres
    ``(i + 0.5) 2 pi / n_az``, from the vertical ``C[:, 2]``): an upper bound [rad] of the elevation of
    its terrain points at arcs ``[theta_0, theta_1]`` [rad] from the anchor, seen from any observer
    within ``tau`` [rad] of the anchor's vertical at radius ``H0`` [m] or higher.

    A block's cap (centre at theta from the vertical, radius r) is crossed only by the rays within
    ``asin(sin r / sin theta)`` of its centre's azimuth (every ray if it holds the vertical), at
    arcs ``theta -+ r``; from the observer those points are ``tau`` nearer or farther at most, and
    lower in the sky from a higher observer (``d tan g / d H0 = -1 / (rho sin theta)``).
    -pi/2 for a ray no block meets.
    """
    C = np.asarray(C, float)
    return _ray_bounds(
        np.ascontiguousarray(C[:, 2]),
        np.ascontiguousarray(C[:, 0]),
        np.ascontiguousarray(C[:, 1]),
        int(n_az),
        float(theta_0),
        float(theta_1),
        float(H0),
        float(tau),
        blocks.height,
        blocks.centre,
        blocks.radius,
        _SLACK_M,
        _SLACK_RAD,
    )
