"""Closed-loop Monte Carlo of the aided filter: an extended Kalman filter on real navigation states.

For each history the IMU increments (as ``replay`` rebuilds them from a cube) are
compensated with the current sensor-error estimates and mechanised with the strapdown
engine's own compiled step (:func:`lunarnav.core._mechanization.advance`); the history
carries its own covariance (propagated with the covariance analysis' matrices and
compiled steps, :mod:`lunarnav.aiding.filter._kalman`). At each measurement of the
:class:`lunarnav.aiding.filter.schedule.Schedule`:

* the simulated measurement is the row's function (:mod:`lunarnav.aiding.models._observation_kernels`,
  dispatched on its type code) at the *true* state plus its error part -- the true value
  of the augmented states the row sees (clock, range bias) and white noise
  (:func:`measurement_errors`, seeded per history and source);
* the prediction and the EKF Jacobian are the same function at the *navigated* state,
  plus the current estimates of the augmented states;
* the innovations are processed as sequential scalars (Joseph form), and after the epoch
  the estimated errors are fed back (``r -= dr^``, ``v -= dv^``, ``C <- exp([psi^ x]) C``,
  sensor estimates ``p^ += dp^``, augmented estimates ``b^ -= db^``) and the error
  estimate reset to zero.

Its NEES (each history's error against its own covariance) checks the covariance
analysis: with the feedback the navigated state stays within a few sigma of the truth and
the two covariances agree where the geometry is far-field (``position sigma << range``).
Close to a beacon with a large position prior, or with a single beacon whose cross-range
error grows to a sizeable fraction of the range, the linearisation breaks down and the
EKF becomes overconfident -- the beacon's ``min_range`` keeps the near field out.

The rover's own sensors (:mod:`lunarnav.aiding.models.rover`: odometer, non-holonomic
constraint, ZUPT, Sun heading, star tracker, visual odometry) fly the same way: their
measurement functions (body-axis ground velocity, heading, attitude) are evaluated at the
true attitude of the track (``Truth.C_ib``) for the simulation and at the navigated one for
the prediction; the Sun heading's innovation is wrapped to ``(-pi, pi]``. The ZARU's
measurement is the history's own gyro output over the row's IMU interval
(:func:`zaru_interval`; the increment the mechanisation integrates) plus the ZARU's own noise;
the filter compensates it with its gyro-error estimates as the mechanisation does and
subtracts the Moon's rate in its navigated body axes
(:func:`lunarnav.aiding.montecarlo._closed_loop.zaru_innovation`, measured minus predicted, the sign of
the covariance row), so its error is the true gyro bias (and scale factor x the Moon's rate)
plus that interval's ARW -- the model of the covariance rows (:mod:`lunarnav.aiding.models.rover`,
which also says how the correlation of that ARW with the attitude is treated: ignored,
negligible where ``R >> ARW^2 / dt``). The Observables' ``source_error`` of a ZARU row is the
gyro's error over its interval, its ``noise`` the ZARU's own. Visual
odometry measures against the pose at its baseline's start: each history clones its
navigated position and attitude there (and the EKF copies its covariance rows,
:func:`lunarnav.aiding.filter._kalman.copy_states`), corrects that clone by the clone states'
estimates at every feedback, and predicts the displacement from it; the truth is the true
ground-fixed displacement in the true start axes plus the vo stream's error. The EKF takes
the VO row's Jacobian at the reference trajectory, where its propagation is linearised
(:func:`lunarnav.aiding.models._observation_kernels.relative_reference_jacobian`: at the navigated
pose it grew overconfident in the heading VO cannot see, ``docs/physics.md``).

The odometer's model ``(1 + s) v_bx`` is bilinear in the scale factor and the velocity; the
plain EKF linearises it at the navigated state before the update (``h = (1 + s^) v_bx,nav``,
entry ``v_bx,nav`` on ``s``). Where the IMU cannot tell the speed itself (accelerometer noise
far above the odometer's, the scale factor unobservable) the prior speed error in that entry
is correlated with the innovation and drifts the scale-factor estimate. Two remedies, both in
the extended filter (gains mode ``own``):

* the iterated update of such state-dependent rows (``iterations``, default
  :data:`ITERATIONS`; Gauss-Newton relinearisation at the updated estimate, the iterated EKF
  of Bell & Cathey 1993, IEEE Trans. Autom. Control 38(2):
  :func:`lunarnav.aiding.montecarlo._closed_loop.iterated_update`);
* the scale-factor entry at the nominal speed (``entries="nominal"``, default,
  :data:`ENTRY_MODES`): the schedule's ``v_bx`` of the reference trajectory -- the traverse
  the rover drives as planned, whose speed it commands -- instead of the navigated one. Its
  error is independent of the measurement noise, so it does not correlate with the
  innovation; the navigation part stays at the (iterated) navigated state.

Perfect gyros on a 2.8 m/s straight track, 20 min, 200 histories, odometer scale factor 2 %,
along-track error at 20 min (mean, std, the covariance analysis' sigma; mean in standard
errors):

* VRW 10 m/s/sqrt(h): plain 1434 / 121 / 65.5 m (168 SE); iterated, entry navigated (1 or 3
  iterations alike) -94 / 66 m (-20 SE: the Jacobian at the posterior carries the odometer's
  own noise, which the innovation also holds; the bias scales with it: -1.6 m at 0.005 m/s,
  -224 m at 0.15 m/s); entry nominal -0.3 / 65.8 m (-0.05 SE) plain and -0.1 m (-0.02 SE)
  iterated (the default);
* VRW 0.3 m/s/sqrt(h): plain +21.7 / 35.9 / 36.1 m (8.5 SE), iterated navigated -18.9 m
  (-7.4 SE), nominal -1.9 m (-0.7 SE) plain and +0.4 m (+0.15 SE) iterated; at 0.1 all unbiased
  (``tests/test_rover_montecarlo.py``).

The radio rows, the other rover rows and the gains mode ``covariance`` are untouched (their
Jacobians do not depend on the augmented states). The covariance analysis (linearised about
the truth) does not see either bias.

With ``gains="covariance"`` (:data:`GAIN_MODES`) the histories run the linearised filter
about the reference trajectory instead (:mod:`lunarnav.aiding.montecarlo._gain_filter`): the same
mechanisation, measurements, innovations and feedback, but the covariance analysis' gains
and covariance, shared by every history -- second order in the navigation error from the
extended filter, without its per-history covariance propagation; it can also smooth every
history (``smooth=True``, :func:`lunarnav.aiding.filter.smoother.feedback_smooth`). See
``docs/physics.md#aided-monte-carlo``.

Random streams: IMU errors and noise as the IMU-only Monte Carlo (:mod:`lunarnav.core.imu`);
measurement errors from ``SeedSequence(seed, spawn_key=(history, STREAM_MEASUREMENTS, j))``
(:func:`measurement_errors`) with ``j`` (:data:`ROVER_STREAM_OFFSET`):

* ``0 .. n_sources - 1``: the radio sources (``(..., j, 1|2)`` their error processes);
* ``n_sources``: the rover clock;
* ``n_sources + 1, + 2, + 3``: the initial position, velocity and attitude errors;
* ``n_sources + 4 + i``: rover sensor ``i`` of :data:`lunarnav.aiding.models.rover.SENSORS`
  (odometry 0, nhc 1, zupt 2, zaru 3, sun 4, star 5, vo 6, dem 7): first the truth of its
  augmented state (the odometer scale factor, from its prior sigma), then one normal per
  row in schedule order (the ZARU, ``i = 3``: its own noise ``zaru_sigma``, the gyro's
  white noise being in the IMU increments); ``(..., n_sources + 4, 1)`` the odometer's slip
  bursts.

Runs without rover sensors draw exactly what they drew before (bit-identical results).

Why one module (about 1,020 lines)
----------------------------------
It is one concept: the closed-loop Monte Carlo's driver. The truths and the measurement
errors of each history (:func:`_prepare`, :func:`_observables`), the per-history filter
(:func:`_run_history`, :func:`filter_history`), the run over histories with its NEES
(:func:`montecarlo`, :func:`nees_band`) and the exported observables (:func:`observables`)
share one preparation, so the observables a downstream filter reads are the very ones this
filter saw; the compiled epoch loop and the row updates live in their own modules
(:mod:`lunarnav.aiding.montecarlo._history`, ``_extended_filter``, ``_gain_filter``).
"""

from collections import namedtuple
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from lunarnav.aiding.filter import _kalman
from lunarnav.aiding.filter import gate as _gate
from lunarnav.aiding.filter import smoother as _smoother
from lunarnav.aiding.filter.consistency import nees_band  # noqa: F401 (its home; in __all__)
from lunarnav.aiding.filter.covariance import dynamics
from lunarnav.aiding.models import _observation_kernels as _obs
from lunarnav.aiding.models import faults as _faults
from lunarnav.aiding.models import rover as _rover
from lunarnav.aiding.models import sensors as _sensors
from lunarnav.aiding.models.measurements import DEFAULT_CLOCK, TYPE_CODES
from lunarnav.aiding.models.sensors.zaru import zaru_interval  # noqa: F401 (its home moved)
from lunarnav.aiding.montecarlo import _extended_filter, _gain_filter, _history
from lunarnav.aiding.montecarlo.measurement_errors import (
    fault_errors,
    measurement_errors,
    stream_generator,
)
from lunarnav.core import imu as _imu
from lunarnav.core import lincov as _lincov
from lunarnav.core.constants import GM_MOON, OMEGA_MOON
from lunarnav.core.frames import rotvec_to_dcm
from lunarnav.core.jit import njit
from lunarnav.core.navigation_errors import C_ni_along
from lunarnav.core.strapdown import initial_attitude
from lunarnav.core.tracks import ground_normal

__all__ = [
    "ENTRY_MODES",
    "GAIN_MODES",
    "ITERATIONS",
    "RANGE_UPDATES",
    "AidedSolution",
    "MonteCarlo",
    "Observables",
    "filter_history",
    "gate_groups",
    "montecarlo",
    "nees_band",
    "observables",
    "row_parameters",
]

_ZARU = TYPE_CODES["zaru"]
#: The rover rows measured against the cloned pose (the visual odometry's baselines and the
#: zero-displacement update's rests, :func:`lunarnav.aiding.models.rover.clone_plan`).
_RELATIVE_TYPES = tuple(t for t, k in _sensors.KINDS.items() if k.family == "relative_position")

#: Where the Monte Carlo's Kalman gains come from (``montecarlo(..., gains=...)``): ``own``, the
#: extended Kalman filter (each history propagates and updates its own covariance, Jacobians
#: at its navigated state); ``covariance``, the linearised filter about the reference
#: trajectory (every history uses the covariance analysis' gains and covariance,
#: :mod:`lunarnav.aiding.montecarlo._gain_filter`).
GAIN_MODES = ("own", "covariance")

#: The bundles the closed-loop kernels read by field name (all SI, inertial frame ``i``), beside
#: :data:`lunarnav.aiding.filter._kalman.Rows` (the schedule's rows with their parameters
#: ``r_src, v_src``) and :data:`lunarnav.aiding.filter._kalman.Dynamics` (the conventions of
#: :mod:`lunarnav.aiding.filter._kalman`, *Bundles*):
#:
#: * ``Truth``: ``r_true, v_true`` (n_time, 3) [m, m/s], ``Cni`` (n_time, 3, 3) inertial ->
#:   error frame, ``dec`` (n_dec,) int64 output samples, ``C_ib`` (n_time, 3, 3) the true attitude;
#: * ``Sensor``: the compensation ``Mg`` (6, 3, 3), ``Ma`` (9, 3, 3) of
#:   :func:`lunarnav.core.lincov.param_matrices`, ``gm_off`` (2,) int64 the first gyro / accelerometer
#:   Gauss-Markov state (-1 absent);
#: * ``Bookkeeping``: ``fb_sign`` (d,) the feedback sign of each state, ``resets``
#:   (:data:`lunarnav.aiding.filter._kalman.Resets`), ``clone_steps`` (n_b,) int64 the baseline
#:   starts where the pose is cloned, ``clone0`` the first of the six clone states (``-1``: no
#:   visual odometry);
#: * ``Constants``: ``gm`` [m^3/s^2], ``omega`` [rad/s], ``radius`` [m] (the sphere hold's),
#:   ``surface`` (bool), ``ground`` (n_time, 6): on a surface-held draped track the true position
#:   [m] and the ground's unit normal (:func:`lunarnav.core.tracks.ground_normal`) at each
#:   sample, the ground the mechanization is held to as in the IMU-only Monte Carlo
#:   (:mod:`lunarnav.core.strapdown`, vertical channel); (0, 6) on the smooth sphere or in free
#:   mode,
#:   ``iterations`` (int: relinearisations of the extended filter's state-dependent rows,
#:   :data:`ITERATIONS`), ``nominal`` (bool: their augmented entries at the reference trajectory,
#:   :data:`ENTRY_MODES`), ``second_order`` (bool: the range rows' second-order update,
#:   :data:`RANGE_UPDATES`).
Truth = namedtuple("Truth", "r_true v_true Cni dec C_ib")
Sensor = namedtuple("Sensor", "Mg Ma gm_off")
Bookkeeping = namedtuple("Bookkeeping", "fb_sign resets clone_steps clone0")
Constants = namedtuple("Constants", "gm omega radius surface ground iterations nominal second_order")
#: Where the extended filter evaluates the augmented entries of its state-dependent rows (the
#: odometer's scale-factor entry ``v_bx``): ``nominal``, the schedule's value on the reference
#: trajectory (the drive's nominal speed), or ``navigated``, at the (iterated) navigated
#: state. ``nominal`` is unbiased where ``navigated`` is not (module docstring).
ENTRY_MODES = ("nominal", "navigated")
#: How the extended filter updates its range rows (``range``, ``pseudorange``: beacon, relay,
#: DSN; ``montecarlo(..., range_update=...)``): ``linear``, the EKF's first-order row; ``second-order``,
#: the modified truncated second-order filter's (Gelb 1974, *Applied Optimal Estimation*, sec. 6.1)
#: -- the range's Hessian ``(I - u u^T) / rho`` adds ``tr(H_xx P) / 2`` to the predicted range and
#: ``tr(H_xx P H_xx P) / 2`` to the innovation variance of the gate and the update, the
#: ``|e_perp|^2 / 2 rho`` a near-field source's linearised row misses
#: (:func:`lunarnav.aiding.models._observation_kernels.range_second_order`, docs/aiding.md).
RANGE_UPDATES = ("linear", "second-order")
#: Default relinearisations of the extended filter's update on rows whose Jacobian depends on
#: the state (the odometer's ``(1 + s) v_bx``): the iterated EKF (Bell & Cathey 1993); 0 is the
#: plain EKF update.
ITERATIONS = 3


@dataclass(frozen=True)
class MonteCarlo:
    """Closed-loop filter runs on archived histories.

    Attributes
    ----------
    history : (n_hist,) int64
    t : (n_dec,) [s]
        The covariance analysis' ``t_cov``.
    position_error : (n_hist, n_dec, 3) [m]
        Navigated (after feedback) minus true position, error frame (true local ENU, grid on
        polar tracks: :func:`lunarnav.core.navigation_errors.C_ni_along`).
    velocity_error : (n_hist, n_dec, 3) [m/s]
        Moon-relative velocity error, same frame.
    nees : (n_hist, n_dec)
        Horizontal-position NEES ``e^T P_h^-1 e`` (2 degrees of freedom).
    observables : tuple of Observables or None
        Each history's measurements as they entered the filter (``keep_observables``).
    attitude_error : (n_hist, n_dec, 3) [rad]
        Navigated attitude error ``psi`` (``C_nav = (I - [psi x]) C_true``) in the same error
        frame: east and north tilt, and the heading error (up, positive clockwise seen from
        above, as :attr:`lunarnav.aiding.filter.covariance.AidedCovariance.attitude_sigma`).
    gains : str
        One of :data:`GAIN_MODES`: where the filter's gains came from.
    smoothed_position_error, smoothed_velocity_error : (n_hist, n_dec, 3) [m, m/s] or None
        The fixed-interval RTS-smoothed solution of each history (``smooth=True``, gains
        mode ``covariance``; :func:`lunarnav.aiding.filter.smoother.feedback_smooth`) minus the
        truth, same frame as ``position_error``.
    gyro_bias_estimate : (n_hist, n_dec, 3) [rad/s] or None
        The filter's estimate of the gyro's random-constant bias (body axes) at the output
        samples; the true bias is the history's ``ImuErrors`` (true minus estimate: the
        bias estimation error, e.g. after a ZARU).
    gate_groups : tuple of str
        The measurement sources (radio sources by name, then the rover sensors that fly) the
        counts below are kept for (:func:`gate_groups`).
    gate_accepted, gate_rejected : (n_hist, n_groups) int64 or None
        Rows each history's filter updated with and the innovation gate rejected, per group
        (:mod:`lunarnav.aiding.filter.gate`; without a gate every processed row is accepted).
    gate_lockout : (n_hist, n_groups) int64 or None
        Of the rejected rows, those rejected in a lock-out of the recovery
        (:func:`lunarnav.aiding.filter.gate.lockout_rows`, per recovery group: a source's rows
        of one type); the rest are the chi-square test's own rejections (faults, false
        alarms). Zero without recovery (``recover_after`` 0).
    """

    history: np.ndarray
    t: np.ndarray
    position_error: np.ndarray
    velocity_error: np.ndarray
    nees: np.ndarray
    observables: tuple | None = None
    attitude_error: np.ndarray | None = None
    gains: str = "own"
    smoothed_position_error: np.ndarray | None = None
    smoothed_velocity_error: np.ndarray | None = None
    gyro_bias_estimate: np.ndarray | None = None
    gate_groups: tuple = ()
    gate_accepted: np.ndarray | None = None
    gate_rejected: np.ndarray | None = None
    gate_lockout: np.ndarray | None = None


@njit(cache=True, nogil=True)
def _observe(truth, rows, z_err, z):
    """Simulated measurements: each row's function at the true state plus its error part."""
    r_true, v_true, C_true = truth.r_true, truth.v_true, truth.C_ib
    step, mtype, r_src, v_src = rows.step, rows.mtype, rows.r_src, rows.v_src
    no_h = np.empty(0)
    for mi in range(step.shape[0]):
        k = step[mi]
        if mtype[mi] == _ZARU:
            f = _obs.zaru_value(r_true[k], v_true[k], C_true[k], r_src[mi], v_src[mi], no_h)
        else:
            f = _obs.evaluate(mtype[mi], r_true[k], v_true[k], C_true[k], r_src[mi], v_src[mi], no_h)
        z[mi] = f + z_err[mi]
    return 0


def _sample_increments(track, model, master_seed, histories):
    """The IMU data of histories exactly as ``replay`` rebuilds it from a cube."""
    errors = _imu.sample_errors(model, master_seed, histories)
    noise = _imu.sample_noise(model, master_seed, histories, track.t.size - 1, track.dt, errors=errors)
    dth, dvm = _imu.corrupt(track.dtheta_b, track.dv_b, errors, noise, track.dt)
    return errors, dth, dvm


def row_parameters(sched, sources, track):
    """The measurement functions' row parameters ``rs, vs`` (m, 3) each.

    Radio rows: the source's position and velocity [m, m/s]; rover rows: their sensor's own
    (``row_parameters`` of its :class:`lunarnav.aiding.models.sensors.Sensor`: axes and
    reference directions from the row's ``axis`` and the true attitude and local level of its
    step; a relative-position row its body axis and, in ``vs[0]``, the sample of its clone;
    ZARU rows the body axis and ``(interval, axis, 0)``, :func:`zaru_interval`; DEM-height rows
    the true position and the DEM's normal; :mod:`lunarnav.aiding.models._observation_kernels`).
    """
    m = sched.step.size
    r_src, v_src = np.zeros((m, 3)), np.zeros((m, 3))
    radio = np.flatnonzero(sched.source >= 0)
    for i in radio:
        j, k = sched.source[i], sched.step[i]
        r_src[i], v_src[i] = sources[j].r_i[k], sources[j].v_i[k]
    rover = np.flatnonzero(sched.source < 0)
    for sensor in _sensors.REGISTRY:  # each sensor's own row parameters (its module)
        mine = rover[np.isin(sched.mtype[rover], [kind.code for kind in sensor.kinds])]
        if mine.size:
            r_src[mine], v_src[mine] = sensor.row_parameters(track, sched, sched.step[mine], sched.axis[mine])
    return np.ascontiguousarray(r_src), np.ascontiguousarray(v_src)


@dataclass(frozen=True)
class Observables:
    """The simulated measurements of one history as they enter the filter (SI).

    Attributes
    ----------
    history : int
    step : (m,) int64
        IMU sample index; ``t = step * dt`` [s] (:attr:`t`).
    t : (m,) [s]
    source : (m,) int64
        Index into :attr:`source_names`; -1 on a rover sensor's row (its sensor:
        :data:`lunarnav.aiding.models.rover.SENSOR_OF_CODE` of its ``mtype``).
    source_names : tuple of str
    mtype : (m,) int64
        Type code (:data:`lunarnav.aiding.models.measurements.TYPE_CODES`).
    value : (m,) [m or m/s]
        The measurement: the row's function at the true state plus :attr:`noise`,
        :attr:`source_error` and :attr:`clock_error`.
    noise, source_error, clock_error : (m,) [m, m/s or rad]
        Its white-noise part, source-side error (range bias, signal-in-space, satellite
        clock; on a rover row the sensor's own error: odometer scale factor times the speed,
        slip bursts) and rover clock part.
    sigma : (m,) [m or m/s]
        The white-noise 1-sigma the filter assumes.
    usable : (m,) bool
        Processed by the filter.
    initial_position, initial_velocity : (3,) [m, m/s]
        The filter's initial navigated position and velocity (inertial frame ``i``: truth
        plus the sampled prior errors).
    initial_attitude_error : (3,) [rad]
        ``psi_i`` drawn from the attitude knowledge beyond the IMU model's
        (``AidedCovariance.attitude_extra``), applied on top of the IMU's initial attitude:
        ``C_nav = exp(-[psi x]) C_imu``; zeros when there is none.
    """

    history: int
    step: np.ndarray
    t: np.ndarray
    source: np.ndarray
    source_names: tuple
    mtype: np.ndarray
    value: np.ndarray
    noise: np.ndarray
    source_error: np.ndarray
    clock_error: np.ndarray
    sigma: np.ndarray
    usable: np.ndarray
    initial_position: np.ndarray
    initial_velocity: np.ndarray
    initial_attitude_error: np.ndarray


@dataclass(frozen=True)
class _Run:
    """Everything the kernel reads that does not change from history to history."""

    sched: object
    truth: Truth
    rows: _kalman.Rows
    sensor: Sensor
    book: Bookkeeping
    dyn: object
    const: Constants
    P0: np.ndarray
    L0: np.ndarray
    Lv: np.ndarray
    La: np.ndarray
    t: np.ndarray
    source_names: tuple
    gyro_arw: float = 0.0
    zaru: tuple | None = None  # ZARU rows: (row, interval, axis, true body rate [rad/s]) (n,) each
    faults: tuple = ()  # truth-only measurement faults (lunarnav.aiding.models.faults)
    gate: np.ndarray | None = None  # (m,) each row's chi-square threshold (0: not gated)
    group: np.ndarray | None = None  # (m,) each row's gate group (gate_groups)
    recover: int = 0  # the gate's recover_after (0: no lock-out recovery)


def _iterations(n):
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 0 <= n <= 20:
        raise ValueError(f"montecarlo: iterations must be an integer in [0, 20], got {n!r}")
    return int(n)


def _factor(P):
    """``L`` with ``L L^T = P`` for a symmetric positive semi-definite (3, 3) (eigen-factor)."""
    w_, V_ = np.linalg.eigh(0.5 * (P + P.T))
    return V_ * np.sqrt(np.maximum(w_, 0.0))


def _bookkeeping(st):
    """:data:`Bookkeeping` of a state layout."""
    clone0, steps = -1, np.zeros(0, np.int64)
    if _rover.VO_CLONE_STATES[0] in st.names:
        clone0 = st.index(_rover.VO_CLONE_STATES[0])
        steps = np.unique(st.copy_step[st.copy_dst == clone0]).astype(np.int64)
    return Bookkeeping(st.feedback_sign, _kalman.resets_of(st), steps, np.int64(clone0))


def _relative_truth(truth, rows, dt, z):
    """The true value of the relative-position rows of ``z`` (in place; the visual odometry's
    and the zero-displacement update's): the true ground-fixed displacement since the clone in
    the true body axes there (zero over a rest)
    (:func:`lunarnav.aiding.models._observation_kernels.relative_position_value` at the truth)."""
    r_true, C_true = truth.r_true, truth.C_ib
    no_h, no_v = np.empty(0), np.empty(0)
    for mi in np.flatnonzero(np.isin(rows.mtype, [_rover.TYPE_CODES[t] for t in _RELATIVE_TYPES])):
        k = rows.step[mi]
        k0 = int(rows.v_src[mi, 0])  # the baseline start (row_parameters)
        z[mi] = _obs.relative_position_value(
            r_true[k], r_true[k0], C_true[k0], rows.r_src[mi], (k - k0) * dt, no_h, no_v
        )


def _prepare(
    cov, track, model, sources, vertical, iterations=ITERATIONS, entries="nominal", faults=(), gate=0.0,
    recover_after=0, range_update="linear",
):  # fmt: skip
    if entries not in ENTRY_MODES:
        raise ValueError(f"montecarlo: entries must be one of {', '.join(ENTRY_MODES)}, got {entries!r}")
    if range_update not in RANGE_UPDATES:
        raise ValueError(
            f"montecarlo: range_update must be one of {', '.join(RANGE_UPDATES)}, got {range_update!r}"
        )
    model = _imu.resolve_imu(model)
    sched = cov.schedule
    st = sched.states
    Mg, Ma = _lincov.param_matrices()
    dec = np.searchsorted(track.t, cov.t_cov).astype(np.int64)
    sources = list(sources)
    r_src, v_src = row_parameters(sched, sources, track)
    zr = np.flatnonzero(sched.mtype == _ZARU)
    zk, za = v_src[zr, 0].astype(np.int64), sched.axis[zr]
    zaru = (zr, zk, za, track.dtheta_b[zk, za] / float(track.dt)) if zr.size else None
    return _Run(
        sched,
        Truth(
            np.ascontiguousarray(track.r_i),
            np.ascontiguousarray(track.v_i),
            np.ascontiguousarray(C_ni_along(track)),
            dec,
            np.ascontiguousarray(track.C_ib),
        ),
        _kalman.rows_of(sched, r_src=r_src, v_src=v_src),
        Sensor(np.ascontiguousarray(Mg), np.ascontiguousarray(Ma), st.gm_offsets),
        _bookkeeping(st),
        dynamics(track, model, st, vertical),
        Constants(
            GM_MOON,
            OMEGA_MOON,
            float(np.linalg.norm(track.r_i[0])),
            vertical == "surface",
            _hold_ground(track, vertical),
            _iterations(iterations),
            entries == "nominal",
            range_update == "second-order",
        ),
        cov.P0,
        _factor(cov.P0[0:3, 0:3]),
        _factor(cov.P0[3:6, 3:6]),
        _factor(cov.attitude_extra),
        np.asarray(track.t, float),
        tuple(s.name for s in sources),
        float(model.gyro_arw),
        zaru,
        tuple(faults),
        _gate.row_thresholds(sched, gate),
        _recovery_groups(sched, [s.name for s in sources]),
        _gate.recover_after(recover_after),
    )


def _hold_ground(track, vertical):
    """``Constants.ground``: (n_time, 6) the true position and the ground's unit normal where a
    surface-held track is draped, (0, 6) where the hold is the sphere's (or there is none)."""
    normal = ground_normal(track) if vertical == "surface" else None
    if normal is None:
        return np.zeros((0, 6))
    return np.ascontiguousarray(np.concatenate([track.r_i, normal], axis=1))


def _observables(run, clock, master_seed, history, rover=None, dth=None):
    sched = run.sched
    dt = float(run.dyn.dt)
    err = measurement_errors(
        sched, len(run.source_names), clock, master_seed, history, dt, rover=rover, gyro_arw=run.gyro_arw
    )
    if run.zaru is not None:
        # the ZARU's truth is the history's own gyro output: its error over the row's interval
        row, kz, ax, w_true = run.zaru
        err.source[row] += np.asarray(dth)[kz, ax] / dt - w_true
    usable = sched.usable
    if _faults.measurement_faults(run.faults):  # truth only: the filter is not told (models.faults)
        fe, usable = fault_errors(sched, run.faults, run.source_names, master_seed, history, dt)
        err.source[:] += fe
    z = np.empty(sched.step.size)
    _observe(run.truth, run.rows, err.total, z)
    if run.book.clone0 >= 0:  # VO and rests: against the true pose at the clone
        rel = np.flatnonzero(np.isin(sched.mtype, [_rover.TYPE_CODES[t] for t in _RELATIVE_TYPES]))
        _relative_truth(run.truth, run.rows, float(run.dyn.dt), z)
        z[rel] += err.total[rel]
    n_src = len(run.source_names)
    g0 = stream_generator(master_seed, history, n_src + 1)
    r0 = run.truth.r_true[0] + run.L0 @ g0.standard_normal(3)
    v0 = run.truth.v_true[0].copy()
    if np.any(run.Lv):  # own streams: a zero prior draws nothing (existing results unchanged)
        v0 = v0 + run.Lv @ stream_generator(master_seed, history, n_src + 2).standard_normal(3)
    psi0 = np.zeros(3)
    if np.any(run.La):
        psi0 = run.La @ stream_generator(master_seed, history, n_src + 3).standard_normal(3)
    return Observables(
        int(history),
        sched.step,
        run.t[sched.step],
        sched.source,
        run.source_names,
        sched.mtype,
        z,
        err.noise,
        err.source,
        err.clock,
        sched.sigma,
        usable,
        r0,
        v0,
        psi0,
    )


def observables(
    cov, track, model, sources, master_seed, history, clock=None, vertical="surface", rover=None, dtheta=None,
    faults=(),
):  # fmt: skip
    """The simulated measurements of one history, exactly as :func:`montecarlo` feeds its filter.

    Parameters
    ----------
    cov, track, model, sources, clock, vertical, rover, faults : as for :func:`montecarlo`
    master_seed, history : int
    dtheta : (n_steps, 3) [rad] or None
        The history's measured angle increments, which a ZARU row's value is made of (only
        read when the schedule has ZARU rows); None: drawn as :func:`montecarlo` draws them
        by default (pass the replayed ones for a Monte Carlo on ``increments``). Without the
        faults: a ``bias_jump`` among ``faults`` is added here, as :func:`montecarlo` adds it
        (:func:`lunarnav.aiding.models.faults.bias_jump_increments`).

    Returns
    -------
    Observables
    """
    clock = DEFAULT_CLOCK if clock is None else clock
    run = _prepare(cov, track, model, sources, vertical, faults=faults)
    if run.zaru is not None and dtheta is None:
        dtheta = _sample_increments(track, _imu.resolve_imu(model), master_seed, np.array([history]))[1][0]
    if run.zaru is not None and _faults.imu_faults(run.faults):
        dtheta = _faults.bias_jump_increments(run.faults, run.t, dtheta, np.zeros_like(dtheta))[0]
    return _observables(run, clock, master_seed, history, rover, dtheta)


@dataclass(frozen=True)
class AidedSolution:
    """The aided filter's solution along one history (at the covariance analysis' ``t_cov``).

    Attributes
    ----------
    t : (n_dec,) [s]
    position_error, velocity_error : (n_dec, 3) [m, m/s]
        Navigated minus true position and Moon-relative velocity, error frame.
    position_covariance : (n_dec, 3, 3) [m^2]
        The filter's covariance of the inertial position error ``dr_i``.
    attitude_error : (n_dec, 3) [rad]
        Navigated attitude error ``psi``, error frame (:attr:`MonteCarlo.attitude_error`).
    """

    t: np.ndarray
    position_error: np.ndarray
    velocity_error: np.ndarray
    position_covariance: np.ndarray
    attitude_error: np.ndarray | None = None


def _apply_attitude_error(C0, psi):
    """``exp(-[psi x]) C0`` (the navigated attitude with an extra initial error ``psi_i``)."""
    if not np.any(psi):
        return C0
    return rotvec_to_dcm(-np.asarray(psi, float)) @ C0


def _run_history(
    run, dth, dvm, z, r0, v0, C0, out_r, out_v, out_P, out_a, shared=None, res=None, out_g=None, usable=None,
    status=None,
):  # fmt: skip
    """One history: the extended filter (``shared`` None) or, with ``shared = (gains, S)``,
    the linearised filter on the covariance analysis' gains (residuals into ``res`` (m,)); the
    gyro bias estimates into ``out_g`` (n_dec, 3) (None: not kept); ``usable`` (m,) the
    history's usable rows (None: the schedule's), each row's gate status into ``status`` (m,)."""
    if out_g is None:
        out_g = np.zeros_like(out_a)
    rows = run.rows if usable is None else run.rows._replace(usable=np.asarray(usable, bool))
    if status is None:
        status = np.zeros(run.sched.step.size, np.int8)
    book = _gate.recovery_book(int(run.group.max(initial=-1)) + 2)  # column -1: rows of no group
    if shared is None:
        history, own = _history.extended_history, _extended_filter.Extended(run.P0, out_P)
    else:
        history, own = _history.shared_history, _gain_filter.Shared(shared[0], shared[1], res)
    dth, dvm, z, r0, v0, C0 = (np.ascontiguousarray(a, dtype=float) for a in (dth, dvm, z, r0, v0, C0))
    history(
        dth, dvm, run.truth, rows, z, run.sensor, run.book, run.dyn, run.const, r0, v0, C0, out_r, out_v,
        out_a, out_g, run.gate, run.group, run.recover, book, status, own,
    )  # fmt: skip


def _shared_gains(cov, gains, range_update="linear"):
    """``(gains, S)`` of the covariance analysis for gains mode ``covariance`` (``S`` the
    rows' innovation variance, :func:`lunarnav.aiding.filter.gate.innovation_variance`), None for ``own``;
    ``range_update`` other than ``linear`` is the extended filter's only."""
    if gains not in GAIN_MODES:
        raise ValueError(f"montecarlo: gains must be one of {', '.join(GAIN_MODES)}, got {gains!r}")
    if gains == "own":
        return None
    if range_update != "linear":
        raise ValueError(
            f"montecarlo: range_update={range_update!r} needs gains='own' (the extended filter; the "
            "linearised filter shares the covariance analysis' gains)"
        )
    if cov.gains is None:
        raise ValueError(
            "montecarlo: gains='covariance' needs the covariance analysis' gains "
            "(lunarnav.aiding.filter.covariance.covariance(..., store_gains=True))"
        )
    return (
        np.ascontiguousarray(cov.gains, dtype=float),
        _gate.innovation_variance(cov.schedule, np.asarray(cov.gains, float)),
    )


def filter_history(
    cov, track, model, sources, dtheta, dv, obs, initial_attitude, vertical="surface", gains="own",
    iterations=ITERATIONS, entries="nominal", gate=0.0, recover_after=0, range_update="linear",
):  # fmt: skip
    """Run the aided filter on external IMU increments and observables (one history).

    The same compiled filter as :func:`montecarlo`: fed the IMU increments of a history
    (``replay`` of the archive) and that history's :class:`Observables`, it reproduces the
    Monte Carlo's solution bit for bit (``tests/test_aiding.py``).

    Parameters
    ----------
    cov, track, model, sources, vertical : as for :func:`montecarlo`
    dtheta, dv : (n_steps, 3) [rad, m/s]
        Measured (corrupted) angle and velocity increments, body frame.
    obs : Observables
        Its ``value`` and ``initial_position`` are used; the rows must be those of
        ``cov.schedule`` (same step, source and type order).
    initial_attitude : (3, 3)
        The navigated initial ``C_ib`` (:func:`lunarnav.core.strapdown.initial_attitude`).
    gains : str
        One of :data:`GAIN_MODES` (as for :func:`montecarlo`); with ``covariance`` the
        position covariance returned is the covariance analysis'.
    iterations, entries, gate, recover_after, range_update : int, str, float, int, str
        As for :func:`montecarlo` (the observables carry the measurement faults: their
        ``usable``; an IMU ``bias_jump`` must be in ``dtheta, dv`` already,
        :func:`lunarnav.aiding.models.faults.bias_jump_increments`).

    Returns
    -------
    AidedSolution
    """
    shared = _shared_gains(cov, gains, range_update)
    run = _prepare(
        cov, track, model, sources, vertical, iterations, entries, gate=gate, recover_after=recover_after,
        range_update=range_update,
    )  # fmt: skip
    sched = run.sched
    if obs.value.shape != sched.step.shape or not np.array_equal(obs.step, sched.step):
        raise ValueError(
            "filter_history: the observables do not match the schedule of the covariance analysis"
        )
    n = run.truth.dec.size
    out_r, out_v, out_P = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3, 3))
    out_a = np.zeros((n, 3))
    C0 = _apply_attitude_error(initial_attitude, obs.initial_attitude_error)
    _run_history(
        run,
        dtheta,
        dv,
        obs.value,
        obs.initial_position,
        obs.initial_velocity,
        C0,
        out_r,
        out_v,
        out_P,
        out_a,
        shared,
        np.zeros(sched.step.size),
        usable=obs.usable,
    )
    if shared is not None:
        out_P[:] = cov.P[:, 0:3, 0:3]
    return AidedSolution(cov.t_cov, out_r, out_v, out_P, out_a)


def montecarlo(
    cov,
    track,
    model,
    sources,
    master_seed,
    histories,
    clock=None,
    vertical="surface",
    initial_position_sigma=0.0,
    increments=None,
    n_threads=None,
    block=1,
    keep_observables=False,
    progress=None,
    rover=None,
    gains="own",
    smooth=False,
    iterations=ITERATIONS,
    entries="nominal",
    faults=(),
    gate=0.0,
    recover_after=0,
    range_update="linear",
):
    """Closed-loop filter runs on IMU histories (Monte Carlo check of the covariance analysis).

    Two filters (``gains``, :data:`GAIN_MODES`), on the same IMU and measurement streams:

    * ``own`` (default): the extended Kalman filter -- each history propagates its own
      covariance and evaluates the measurement Jacobians at its navigated state;
    * ``covariance``: the linearised Kalman filter about the reference trajectory -- each
      history still mechanises its own IMU increments, simulates its own measurements,
      forms its innovations at its navigated state and feeds the estimate back, but the
      gains, Jacobians and covariance are the covariance analysis' (``store_gains=True``),
      shared by all histories (:mod:`lunarnav.aiding.montecarlo._gain_filter`); its NEES uses that
      shared covariance. The two differ at second order in the navigation error ``e``
      (gains differ by a relative ``O(|e| / range)``, corrections by ``O(sigma |e| /
      range)``) and the second costs no per-history covariance propagation (several times
      faster, ``benchmarks/aiding.py``).

    Parameters
    ----------
    cov : lunarnav.aiding.filter.covariance.AidedCovariance
        From :func:`lunarnav.aiding.filter.covariance.covariance` on the same track/model/sources
        (schedule, prior -- ``initial_position_sigma`` enters through it --, output times).
    track, model, sources, clock, vertical : as for the covariance analysis
    initial_position_sigma : float [m]
        Accepted for symmetry with the covariance analysis; the prior used is ``cov.P0``.
    master_seed : int
    histories : int array-like (n_hist,)
        Global history indices (IMU and measurement streams keyed by them).
    increments : callable or None
        ``increments(histories) -> (ImuErrors, dtheta (n, n_steps, 3), dv (n, n_steps, 3))``,
        e.g. from ``replay(cube, histories)``; default: drawn as ``replay`` does.
    n_threads : int or None
    block : int
        Histories a worker thread draws (or replays) together just before their filter
        runs: at most ``n_threads * block`` histories of full-rate IMU increments are held
        at once, whatever the number of histories (memory only; results do not depend on it).
    keep_observables : bool
        Keep every history's :class:`Observables` (``MonteCarlo.observables``).
    progress : object with an ``add(n)`` method, or None
        Called as ``progress.add(1)`` after each history's filter run, from the worker
        threads (so it must be thread-safe), e.g. :class:`lunarnav.study.progress.Progress`.
    rover : lunarnav.aiding.models.rover.RoverSensors or None
        The rover sensors' truth-only options (odometer slip bursts); the sensors that fly
        and their noise are those of ``cov.schedule``. None: no slip bursts.
    gains : str
        One of :data:`GAIN_MODES` (above).
    smooth : bool
        Also the fixed-interval RTS-smoothed solution of every history
        (``MonteCarlo.smoothed_position_error``; :func:`lunarnav.aiding.filter.smoother.feedback_smooth`,
        whose smoother gains are computed once from the covariance analysis). Gains mode
        ``covariance`` only: the extended filter's smoother would need every history's own
        covariance at every sample.
    iterations : int, 0 .. 20
        Gains mode ``own``: relinearisations of the update of the rows whose Jacobian depends
        on the state (the odometer), the iterated EKF (:data:`ITERATIONS`; 0 the plain EKF
        update; module docstring). The other rows, and the ``covariance`` mode, do not use it.
    entries : str
        One of :data:`ENTRY_MODES`: gains mode ``own``, where the state-dependent rows'
        augmented entries (the odometer's scale-factor entry) are evaluated -- ``nominal``
        (default, the reference trajectory's speed) or ``navigated`` (at the iterated
        navigated state).
    faults : sequence of lunarnav.aiding.models.faults.Fault
        Measurement faults of the truth only (the filter is not told); () none: the
        measurements drawn as before, bit for bit. A ``bias_jump`` is added to each history's
        IMU increments (drawn or ``increments``'), before its measurements and its filter
        (:func:`lunarnav.aiding.models.faults.bias_jump_increments`); the initial alignment
        (:func:`lunarnav.core.strapdown.initial_attitude`, from the sensor errors) does not see it.
    gate : float in [0, 1)
        The innovation gate's false-alarm probability per row (:mod:`lunarnav.aiding.filter.gate`);
        0 (default): no gate, every row processed.
    recover_after : int >= 0
        The gate's lock-out recovery (:mod:`lunarnav.aiding.filter.gate`): a source whose
        rows the gate rejects ``recover_after`` times in a row is re-admitted once (the
        extended filter's covariance inflated), excluded if it locks out again before it is
        validated; 0 (default): no recovery.
    range_update : str
        One of :data:`RANGE_UPDATES`: gains mode ``own``, the range rows' update -- ``linear``
        (default, the EKF's) or ``second-order`` (the modified truncated second-order filter's,
        Gelb 1974). Gains mode ``covariance`` shares the covariance analysis' gains and ``S``:
        ``linear`` only.

    Returns
    -------
    MonteCarlo
    """
    shared = _shared_gains(cov, gains, range_update)
    if smooth and shared is None:
        raise ValueError("montecarlo: smooth=True needs gains='covariance' (the smoother gains are shared)")
    model = _imu.resolve_imu(model)
    clock = DEFAULT_CLOCK if clock is None else clock
    histories = np.atleast_1d(np.asarray(histories, np.int64))
    run = _prepare(
        cov, track, model, sources, vertical, iterations, entries, faults, gate, recover_after, range_update
    )
    groups, group_of = gate_groups(run.sched, run.source_names)
    acc = np.zeros((histories.size, len(groups)), np.int64)
    rej = np.zeros((histories.size, len(groups)), np.int64)
    lck = np.zeros((histories.size, len(groups)), np.int64)
    # the recovery groups' rows in time order (lockout_rows reads each group's run of statuses)
    rec_rows = [np.flatnonzero(run.group == g) for g in np.unique(run.group)] if run.recover > 0 else []
    dec = run.truth.dec
    n_hist = histories.size
    out_r = np.zeros((n_hist, dec.size, 3))
    out_v = np.zeros((n_hist, dec.size, 3))
    out_P = np.zeros((n_hist, dec.size, 3, 3))
    out_a = np.zeros((n_hist, dec.size, 3))
    out_g = np.zeros((n_hist, dec.size, 3))
    kept = [None] * n_hist
    inc = increments or (lambda h: _sample_increments(track, model, master_seed, h))
    m = run.sched.step.size
    if smooth:
        sg = _smoother.feedback_gains(cov, run.dyn)
        out_sr = np.zeros((n_hist, dec.size, 3))
        out_sv = np.zeros((n_hist, dec.size, 3))

    jumps = _faults.imu_faults(run.faults)

    def one(i, dth, dvm, C0):
        if jumps:  # the IMU's bias jumps: in the truth's increments, the filter not told
            dth, dvm = _faults.bias_jump_increments(jumps, run.t, dth, dvm)
        obs = _observables(run, clock, master_seed, histories[i], rover, dth)
        res = np.zeros(m)
        status = np.zeros(m, np.int8)
        C0 = _apply_attitude_error(C0, obs.initial_attitude_error)
        _run_history(
            run,
            dth,
            dvm,
            obs.value,
            obs.initial_position,
            obs.initial_velocity,
            C0,
            out_r[i],
            out_v[i],
            out_P[i],
            out_a[i],
            shared,
            res,
            out_g[i],
            obs.usable,
            status,
        )
        acc[i] = np.bincount(group_of[status == _gate.ACCEPTED], minlength=len(groups))
        rej[i] = np.bincount(group_of[status == _gate.REJECTED], minlength=len(groups))
        if rec_rows:
            lock = np.zeros(m, bool)
            for rows in rec_rows:
                lock[rows] = _gate.lockout_rows(status[rows], run.recover)
            lck[i] = np.bincount(group_of[lock], minlength=len(groups))
        if smooth:
            _smoother.feedback_smooth(sg, res, run.truth.Cni[dec], out_r[i], out_v[i], out_sr[i], out_sv[i])
        if keep_observables:
            kept[i] = obs
        if progress is not None:
            progress.add(1)

    def chunk(a):
        # the chunk's IMU increments exist only while its filter runs (streaming, issue 21.4)
        hs = histories[a : a + block]
        errors, dth, dvm = inc(hs)
        C0 = initial_attitude(track, errors)
        for b in range(hs.size):
            one(a + b, dth[b], dvm[b], C0[b])

    block = max(1, int(block))
    with ThreadPoolExecutor(max_workers=n_threads) as pool:
        for f in [pool.submit(chunk, a) for a in range(0, n_hist, block)]:
            f.result()
    if shared is not None:
        out_P[:] = cov.P[None, :, 0:3, 0:3]
    Ph = np.einsum("nij,hnjk,nlk->hnil", cov.C_ni[:, :2], out_P, cov.C_ni[:, :2])
    e = out_r[:, :, :2]
    with np.errstate(all="ignore"):
        det = Ph[..., 0, 0] * Ph[..., 1, 1] - Ph[..., 0, 1] ** 2
        ok = det > 1e-12 * np.maximum(Ph[..., 0, 0] * Ph[..., 1, 1], 1e-300)
        inv = np.stack(
            [np.stack([Ph[..., 1, 1], -Ph[..., 0, 1]], -1), np.stack([-Ph[..., 1, 0], Ph[..., 0, 0]], -1)], -2
        )
        inv = inv / np.where(ok, det, np.nan)[..., None, None]
        nees = np.einsum("hni,hnij,hnj->hn", e, inv, e)
    return MonteCarlo(
        histories,
        cov.t_cov,
        out_r,
        out_v,
        nees,
        tuple(kept) if keep_observables else None,
        attitude_error=out_a,
        gains=gains,
        smoothed_position_error=out_sr if smooth else None,
        smoothed_velocity_error=out_sv if smooth else None,
        gyro_bias_estimate=out_g,
        gate_groups=groups,
        gate_accepted=acc,
        gate_rejected=rej,
        gate_lockout=lck,
    )


def gate_groups(sched, source_names):
    """The groups the gate's counts are kept for, and each row's group.

    Returns
    -------
    names : tuple of str
        The radio sources (in schedule order), then the rover sensors of
        :data:`lunarnav.aiding.models.rover.SENSORS` that have rows.
    group : (m,) int64
        Each row's index into ``names``.
    """
    names = list(source_names)
    group = np.where(sched.source >= 0, sched.source, -1).astype(np.int64)
    rover = sched.source < 0
    for s in _rover.SENSORS:
        codes = [c for c, s_ in _rover.SENSOR_OF_CODE.items() if s_ == s]
        mine = rover & np.isin(sched.mtype, codes)
        if mine.any():
            group[mine] = len(names)
            names.append(s)
    return tuple(names), group


def _recovery_groups(sched, source_names):
    """Each row's group of the gate's lock-out recovery (m,) int64: its gate group
    (:func:`gate_groups`) and measurement type (a relay's range and range rate apart)."""
    pair = gate_groups(sched, source_names)[1] * 64 + sched.mtype.astype(np.int64)
    return np.unique(pair, return_inverse=True)[1].astype(np.int64).reshape(-1)
