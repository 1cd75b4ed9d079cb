"""Compiled horizon elevations along azimuth rays on a sphere (numba); see :mod:`lunarnav.terrain.horizon`."""

from __future__ import annotations

import math

import numpy as np

from lunarnav.core.constants import R_MOON
from lunarnav.core.jit import njit
from lunarnav.terrain._interp_kernel import height_at, indices_at, project_q, stack_height


@njit(cache=True)
def horizon_rays(u0, east, north, observer_radius, azimuth, ranges, kinds, par, shape, data):
    """Running maximum of the terrain's elevation angle along each azimuth, against range.

    The terrain point at arc length ``s`` (on the sphere ``R_MOON``) along azimuth ``a`` is
    ``u = cos(s / R) u0 + sin(s / R) (cos a north + sin a east)`` at radius ``r = R + h(u)``;
    seen from the observer at ``observer_radius * u0`` its elevation is exactly
    ``atan2(r cos(s / R) - observer_radius, r sin(s / R))``.

    Returns
    -------
    elevation : (n_az, n_r) [rad], the running maximum (NaN from the first uncovered sample on)
    reach : (n_az,) int, the number of covered samples along each ray
    """
    no_reset = np.zeros(ranges.shape[0], dtype=np.bool_)
    return horizon_bands(u0, east, north, observer_radius, azimuth, ranges, no_reset, kinds, par, shape, data)


@njit(cache=True)
def horizon_bands(u0, east, north, observer_radius, azimuth, ranges, reset, kinds, par, shape, data):
    """:func:`horizon_rays` with the running maximum restarted at the samples where ``reset``.

    Each band of samples (from one reset to the next) then holds the running maximum of its
    own terrain only (``farfield.far_field``: one parallax shift per band).
    """
    n_az = azimuth.shape[0]
    n_r = ranges.shape[0]
    out = np.full((n_az, n_r), np.nan)
    reach = np.zeros(n_az, dtype=np.int64)
    cos_th, sin_th = _central(ranges)
    for a in range(n_az):
        _ray(
            out,
            reach,
            a,
            u0,
            east,
            north,
            observer_radius,
            azimuth[a],
            cos_th,
            sin_th,
            n_r,
            reset,
            kinds,
            par,
            shape,
            data,
        )
    return out, reach


@njit(cache=True)
def horizon_columns(up, east, north, observer_radius, azimuth, n_r, ranges, kinds, par, shape, data):
    """:func:`horizon_rays` of many observers at once, one ray (column) each, in one call.

    Column c is the ray along ``azimuth[c]`` from the observer at ``observer_radius[c] * up[c]``
    (its frame's ``east[c]``, ``north[c]``) over the first ``n_r[c]`` samples of ``ranges``:
    row c of the result is, over those samples, the row :func:`horizon_rays` gives that
    observer for that azimuth, bit for bit (the same per-ray arithmetic, :func:`_ray`), NaN
    beyond them (the sky's near fields, :meth:`lunarnav.sky.terrain_masks._Columns.ensure_near_pairs`).
    """
    n_c = azimuth.shape[0]
    m = 1
    for c in range(n_c):
        m = max(m, n_r[c])
    out = np.full((n_c, m), np.nan)
    reach = np.zeros(n_c, dtype=np.int64)
    cos_th, sin_th = _central(ranges[:m])
    no_reset = np.zeros(m, dtype=np.bool_)
    for c in range(n_c):
        _ray(
            out,
            reach,
            c,
            up[c],
            east[c],
            north[c],
            observer_radius[c],
            azimuth[c],
            cos_th,
            sin_th,
            n_r[c],
            no_reset,
            kinds,
            par,
            shape,
            data,
        )
    return out, reach


@njit(cache=True)
def _central(ranges):
    """The central angle's cosine and sine per range sample (the same for every ray)."""
    n_r = ranges.shape[0]
    cos_th = np.empty(n_r)
    sin_th = np.empty(n_r)
    for k in range(n_r):
        th = ranges[k] / R_MOON
        cos_th[k] = math.cos(th)
        sin_th[k] = math.sin(th)
    return cos_th, sin_th


@njit(cache=True)
def _ray(
    out,
    reach,
    a,
    u0,
    east,
    north,
    observer_radius,
    azimuth,
    cos_th,
    sin_th,
    n_r,
    reset,
    kinds,
    par,
    shape,
    data,
):
    """One ray of :func:`horizon_bands` into ``out[a, :n_r]``, ``reach[a]`` (its samples' running maximum)."""
    # the first (finest) source's numbers in locals: the compiler cannot hoist their loads out
    # of the loops past the stores to ``out`` (it cannot prove the arrays apart)
    kind0 = kinds[0]
    rad0, c00, s00 = par[0, 4], par[0, 12], par[0, 13]
    q10, q20, dq10, dq20 = par[0, 0], par[0, 1], par[0, 2], par[0, 3]
    blend0, wraps0 = par[0, 6], par[0, 7] > 0.5
    cx0, cy0, cz0, cr0 = par[0, 8], par[0, 9], par[0, 10], par[0, 11]
    ny0, nx0, off0 = shape[0, 0], shape[0, 1], shape[0, 2]
    ca = math.cos(azimuth)
    sa = math.sin(azimuth)
    d0 = ca * north[0] + sa * east[0]
    d1 = ca * north[1] + sa * east[1]
    d2 = ca * north[2] + sa * east[2]
    run = -0.5 * math.pi
    below = -math.inf  # tan(run) less the margin: no sample is skipped
    for k in range(n_r):
        if reset[k]:
            run = -0.5 * math.pi
            below = -math.inf
        c = cos_th[k]
        s = sin_th[k]
        ux = c * u0[0] + s * d0
        uy = c * u0[1] + s * d1
        uz = c * u0[2] + s * d2
        # stack_height's own first step: where the first source answers alone (weight 1)
        # its answer is 0 + h; elsewhere the whole stack is asked
        alone = False
        if ux * cx0 + uy * cy0 + uz * cz0 >= cr0:
            q1, q2 = project_q(kind0, rad0, c00, s00, ux, uy, uz)
            fx, fy = indices_at(kind0, q1, q2, q10, q20, dq10, dq20)
            cov, h, w = height_at(fx, fy, ny0, nx0, off0, blend0, wraps0, data)
            alone = cov and w == 1.0
            h = 0.0 + h
        if not alone:
            cov, h = stack_height(ux, uy, uz, kinds, par, shape, data)
        if not cov:
            break
        r = R_MOON + h
        y = r * c - observer_radius
        x = r * s
        if y >= below * x:  # else provably atan2(y, x) < run: the running maximum stays
            el = math.atan2(y, x)
            if el > run:
                run = el
                below = _below(run)
        out[a, k] = run
        reach[a] = k + 1


#: Skip margin of :func:`horizon_bands` on ``tan(run)`` (relative to ``1 + |tan(run)|``) and the
#: largest ``|tan(run)|`` it is used at (84.3 deg).
_SKIP_MARGIN = 1e-12
_SKIP_TAN = 10.0


@njit(cache=True)
def _below(run):
    """``tan(run) - 1e-12 (1 + |tan(run)|)`` if ``|tan(run)| <= 10``, else ``-inf`` (no skip).

    A sample with ``y < below * x`` (``x = r sin(theta) > 0``) is below the running maximum:
    its ``y / x`` is below ``tan(run)`` by at least ``1e-12 (1 + |tan run|)`` less the
    roundings of ``tan`` (1 ulp), of the product and of ``run`` itself (each ~1e-16
    relative), so its exact angle is below ``run`` by more than ``1e-12 / 122`` rad (mean
    value theorem with ``|tan| <= 11``; below ``atan(-11)`` the gap to ``run >= atan(-10)``
    is 9 mrad) -- far more than atan2's rounding (< 1 ulp, 2.2e-16 rad): the ``atan2`` it
    would have cost could not have raised the maximum. The mask is therefore the same bit
    for bit; only ``atan2`` calls are saved.
    """
    t = math.tan(run)
    if abs(t) > _SKIP_TAN:
        return -math.inf
    return t - _SKIP_MARGIN * (1.0 + abs(t))


@njit(cache=True)
def merge_far(near_el, near_reach, far_el, far_reach, band_start, order, far_az, shift, azimuth, k0):
    """The near mask followed by the far bands moved onto the near azimuths (see ``farfield.combine``).

    ``far_el`` (n_f, m) the anchor's far profile, its running maximum restarted at each
    ``band_start`` (n_b,); per band b, ``order[b]`` the anchor's rays sorted by their moved
    azimuths ``far_az[b]`` (sorted, [0, 2 pi)) and ``shift[b]`` (n_f,) their elevation change
    (by ray, unsorted). Beyond the near samples the mask is the running maximum of the near
    horizon and each band's shifted profile linearly interpolated, periodically, in azimuth,
    from far sample ``k0`` on.

    Returns
    -------
    elevation : (n_az, n_near + m - k0) [rad], NaN beyond the reach
    reach : (n_az,) int
    """
    n_az, n_near = near_el.shape
    n_f, m = far_el.shape
    n_b = band_start.shape[0]
    out = np.full((n_az, n_near + m - k0), np.nan)
    reach = np.zeros(n_az, dtype=np.int64)
    two_pi = 2.0 * math.pi
    for i in range(n_az):
        a = azimuth[i]
        nr = near_reach[i]
        for k in range(nr):
            out[i, k] = near_el[i, k]
        reach[i] = nr
        if nr < n_near:
            continue
        run = near_el[i, n_near - 1]
        reach[i] = n_near
        for b in range(n_b):
            lo_k = band_start[b]
            hi_k = band_start[b + 1] if b + 1 < n_b else m
            j1 = np.searchsorted(far_az[b], a, side="right")
            j0 = j1 - 1
            lo = far_az[b, j0] - two_pi if j0 < 0 else far_az[b, j0]
            hi = far_az[b, j1 % n_f] + two_pi if j1 >= n_f else far_az[b, j1]
            r0 = order[b, j0 % n_f]
            r1 = order[b, j1 % n_f]
            w = (a - lo) / (hi - lo)
            fr = min(far_reach[r0], far_reach[r1], hi_k)
            top = run
            for k in range(lo_k, fr):
                f = (1.0 - w) * (far_el[r0, k] + shift[b, r0]) + w * (far_el[r1, k] + shift[b, r1])
                run = f if f > top else top
                if k >= k0:
                    out[i, n_near + k - k0] = run
            if fr > k0:
                reach[i] = n_near + fr - k0
            if fr < hi_k:
                break
    return out, reach
