"""Visual odometry as a relative pose between cloned states (lunarnav.aiding.rover, states, smoother).

The VO row measures the ground-fixed displacement over a baseline in the start's body axes;
the filter clones the pose at each baseline start (stochastic cloning, Roumeliotis & Burdick
2002). Physics: with a perfect IMU but for a huge accelerometer white noise the position
error is the random walk of the per-baseline errors, variance ``n (p L)^2`` per axis; VO
cannot see the heading, so a heading error turns the displacement by ``psi_0``: cross-track
error ``psi_0 x`` the distance from the start; the RTS smoother across the copy resets
equals an independent fixed-point smoother (a frozen clone of the state carried to the end).
"""

import dataclasses
import math

import numpy as np
import pytest

from lunarnav.aiding import covariance as aiding
from lunarnav.aiding import montecarlo as mc_
from lunarnav.aiding import rover as R
from lunarnav.aiding import schedule as _schedule
from lunarnav.aiding import states as _states
from lunarnav.core import imu, tracks
from lunarnav.core.constants import DEG, OMEGA_MOON

#: A perfect IMU but for accelerometer white noise of 100 m/s/sqrt(h): over a 10-s baseline
#: its displacement error (~30 m) is 100 times the VO's (0.1-1 m), so the IMU adds nothing.
NOISY_ACCEL = imu.ImuModel(accel_vrw=100.0 / 60.0)


def _track(kind, duration, **kw):
    return tracks.make_track(tracks.preset(kind, duration=duration, **kw), tracks.time_grid(duration, 1.0))


def _straight(duration):
    """The paper's straight track shortened to a rover's pace: 2 x 0.87 km out and back,
    half-sine speed (peak ~4.5 m/s over 20 min)."""
    return _track("straight", duration, radius=5e-4)


def _vo_variance(sc):
    """Cumulative sum over the baselines of the VO rows' per-axis variance (n (p L)^2)."""
    vo = sc.mtype == R.TYPE_CODES["vo_displacement"]
    return np.cumsum(sc.R[vo][sc.axis[vo] == 0])


def _ground_displacement(tr):
    """``r_m(t) - r_m(0)`` in Moon-fixed axes (the Moon turns about inertial z)."""
    a = -OMEGA_MOON * tr.t
    c, s = np.cos(a), np.sin(a)
    x, y, z = tr.r_i.T
    rm = np.stack([c * x - s * y, s * x + c * y, z], axis=1)
    return rm - rm[0]


def test_vo_rows_clone_the_pose_at_every_baseline_start_and_measure_the_displacement():
    tr = _straight(600.0)
    sens = R.RoverSensors(sensors=("vo",), vo_dropout=0.1)
    sc = _schedule.schedule(tr, imu.resolve_imu("tactical-grade"), (), {}, rover=sens)
    st = sc.states
    clone = [st.index(n) for n in R.VO_CLONE_STATES]
    starts = R.vo_starts(tr, sens)
    assert np.array_equal(starts, np.arange(0, 600, 10))  # 601 samples: the last baseline ends at 600
    # every start clones dr and psi, dropped baselines included (the pose is re-taken there)
    assert np.array_equal(st.copy_step, np.repeat(starts, 6))
    assert np.array_equal(st.copy_dst, np.tile(clone, starts.size))
    assert np.array_equal(st.copy_src, np.tile([0, 1, 2, 6, 7, 8], starts.size))
    assert np.all(st.feedback_sign[clone] == 0) and np.all(st.phi[np.array(clone) - 9] == 1)
    vo = sc.mtype == R.TYPE_CODES["vo_displacement"]
    k1 = np.unique(sc.step[vo])
    k0, k1b, dist = R.vo_baselines(tr, sens)
    assert np.array_equal(k1, k1b) and np.all(k1b - k0 == 10)
    assert np.all(dist > 0) and k1.size == pytest.approx(0.9 * starts.size, abs=1)  # 10 % dropped
    # the row at the truth: h . [dr1, clone] reproduces the change of the true displacement
    # under a small perturbation of r(t1), r(t0) and psi(t0) (finite differences)
    i = np.flatnonzero(vo)[90]  # the forward axis of the 31st baseline
    k, ax = sc.step[i], sc.axis[i]
    j0 = k - 10

    def disp(r1, r0, C0):
        a = -OMEGA_MOON * 10.0
        Rz = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
        return (C0.T @ (Rz @ r1 - r0))[ax]

    base = disp(tr.r_i[k], tr.r_i[j0], tr.C_ib[j0])
    # the true displacement is the ground-fixed chord along the forward axis (a straight
    # track), the distance driven to the trapezoid rule's accuracy
    gd = _ground_displacement(tr)
    chord = np.linalg.norm(gd[k] - gd[j0])
    assert base == pytest.approx(chord if ax == 0 else 0.0, abs=1e-6 * chord)
    assert dist[np.flatnonzero(k1b == k)[0]] == pytest.approx(chord, rel=1e-4)
    h = np.zeros(st.n_state)
    h[:9] = sc.h_nav[i]
    h[sc.idx[i][sc.idx[i] >= 0]] = sc.val[i][sc.idx[i] >= 0]
    rng = np.random.default_rng(3)
    for _ in range(5):
        e1, e0, psi = rng.normal(0, 1e-2, 3), rng.normal(0, 1e-2, 3), rng.normal(0, 1e-6, 3)
        px = np.array([[0, -psi[2], psi[1]], [psi[2], 0, -psi[0]], [-psi[1], psi[0], 0]])
        Cn = (np.eye(3) - px) @ tr.C_ib[j0]  # C_nav = (I - [psi x]) C
        got = disp(tr.r_i[k] + e1, tr.r_i[j0] + e0, Cn) - base
        x = np.zeros(st.n_state)
        x[0:3], x[clone[:3]], x[clone[3:]] = e1, e0, psi
        assert got == pytest.approx(h @ x, abs=1e-7)
    sig = sc.sigma[vo]
    np.testing.assert_allclose(sig, np.maximum(0.01 * np.repeat(dist, 3), R.VO_FLOOR * 10.0))


def test_position_error_is_the_random_walk_of_the_per_baseline_errors():
    # perfect IMU but a huge accelerometer white noise, VO only, the paper's straight track
    tr = _straight(1200.0)
    sens = R.RoverSensors(sensors=("vo",))
    ac = aiding.covariance(tr, NOISY_ACCEL, (), rover=sens, decimate_s=600.0)
    _k0, k1, dist = R.vo_baselines(tr, sens)
    var = _vo_variance(ac.schedule)  # n (p L)^2 with each baseline's own L (floored)
    assert np.all(ac.schedule.sigma >= sens.vo_fraction * np.repeat(dist, 3))
    for j in (4, 30, 60, k1.size - 1):
        k = k1[j]
        np.testing.assert_allclose(ac.position_sigma[k, :2], math.sqrt(var[j]), rtol=2e-3)
    # the IMU alone is kilometres off
    free = aiding.covariance(tr, NOISY_ACCEL, (), decimate_s=600.0)
    assert free.position_sigma[-1, 0] > 100 * ac.position_sigma[-1, 0]


def test_vo_cannot_see_the_heading_cross_track_grows_as_psi_times_distance():
    tr = _straight(1200.0)
    sens = R.RoverSensors(sensors=("vo",))
    psi0 = 1.0 * DEG
    ac = aiding.covariance(tr, NOISY_ACCEL, (), rover=sens, decimate_s=600.0, initial_heading_sigma=psi0)
    _k0, k1, dist = R.vo_baselines(tr, sens)
    var = _vo_variance(ac.schedule)
    D = np.linalg.norm(_ground_displacement(tr), axis=1)
    for j in (10, 30, 55):  # the outbound leg
        k = k1[j]
        assert ac.position_sigma[k, 0] == pytest.approx(math.sqrt(var[j]), rel=2e-3)  # along: VO only
        assert ac.position_sigma[k, 1] == pytest.approx(math.hypot(psi0 * D[k], math.sqrt(var[j])), rel=5e-3)
    # and the heading itself is not observed
    up = np.linalg.norm(ac.attitude_sigma[-1])
    assert up == pytest.approx(psi0, rel=1e-2)


def _frozen_clone_schedule(sched, j):
    """The schedule with a frozen copy of all nine navigation errors taken at sample ``j``:
    at the end of the run its covariance is the smoothed covariance at ``j`` (fixed-point
    smoother by state augmentation, e.g. Gelb 1974, sec. 5.2)."""
    st = sched.states
    extra = [
        _states.AugmentedState(f"fixed_point_{n}", u, 0.0, copies=n, copy_steps=(j,))
        for n, u in zip(st.names[:9], st.units[:9])
    ]
    # the model and dt are not needed again: rebuild the layout's arrays with the extra states
    aug = list(st.augmented) + extra
    lay = dataclasses.replace(
        st,
        names=st.names + tuple(a.name for a in extra),
        units=st.units + tuple(a.units for a in extra),
        augmented=tuple(aug),
        phi=np.r_[st.phi, np.ones(9)],
        q=np.r_[st.q, np.zeros(9)],
        prior_sigma=np.r_[st.prior_sigma, np.zeros(9)],
        reset_sigma=np.r_[st.reset_sigma, np.zeros(9)],
        feedback_sign=np.r_[st.feedback_sign, np.zeros(9)],
    )
    d0 = st.n_state
    cp = sorted(
        [(s, d_, c) for s, d_, c in zip(st.copy_step, st.copy_dst, st.copy_src)]
        + [(j, d0 + i, i) for i in range(9)]
    )
    cp = np.asarray(cp, np.int64)
    lay = dataclasses.replace(
        lay,
        copy_step=np.ascontiguousarray(cp[:, 0]),
        copy_dst=np.ascontiguousarray(cp[:, 1]),
        copy_src=np.ascontiguousarray(cp[:, 2]),
    )
    return dataclasses.replace(sched, states=lay)


def test_smoother_across_the_clone_copies_equals_the_fixed_point_smoother(monkeypatch):
    tr = _straight(600.0)
    model = imu.resolve_imu("tactical-grade")
    sens = R.RoverSensors(sensors=("vo",), vo_dropout=0.2, vo_interval=7.0)
    kw = dict(rover=sens, decimate_s=60.0, initial_heading_sigma=0.5 * DEG, initial_position_sigma=3.0)
    ac = aiding.covariance(tr, model, (), smooth=True, **kw)
    f, s = ac.position_sigma, ac.smoothed_position_sigma
    assert np.all(s <= f * (1 + 1e-9) + 1e-9 * f.max())  # smoothed <= filtered everywhere
    np.testing.assert_allclose(s[-1], f[-1], rtol=1e-12, atol=1e-15)  # equal at the end
    fa, sa = ac.attitude_sigma, ac.smoothed_attitude_sigma
    assert np.all(sa <= fa * (1 + 1e-9) + 1e-9 * fa.max())  # (rounding floor as for the position)
    assert s[300, 0] < 0.95 * f[300, 0]  # and it helps mid-run (along track; the heading rules across)
    # an independent smoother: a frozen clone of the state at j carried to the end
    real = _schedule.schedule
    for j in (120, 300, 420):  # decimated samples inside a baseline (120, 300) and at a start (420)

        def frozen(*a, j=j, **k):
            return _frozen_clone_schedule(real(*a, **k), j)

        monkeypatch.setattr(aiding._schedule, "schedule", frozen)
        fp = aiding.covariance(tr, model, (), **kw)
        monkeypatch.setattr(aiding._schedule, "schedule", real)
        d0 = ac.schedule.n_state
        P_fp = fp.P[-1][d0:, d0:]  # the frozen copy at the end of the run
        P_rts = ac.P_smoothed[np.flatnonzero(ac.t_cov == tr.t[j])[0]][:9, :9]
        # the position sigma to 1e-5, the others (1e-5 to 1e-2 of their prior, the surface-
        # projected vertical) to 1e-4, correlations to 1e-3: the RTS's pseudo-inverse of the
        # near-singular predicted covariances the copies make rounds at that level
        s_fp, s_rts = np.sqrt(np.diag(P_fp)), np.sqrt(np.diag(P_rts))
        np.testing.assert_allclose(s_rts[:3], s_fp[:3], rtol=1e-5)
        np.testing.assert_allclose(s_rts, s_fp, rtol=1e-4)
        np.testing.assert_allclose(P_rts / np.outer(s_rts, s_rts), P_fp / np.outer(s_fp, s_fp), atol=1e-3)
    assert fp.t_cov[-1] == tr.t[-1]


def test_a_vo_monte_carlo_is_refused_in_one_line():
    tr = _track("straight", 60.0)
    cov = aiding.covariance(tr, NOISY_ACCEL, (), rover=R.RoverSensors(sensors=("vo",)))
    with pytest.raises(ValueError, match="vo .* is not simulated") as exc:
        mc_.montecarlo(cov, tr, NOISY_ACCEL, (), 1, [0])
    assert "\n" not in str(exc.value)


def test_a_clone_needs_no_dynamics_and_a_known_source():
    with pytest.raises(ValueError, match="a clone has phi = 1"):
        _states.AugmentedState("c", "m", 0.0, q=1.0, copies="dr_x", copy_steps=(3,))
    with pytest.raises(ValueError, match="copy_steps need the state it copies"):
        _states.AugmentedState("c", "m", 0.0, copy_steps=(3,))
    with pytest.raises(ValueError, match="copies unknown state"):
        clone = _states.AugmentedState("c", "m", 0.0, copies="x")
        _states.layout(imu.resolve_imu("tactical-grade"), 1.0, [clone])
