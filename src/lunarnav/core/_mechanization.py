"""One step of the strapdown mechanization, compiled (numba), on scalars.

The per-step arithmetic of :mod:`lunarnav.core.strapdown` (equations in its docstring),
written as small ``inline="always"`` functions over scalars so that every compiled loop
that navigates -- the IMU-only kernel (:mod:`lunarnav.core._strapdown_kernel`) and the
aided filter's closed-loop Monte Carlo (:mod:`lunarnav.aiding.montecarlo`) -- runs the
same lines. numba inlines them at the level of its own IR, so a caller compiled with
``fastmath`` gets exactly the instructions it would get from the lines written out
(``tests/test_mechanization.py`` runs :func:`advance` in a loop against the IMU-only
kernel with a perfect IMU: bit for bit).

Functions return tuples (matrices row-major ``c00, c01, ..., c22``).
"""

import math

from lunarnav.core.jit import njit

__all__ = ["advance", "gravity", "ground", "rodrigues", "surface"]


@njit(cache=True, inline="always")
def gravity(x, y, z, gm):
    """Point-mass gravity ``-gm r / |r|^3`` [m/s^2] at ``r = (x, y, z)`` [m]."""
    r2 = x * x + y * y + z * z
    k = -gm / (r2 * math.sqrt(r2))
    return k * x, k * y, k * z


@njit(cache=True, inline="always")
def rodrigues(ax, ay, az):
    """``exp([a x])`` of a rotation vector ``a`` [rad] (Rodrigues; series below 1e-2 rad).

    Below ``|a|^2 = 1e-4`` ``sin(x)/x`` and ``(1 - cos x)/x^2`` are their series to ``x^6``
    (truncation ``< x^8/9! < 3e-22``). Returns the 9 entries row-major.
    """
    th2 = ax * ax + ay * ay + az * az
    if th2 < 1e-4:
        sa = 1.0 - th2 / 6.0 * (1.0 - th2 / 20.0 * (1.0 - th2 / 42.0))
        sb = 0.5 - th2 / 24.0 * (1.0 - th2 / 30.0 * (1.0 - th2 / 56.0))
    else:
        thn = math.sqrt(th2)
        sa = math.sin(thn) / thn
        sb = (1.0 - math.cos(thn)) / th2
    e00 = 1.0 - sb * (ay * ay + az * az)
    e11 = 1.0 - sb * (ax * ax + az * az)
    e22 = 1.0 - sb * (ax * ax + ay * ay)
    e01 = -sa * az + sb * ax * ay
    e10 = sa * az + sb * ax * ay
    e02 = sa * ay + sb * ax * az
    e20 = -sa * ay + sb * ax * az
    e12 = -sa * ax + sb * ay * az
    e21 = sa * ax + sb * ay * az
    return e00, e01, e02, e10, e11, e12, e20, e21, e22


@njit(cache=True, inline="always")
def surface(rx, ry, rz, vx, vy, vz, radius, omega):
    """Hold a navigated state on the sphere of ``radius`` [m] (``vertical="surface"``).

    The position is scaled radially onto the sphere and the radial component of the
    Moon-relative velocity ``v - w x r`` (``w = (0, 0, omega)`` [rad/s]) along the new
    up is removed. Returns ``rx, ry, rz, vx, vy, vz`` [m, m/s].
    """
    nr = math.sqrt(rx * rx + ry * ry + rz * rz)
    sc = radius / nr
    rx *= sc
    ry *= sc
    rz *= sc
    ox, oy, oz = rx / radius, ry / radius, rz / radius
    wrx, wry = -omega * ry, omega * rx
    relx, rely, relz = vx - wrx, vy - wry, vz
    dot = relx * ox + rely * oy + relz * oz
    relx -= dot * ox
    rely -= dot * oy
    relz -= dot * oz
    return rx, ry, rz, relx + wrx, rely + wry, relz


@njit(cache=True, inline="always")
def ground(rx, ry, rz, vx, vy, vz, px, py, pz, nx, ny, nz, omega):
    """Hold a navigated state on the ground under the truth (``vertical="surface"``, draped track).

    ``p`` [m] is the true position and ``n`` the ground's unit normal there (inertial). The
    hold surface is the sphere through ``p`` tilted by the ground's gradient
    ``G = u - n / (n . u)`` (``u = p / |p|``; ``G`` horizontal, the slope per metre):
    ``|r| - G . r = |p|``, i.e. the height ``|r| - |p|`` is ``G`` times the horizontal offset
    (:mod:`lunarnav.core.strapdown`, vertical channel). The position is scaled radially onto it,
    ``r <- s r`` with ``s = |p| / (|r| - G . r)`` (``s = 1`` at ``r = p``), and the component
    of the Moon-relative velocity ``v - w x r`` (``w = (0, 0, omega)`` [rad/s]) along the
    surface's normal at the new ``r``, ``m = r / |r| - G``, is removed. With ``n = u`` (no
    slope) this is :func:`surface` on the sphere of radius ``|p|``. Returns
    ``rx, ry, rz, vx, vy, vz`` [m, m/s].
    """
    rho = math.sqrt(px * px + py * py + pz * pz)
    ux, uy, uz = px / rho, py / rho, pz / rho
    nu = nx * ux + ny * uy + nz * uz
    Gx, Gy, Gz = ux - nx / nu, uy - ny / nu, uz - nz / nu
    nr = math.sqrt(rx * rx + ry * ry + rz * rz)
    sc = rho / (nr - (Gx * rx + Gy * ry + Gz * rz))
    mx, my, mz = rx / nr - Gx, ry / nr - Gy, rz / nr - Gz
    rx *= sc
    ry *= sc
    rz *= sc
    wrx, wry = -omega * ry, omega * rx
    relx, rely, relz = vx - wrx, vy - wry, vz
    f = (relx * mx + rely * my + relz * mz) / (mx * mx + my * my + mz * mz)
    relx -= f * mx
    rely -= f * my
    relz -= f * mz
    return rx, ry, rz, relx + wrx, rely + wry, relz


@njit(cache=True, inline="always")
def advance(
    c00, c01, c02, c10, c11, c12, c20, c21, c22, rx, ry, rz, vx, vy, vz, gx, gy, gz,
    ax, ay, az, bx, by, bz, dt, gm, omega, radius, surf,
):  # fmt: skip
    """One mechanization step ``k -> k+1`` (:mod:`lunarnav.core.strapdown`).

    Parameters
    ----------
    c00 ... c22 : float
        Navigated ``C_ib`` at step ``k`` (row-major).
    rx, ry, rz, vx, vy, vz : float [m, m/s]
        Navigated inertial position and velocity at ``k``.
    gx, gy, gz : float [m/s^2]
        Gravity at the navigated position at ``k``.
    ax, ay, az : float [rad]
        Angle increment over the step (compensated or corrupted, body frame).
    bx, by, bz : float [m/s]
        Velocity increment over the step (body frame).
    dt, gm, omega, radius : float [s, m^3/s^2, rad/s, m]
    surf : bool
        Hold the state on the sphere of ``radius`` (:func:`surface`).

    Returns
    -------
    tuple of 18 floats
        ``C_ib`` (9, row-major), ``r`` (3), ``v`` (3) and the gravity at the new ``r`` (3).
    """
    # velocity increment in i (attitude at the start of the interval)
    dvx = c00 * bx + c01 * by + c02 * bz
    dvy = c10 * bx + c11 * by + c12 * bz
    dvz = c20 * bx + c21 * by + c22 * bz
    # attitude: C <- C exp([a x])
    e00, e01, e02, e10, e11, e12, e20, e21, e22 = rodrigues(ax, ay, az)
    c00, c01, c02 = (
        c00 * e00 + c01 * e10 + c02 * e20,
        c00 * e01 + c01 * e11 + c02 * e21,
        c00 * e02 + c01 * e12 + c02 * e22,
    )
    c10, c11, c12 = (
        c10 * e00 + c11 * e10 + c12 * e20,
        c10 * e01 + c11 * e11 + c12 * e21,
        c10 * e02 + c11 * e12 + c12 * e22,
    )
    c20, c21, c22 = (
        c20 * e00 + c21 * e10 + c22 * e20,
        c20 * e01 + c21 * e11 + c22 * e21,
        c20 * e02 + c21 * e12 + c22 * e22,
    )
    # velocity and position (trapezoidal gravity with a predictor)
    rpx = rx + dt * vx + 0.5 * dt * (dvx + dt * gx)
    rpy = ry + dt * vy + 0.5 * dt * (dvy + dt * gy)
    rpz = rz + dt * vz + 0.5 * dt * (dvz + dt * gz)
    hx, hy, hz = gravity(rpx, rpy, rpz, gm)
    nvx = vx + dvx + 0.5 * dt * (gx + hx)
    nvy = vy + dvy + 0.5 * dt * (gy + hy)
    nvz = vz + dvz + 0.5 * dt * (gz + hz)
    rx = rx + 0.5 * dt * (vx + nvx)
    ry = ry + 0.5 * dt * (vy + nvy)
    rz = rz + 0.5 * dt * (vz + nvz)
    vx, vy, vz = nvx, nvy, nvz
    if surf:
        rx, ry, rz, vx, vy, vz = surface(rx, ry, rz, vx, vy, vz, radius, omega)
    gx, gy, gz = gravity(rx, ry, rz, gm)
    return c00, c01, c02, c10, c11, c12, c20, c21, c22, rx, ry, rz, vx, vy, vz, gx, gy, gz
