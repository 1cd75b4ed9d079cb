"""The IMU: error model, presets, random sampling and sensor-error covariance (one concern each).

* :mod:`lunarnav.core.imu.model` -- :class:`ImuModel` (1-sigma parameters, SI), the
  engineering keys, the error matrices and :func:`corrupt` (paper eqs. 1-21);
* :mod:`lunarnav.core.imu.presets` -- :data:`PRESETS` (the paper's, grade-typical and real
  products with datasheet citations) and :func:`resolve_imu`;
* :mod:`lunarnav.core.imu.noise` -- seeded streams per history, :func:`sample_errors`,
  :func:`sample_noise`;
* :mod:`lunarnav.core.imu.covariance` -- :func:`sensor_error_covariance` (eqs. 22-23).

The names below are the package's public interface (``lunarnav.core.imu.<name>``); each
is defined once, in the module named.
"""

from lunarnav.core.imu import covariance as _covariance
from lunarnav.core.imu import model as _model
from lunarnav.core.imu import noise as _noise
from lunarnav.core.imu import presets as _presets
from lunarnav.core.imu.covariance import *  # noqa: F403 - the package re-exports each module's __all__
from lunarnav.core.imu.model import *  # noqa: F403
from lunarnav.core.imu.noise import *  # noqa: F403
from lunarnav.core.imu.presets import *  # noqa: F403

#: Every public name of the four modules, each listed once, in its own module.
__all__ = [*_covariance.__all__, *_model.__all__, *_noise.__all__, *_presets.__all__]
