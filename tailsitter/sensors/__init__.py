"""Seeded sensor models: IMU, GNSS, barometer and magnetometer, sampled at control ticks.

Parameters in :mod:`~tailsitter.sensors.specs` (the vehicle file's ``[sensors]`` tables),
what goes in and out in :mod:`~tailsitter.sensors.readings`, the lot together in
:class:`SensorSuite`. Each sensor has its own random stream (:func:`tailsitter.seeding.stream`).
"""

from tailsitter.sensors.barometer import Barometer, isa_pressure_pa, pressure_altitude_m
from tailsitter.sensors.gnss import Gnss
from tailsitter.sensors.imu import Imu, ticks_per_sample
from tailsitter.sensors.magnetometer import Magnetometer
from tailsitter.sensors.readings import (
    BarometerReading,
    GnssReading,
    ImuReading,
    MagnetometerReading,
    Readings,
    TruthSample,
    truth_sample,
)
from tailsitter.sensors.specs import BarometerSpec, GnssSpec, ImuSpec, MagnetometerSpec, SensorSuiteSpec
from tailsitter.sensors.suite import TELEMETRY_COLUMNS, SensorSuite

__all__ = [
    "TELEMETRY_COLUMNS",
    "Barometer",
    "BarometerReading",
    "BarometerSpec",
    "Gnss",
    "GnssReading",
    "GnssSpec",
    "Imu",
    "ImuReading",
    "ImuSpec",
    "Magnetometer",
    "MagnetometerReading",
    "MagnetometerSpec",
    "Readings",
    "SensorSuite",
    "SensorSuiteSpec",
    "TruthSample",
    "isa_pressure_pa",
    "pressure_altitude_m",
    "ticks_per_sample",
    "truth_sample",
]
