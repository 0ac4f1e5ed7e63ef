"""State estimation from the simulated sensors (:mod:`tailsitter.sensors`).

:class:`InsEkf` is a loosely coupled INS, an error-state extended Kalman filter (Sola 2017,
"Quaternion kinematics for the error-state Kalman filter"): the IMU drives position, velocity
and attitude; GNSS position and velocity (fused at their latency-delayed time), the barometer
and the magnetometer correct them and estimate the sensor biases.
"""

from tailsitter.estimation.ins import (
    ERROR_STATE_SLICES,
    N_ERROR,
    InitialEstimate,
    InitialSigmas,
    InsEkf,
    attitude_error,
    isa_slope_pa_per_m,
)

__all__ = [
    "ERROR_STATE_SLICES",
    "N_ERROR",
    "InitialEstimate",
    "InitialSigmas",
    "InsEkf",
    "attitude_error",
    "isa_slope_pa_per_m",
]
