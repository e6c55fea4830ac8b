"""Words every part of the host shares, each defined once and imported from here.

    Flag                 QARTOD quality flags (ioos_qc): 1 GOOD, 2 NOT_EVALUATED, 3 SUSPECT,
                         4 FAIL, 9 MISSING; the preflight checks and the manoeuvre tests
    G0                   standard gravity, m s-2 (the accelerometers' g, the estimator's g)
    BODY_AXES            the body axes a sensor can be mounted on: x forward, y right, z down
    RATE_AXIS_NAMES      what a rate gyro on each axis measures (roll, pitch, yaw)
    ACCEL_AXIS_NAMES     what an accelerometer on each axis measures
    AXIS_ORDER           the order those names are listed in
    CONTROLS             the control surfaces a manoeuvre is flown with
    MAX_UNIX             the last Unix time that is a calendar date (9999-12-31 23:59:59);
                         a flight's start time beyond it (or NaN) is damage, not a date

Binary facts (ADC rails, the fill value of missing frames, record layouts) are in
formats.py; these are the words of the analysis and the checks.
"""
import enum

G0 = 9.80665
MAX_UNIX = 253402300799.0


class Flag(enum.IntEnum):
    GOOD = 1
    NOT_EVALUATED = 2
    SUSPECT = 3
    FAIL = 4
    MISSING = 9


BODY_AXES = ("x", "y", "z")
RATE_AXIS_NAMES = {"x": "roll", "y": "pitch", "z": "yaw"}
ACCEL_AXIS_NAMES = {"x": "longitudinal", "y": "lateral", "z": "normal"}
AXIS_ORDER = ("roll", "pitch", "yaw", "longitudinal", "lateral", "normal")
CONTROLS = ("elevator", "rudder", "aileron")
