"""Compiled height and gradient of a stack of grids at a 3-D unit vector (numba).

The one home of the projection formulas (:mod:`lunarnav.terrain.grid` calls them through
:func:`project`). A stack is packed into flat arrays by :func:`lunarnav.terrain.stack.pack`:

``kinds[i]``  0 simple cylindrical (q1 = longitude, q2 = latitude [rad]),
              1 south polar stereographic, 2 north polar stereographic (q1 = x, q2 = y [m]);
``par[i]``    ``(q1_0, q2_0, dq1, dq2, radius, lon0, blend, wraps, cx, cy, cz, cos_r, cos lon0,
              sin lon0)``: the first cell centre, the signed steps, the projection sphere
              [m], the centre longitude [rad], the edge blend width [cells], 1.0 when q1
              wraps through 360 deg, a cap (centre unit vector, cosine of its angular
              radius) that bounds the grid (a quick rejection), and the centre longitude's
              cosine and sine;
``shape[i]``  ``(ny, nx, offset)`` into the flat ``data`` (row-major heights [m]).

Polar stereographic on a sphere of radius R, pole-safe on the unit vector u' = Rz(-lon0) u:
south ``x = 2 R u'_y / (1 - u'_z)``, ``y = 2 R u'_x / (1 - u'_z)`` (x = rho sin lon,
y = rho cos lon, rho = 2 R tan(colatitude / 2)); north ``x = 2 R u'_y / (1 + u'_z)``,
``y = -2 R u'_x / (1 + u'_z)``. Longitude is never interpolated across a pole: a
cylindrical grid answers only where its 4 x 4 stencil of rows exists (a polar cap is
resampled to polar stereographic, :func:`lunarnav.terrain.grid.polar_cap`).

Interpolation: Catmull-Rom bicubic in grid indices (C1: heights and gradients continuous).
Sources are taken in priority order; each has the weight ``w = smoothstep(d / blend)`` with
``d`` the distance in cells to the edge of its stencil-covered region, and the stack's height
is ``sum_k w_k prod_{j<k} (1 - w_j) h_k`` normalised by the covered weight, so that the seams
between sources are C1 too. The gradient is the 3-D tangential vector ``grad h`` [m/m] on
the sphere ``R_MOON``.
"""

from __future__ import annotations

import math

import numpy as np

from lunarnav.core.constants import R_MOON
from lunarnav.core.jit import njit

KIND_CYLINDRICAL, KIND_SOUTH, KIND_NORTH = 0, 1, 2


@njit(cache=True, inline="always")
def project_q(kind, radius, c0, s0, ux, uy, uz):
    """Map coordinates ``(q1, q2)`` of a unit vector (``c0, s0`` = cos, sin of the centre longitude)."""
    if kind == KIND_CYLINDRICAL:
        return math.atan2(uy, ux), math.atan2(uz, math.sqrt(ux * ux + uy * uy))
    px = c0 * ux + s0 * uy
    py = -s0 * ux + c0 * uy
    if kind == KIND_SOUTH:
        k = 2.0 * radius / (1.0 - uz)
        return k * py, k * px
    k = 2.0 * radius / (1.0 + uz)
    return k * py, -k * px


@njit(cache=True)
def project(kind, radius, lon0, ux, uy, uz):
    """Map coordinates ``(q1, q2)`` of a unit vector and their tangential gradients on the unit sphere.

    Returns ``q1, q2, g1, g2`` (g as 3-tuples) with ``g = P_t d q / d u`` (P_t the projection
    onto the tangent plane at u). q1, q2 are rad (cylindrical) or m (stereographic).
    """
    if kind == KIND_CYLINDRICAL:
        rho2 = ux * ux + uy * uy
        rho = math.sqrt(rho2)
        lon = math.atan2(uy, ux)
        lat = math.atan2(uz, rho)
        if rho > 0.0:
            # grad lon = e_east / cos(lat), grad lat = e_north (unit sphere)
            return lon, lat, (-uy / rho2, ux / rho2, 0.0), (-uz * ux / rho, -uz * uy / rho, rho)
        return lon, lat, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    c0 = math.cos(lon0)
    s0 = math.sin(lon0)
    px = c0 * ux + s0 * uy  # u' = Rz(-lon0) u
    py = -s0 * ux + c0 * uy
    pz = uz
    if kind == KIND_SOUTH:
        den = 1.0 - pz
        sz = 1.0
        sy = 1.0
    else:
        den = 1.0 + pz
        sz = -1.0
        sy = -1.0
    k = 2.0 * radius / den
    x = k * py
    y = sy * k * px
    # partials in the primed axes (d(1/den)/dpz = sz / den^2), then d/du = Rz(lon0) d/du'
    kz = 2.0 * radius * sz / (den * den)
    a0, a1, a2 = -s0 * k, c0 * k, py * kz
    b0, b1, b2 = sy * c0 * k, sy * s0 * k, sy * px * kz
    da = a0 * ux + a1 * uy + a2 * uz
    db = b0 * ux + b1 * uy + b2 * uz
    return x, y, (a0 - da * ux, a1 - da * uy, a2 - da * uz), (b0 - db * ux, b1 - db * uy, b2 - db * uz)


@njit(cache=True)
def unproject(kind, radius, lon0, q1, q2):
    """Unit vector (3,) of map coordinates (the inverse of :func:`project`)."""
    u = np.empty(3)
    if kind == KIND_CYLINDRICAL:
        cl = math.cos(q2)
        u[0] = cl * math.cos(q1)
        u[1] = cl * math.sin(q1)
        u[2] = math.sin(q2)
        return u
    q = (q1 * q1 + q2 * q2) / (4.0 * radius * radius)
    if kind == KIND_SOUTH:
        pz = (q - 1.0) / (q + 1.0)
        den = 1.0 - pz
        px = q2 * den / (2.0 * radius)
    else:
        pz = (1.0 - q) / (q + 1.0)
        den = 1.0 + pz
        px = -q2 * den / (2.0 * radius)
    py = q1 * den / (2.0 * radius)
    c0 = math.cos(lon0)
    s0 = math.sin(lon0)
    u[0] = c0 * px - s0 * py
    u[1] = s0 * px + c0 * py
    u[2] = pz
    return u


@njit(cache=True)
def _weights(t):
    """Catmull-Rom weights of the 4 nodes at fraction t and their derivatives (4-tuples)."""
    t2 = t * t
    t3 = t2 * t
    w = (
        0.5 * (-t + 2.0 * t2 - t3),
        0.5 * (2.0 - 5.0 * t2 + 3.0 * t3),
        0.5 * (t + 4.0 * t2 - 3.0 * t3),
        0.5 * (-t2 + t3),
    )
    d = (
        0.5 * (-1.0 + 4.0 * t - 3.0 * t2),
        0.5 * (-10.0 * t + 9.0 * t2),
        0.5 * (1.0 + 8.0 * t - 9.0 * t2),
        0.5 * (-2.0 * t + 3.0 * t2),
    )
    return w, d


@njit(cache=True, inline="always")
def _smoothstep(x):
    """``(s, ds/dx)`` of the C1 smoothstep 3x^2 - 2x^3 on [0, 1], clamped."""
    if x <= 0.0:
        return 0.0, 0.0
    if x >= 1.0:
        return 1.0, 0.0
    return x * x * (3.0 - 2.0 * x), 6.0 * x * (1.0 - x)


_MISS = (False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@njit(cache=True)
def source_eval(i, fx, fy, kinds, par, shape, data):
    """One source at fractional indices: ``(covered, h, dh/dfx, dh/dfy, w, dw/dfx, dw/dfy)``."""
    ny = shape[i, 0]
    nx = shape[i, 1]
    off = shape[i, 2]
    wraps = par[i, 7] > 0.5
    if wraps:
        fx = fx - nx * math.floor(fx / nx)
    elif not (fx >= 1.0 and fx < nx - 2.0):
        return _MISS
    if not (fy >= 1.0 and fy < ny - 2.0):
        return _MISS
    ix = int(math.floor(fx))
    iy = int(math.floor(fy))
    wx, dwx = _weights(fx - ix)
    wy, dwy = _weights(fy - iy)
    h = 0.0
    hx = 0.0
    hy = 0.0
    for b in range(4):
        row = off + (iy - 1 + b) * nx
        sx = 0.0
        sdx = 0.0
        for a in range(4):
            jx = ix - 1 + a
            if wraps:
                jx = jx % nx
            v = data[row + jx]
            if v != v:
                return _MISS
            sx += wx[a] * v
            sdx += dwx[a] * v
        h += wy[b] * sx
        hx += wy[b] * sdx
        hy += dwy[b] * sx
    blend = par[i, 6]
    w = 1.0
    wfx = 0.0
    wfy = 0.0
    if blend > 0.0:
        dist = fy - 1.0
        which = 2
        sign = 1.0
        if ny - 2.0 - fy < dist:
            dist = ny - 2.0 - fy
            sign = -1.0
        if not wraps:
            if fx - 1.0 < dist:
                dist = fx - 1.0
                which = 1
                sign = 1.0
            if nx - 2.0 - fx < dist:
                dist = nx - 2.0 - fx
                which = 1
                sign = -1.0
        w, dw = _smoothstep(dist / blend)
        if which == 1:
            wfx = sign * dw / blend
        else:
            wfy = sign * dw / blend
    return True, h, hx, hy, w, wfx, wfy


@njit(cache=True, inline="always")
def _weights_h(t):
    """The Catmull-Rom weights of :func:`_weights` alone (the same arithmetic)."""
    t2 = t * t
    t3 = t2 * t
    return (
        0.5 * (-t + 2.0 * t2 - t3),
        0.5 * (2.0 - 5.0 * t2 + 3.0 * t3),
        0.5 * (t + 4.0 * t2 - 3.0 * t3),
        0.5 * (-t2 + t3),
    )


@njit(cache=True, inline="always")
def source_height(i, fx, fy, par, shape, data):
    """One source's ``(covered, h, w)`` at fractional indices: :func:`source_eval` without derivatives."""
    return height_at(fx, fy, shape[i, 0], shape[i, 1], shape[i, 2], par[i, 6], par[i, 7] > 0.5, data)


@njit(cache=True, inline="always")
def height_at(fx, fy, ny, nx, off, blend, wraps, data):
    """:func:`source_height` on the source's own numbers (rows, columns, offset, blend, wraps).

    The one home of its arithmetic; a caller that holds them in locals (the horizon rays'
    first source, :func:`lunarnav.terrain._horizon_kernel.horizon_bands`) saves their loads.
    """
    if wraps:
        fx = fx - nx * math.floor(fx / nx)
    elif not (fx >= 1.0 and fx < nx - 2.0):
        return False, 0.0, 0.0
    if not (fy >= 1.0 and fy < ny - 2.0):
        return False, 0.0, 0.0
    ix = int(math.floor(fx))
    iy = int(math.floor(fy))
    wx = _weights_h(fx - ix)
    wy = _weights_h(fy - iy)
    # the stencil's columns wrap only at the 0/360 deg seam (no modulo elsewhere: it is slow)
    seam = wraps and (ix < 1 or ix + 2 >= nx)
    h = 0.0
    for b in range(4):
        row = off + (iy - 1 + b) * nx
        sx = 0.0
        for a in range(4):
            jx = ix - 1 + a
            if seam:
                jx = jx % nx
            v = data[row + jx]
            if v != v:
                return False, 0.0, 0.0
            sx += wx[a] * v
        h += wy[b] * sx
    w = 1.0
    if blend > 0.0:
        dist = fy - 1.0
        if ny - 2.0 - fy < dist:
            dist = ny - 2.0 - fy
        if not wraps:
            if fx - 1.0 < dist:
                dist = fx - 1.0
            if nx - 2.0 - fx < dist:
                dist = nx - 2.0 - fx
        if dist < blend:  # else dist / blend >= 1 (a rounded quotient keeps the order): w = 1
            w, _ = _smoothstep(dist / blend)
    return True, h, w


@njit(cache=True, inline="always")
def _indices(i, kind, q1, q2, par):
    return indices_at(kind, q1, q2, par[i, 0], par[i, 1], par[i, 2], par[i, 3])


@njit(cache=True, inline="always")
def indices_at(kind, q1, q2, q1_0, q2_0, dq1, dq2):
    """Fractional grid indices of map coordinates (the source's first cell centre and steps)."""
    d1 = q1 - q1_0
    if kind == KIND_CYLINDRICAL:
        d1 = d1 - 2.0 * math.pi * math.floor(d1 / (2.0 * math.pi) + 0.5 - 0.5 * math.copysign(1.0, dq1))
    return d1 / dq1, (q2 - q2_0) / dq2


@njit(cache=True)
def stack_eval(ux, uy, uz, kinds, par, shape, data):
    """Height [m] and tangential gradient (3-tuple) [m/m] of the stack at a unit vector; ``covered``.

    Returns ``(covered, h, grad)``; ``grad`` is on the sphere ``R_MOON`` (d h / d s, s the
    arc length in metres).
    """
    H = 0.0
    G0 = 0.0
    G1 = 0.0
    G2 = 0.0
    rem = 1.0
    r0 = 0.0
    r1 = 0.0
    r2 = 0.0
    for i in range(kinds.shape[0]):
        if not _inside(i, ux, uy, uz, par):
            continue
        kind = kinds[i]
        q1, q2, g1, g2 = project(kind, par[i, 4], par[i, 5], ux, uy, uz)
        fx, fy = _indices(i, kind, q1, q2, par)
        cov, h, hx, hy, w, wfx, wfy = source_eval(i, fx, fy, kinds, par, shape, data)
        if not cov:
            continue
        a = 1.0 / (par[i, 2] * R_MOON)
        b = 1.0 / (par[i, 3] * R_MOON)
        gh0 = (hx * g1[0]) * a + (hy * g2[0]) * b
        gh1 = (hx * g1[1]) * a + (hy * g2[1]) * b
        gh2 = (hx * g1[2]) * a + (hy * g2[2]) * b
        gw0 = (wfx * g1[0]) * a + (wfy * g2[0]) * b
        gw1 = (wfx * g1[1]) * a + (wfy * g2[1]) * b
        gw2 = (wfx * g1[2]) * a + (wfy * g2[2]) * b
        G0 += rem * (w * gh0 + h * gw0) + r0 * w * h
        G1 += rem * (w * gh1 + h * gw1) + r1 * w * h
        G2 += rem * (w * gh2 + h * gw2) + r2 * w * h
        H += rem * w * h
        r0 = r0 * (1.0 - w) - rem * gw0
        r1 = r1 * (1.0 - w) - rem * gw1
        r2 = r2 * (1.0 - w) - rem * gw2
        rem = rem * (1.0 - w)
        if rem <= 0.0:
            break
    W = 1.0 - rem
    if W <= 0.0:
        return False, 0.0, (0.0, 0.0, 0.0)
    h = H / W
    # d(H / W) with dW = -d(rem)
    return True, h, ((G0 + h * r0) / W, (G1 + h * r1) / W, (G2 + h * r2) / W)


@njit(cache=True, inline="always")
def _inside(i, ux, uy, uz, par):
    """Whether u is inside source i's bounding cap (``par[i, 8:12]``: centre vector, cos radius)."""
    return ux * par[i, 8] + uy * par[i, 9] + uz * par[i, 10] >= par[i, 11]


@njit(cache=True, inline="always")
def stack_height(ux, uy, uz, kinds, par, shape, data):
    """``(covered, h)``: the height [m] of :func:`stack_eval` without the gradient (the horizon's path)."""
    H = 0.0
    rem = 1.0
    for i in range(kinds.shape[0]):
        if not _inside(i, ux, uy, uz, par):
            continue
        kind = kinds[i]
        q1, q2 = project_q(kind, par[i, 4], par[i, 12], par[i, 13], ux, uy, uz)
        fx, fy = _indices(i, kind, q1, q2, par)
        cov, h, w = source_height(i, fx, fy, par, shape, data)
        if not cov:
            continue
        if rem == 1.0 and w == 1.0:  # the first source alone: H / W below is 0 + h exactly
            return True, 0.0 + h
        H += rem * w * h
        rem = rem * (1.0 - w)
        if rem <= 0.0:
            break
    W = 1.0 - rem
    if W <= 0.0:
        return False, 0.0
    return True, H / W


@njit(cache=True)
def stack_eval_many(u, kinds, par, shape, data):
    """:func:`stack_eval` over unit vectors ``u`` (n, 3): ``covered`` (n,), ``h`` (n,), ``grad`` (n, 3)."""
    n = u.shape[0]
    cov = np.zeros(n, dtype=np.bool_)
    h = np.full(n, np.nan)
    g = np.full((n, 3), np.nan)
    for k in range(n):
        c, hk, gk = stack_eval(u[k, 0], u[k, 1], u[k, 2], kinds, par, shape, data)
        if c:
            cov[k] = True
            h[k] = hk
            g[k, 0] = gk[0]
            g[k, 1] = gk[1]
            g[k, 2] = gk[2]
    return cov, h, g


@njit(cache=True)
def project_many(kind, radius, lon0, u):
    """:func:`project` over ``u`` (n, 3): ``q1, q2`` (n,)."""
    n = u.shape[0]
    q1 = np.empty(n)
    q2 = np.empty(n)
    for k in range(n):
        a, b, _, _ = project(kind, radius, lon0, u[k, 0], u[k, 1], u[k, 2])
        q1[k] = a
        q2[k] = b
    return q1, q2


@njit(cache=True)
def unproject_many(kind, radius, lon0, q1, q2):
    """:func:`unproject` over ``q1, q2`` (n,): unit vectors (n, 3)."""
    n = q1.shape[0]
    u = np.empty((n, 3))
    for k in range(n):
        u[k] = unproject(kind, radius, lon0, q1[k], q2[k])
    return u


@njit(cache=True)
def gaussian_mean(u, cells, values, sigma_chord):
    """Gaussian-weighted mean of ``values`` at unit vectors ``cells`` (m, 3) about each ``u`` (n, 3).

    Weights ``exp(-d^2 / (2 sigma^2))`` of the chord distance d on the unit sphere, cut at
    4 sigma; NaN where no cell is within the cut.
    """
    n = u.shape[0]
    out = np.full(n, np.nan)
    cut2 = (4.0 * sigma_chord) ** 2
    inv = 0.5 / (sigma_chord * sigma_chord)
    for k in range(n):
        sw = 0.0
        sv = 0.0
        for j in range(cells.shape[0]):
            dx = u[k, 0] - cells[j, 0]
            dy = u[k, 1] - cells[j, 1]
            dz = u[k, 2] - cells[j, 2]
            d2 = dx * dx + dy * dy + dz * dz
            if d2 < cut2:
                w = math.exp(-d2 * inv)
                sw += w
                sv += w * values[j]
        if sw > 0.0:
            out[k] = sv / sw
    return out
