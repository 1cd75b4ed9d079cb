"""The near-field beacon's second-row lock-out in two dimensions: plain, iterated and
second-order range updates (``lunarnav.aiding.filter.gate``, module docstring).

Run ``python benchmarks/near_field_beacon.py``. A horizontal position error with prior
N(0, s0^2 I) (s0 = 100 m, the extras case ``chelmins-2009-faults``), a beacon rho = 1 km
north ranging at sigma = 1 m; its first row is updated plainly (the EKF), iterated
(Gauss-Newton, 3 iterations: the iterated EKF of Bell & Cathey 1993) or with the Gaussian
second-order filter's range row (Gelb, *Applied Optimal Estimation*, 1974, sec. 6.1: the
Hessian (I - u u^T) / rho adds 1/2 tr(H_xx P H_xx P) to R and 1/2 tr(H_xx P) to the predicted
range); then far sources (linear) fix the across-line error to sigma_r = 1 m, as the relays
do; then the second beacon row's nu^2 / S is tested at p_false = 0.01. Printed: the share of
histories whose second row is rejected, against the closed form of the plain update,
P(|e_perp|^2 / (2 rho) > sqrt(thr 2 sigma^2)). Not part of the test suite.
"""

import numpy as np
from scipy.stats import chi2, norm

N, S0, RHO, SIG, SIG_R, P_FALSE = 200_000, 100.0, 1000.0, 1.0, 1.0, 0.01
BEACON = np.array([0.0, RHO])


def _range(p):
    return np.linalg.norm(BEACON - p, axis=-1)


def _h(p):
    d = p - BEACON
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def _update(x, P, h, res, R):
    S = np.einsum("ni,nij,nj->n", h, P, h) + R
    K = np.einsum("nij,nj->ni", P, h) / S[:, None]
    return x + K * res[:, None], P - np.einsum("ni,nj->nij", K, np.einsum("ni,nij->nj", h, P))


def first_row(mode, z, P0):
    """The first beacon row's update from the prior mean 0: ``(x, P)``."""
    x = np.zeros((z.size, 2))
    if mode == "second-order":
        h = _h(x)
        hxx = (np.eye(2)[None] - np.einsum("ni,nj->nij", h, h)) / RHO
        a = np.einsum("nij,njk->nik", hxx, P0)
        bias, extra = 0.5 * np.einsum("nii->n", a), 0.5 * np.einsum("nij,nji->n", a, a)
        return _update(x, P0, h, z - _range(x) - bias, SIG**2 + extra)
    xi = x.copy()
    for _ in range((3 if mode == "iterated" else 0) + 1):
        h = _h(xi)
        xi_new, P1 = _update(x, P0, h, z - _range(xi) - np.einsum("ni,ni->n", h, x - xi), SIG**2)
        xi = xi_new
    return xi, P1


def main():
    rng = np.random.default_rng(1)
    thr = chi2.ppf(1.0 - P_FALSE, 1)
    truth = rng.normal(0.0, S0, (N, 2))
    P0 = np.broadcast_to(S0**2 * np.eye(2), (N, 2, 2))
    for mode in ("plain", "iterated", "second-order"):
        x1, P1 = first_row(mode, _range(truth) + rng.normal(0.0, SIG, N), P0)
        hr = np.broadcast_to(np.array([1.0, 0.0]), (N, 2))  # the far sources: across the line
        x2, P2 = _update(x1, P1, hr, truth[:, 0] + rng.normal(0.0, SIG_R, N) - x1[:, 0], SIG_R**2)
        h2 = _h(x2)
        S2 = np.einsum("ni,nij,nj->n", h2, P2, h2) + SIG**2
        nis = (_range(truth) + rng.normal(0.0, SIG, N) - _range(x2)) ** 2 / S2
        print(f"{mode:13s} second row rejected in {np.mean(nis > thr):.1%} of histories")
    cut = np.sqrt(2.0 * RHO * np.sqrt(thr * 2.0 * SIG**2))
    print(f"closed form (plain): |e_perp| > {cut:.1f} m, probability {2.0 * norm.sf(cut / S0):.1%}")


if __name__ == "__main__":
    main()
