"""The simulated sensors' nominal (datasheet) calibration as a host calibration file.

    python -m ledlmodel.nominal > model/ledlmodel/nominal_calibration.toml

``nominal_calibration.toml`` beside this file is its output (a test keeps them equal).
It is what a crew has before any calibration run: the parts' datasheet gains and offsets
(sensors.CHANNELS) on the nominal 3.3 V ADC reference. On a simulated logger it reads
measurably wrong (each logger's parts differ within their tolerances, sensors.parts);
`ledl calibrate` on a calibration run (rig.py) is what reads true. Units are UDUNITS
strings as the host writes them ("g" becomes "m s-2", "deg" "degree").
"""

from .sensors import CHANNELS, FULL, VREF

UDUNITS = {"N m": ("N m", 1.0), "deg/s": ("degree/s", 1.0), "g": ("m s-2", 9.80665),
           "deg": ("degree", 1.0), "m/s": ("m/s", 1.0), "V": ("V", 1.0)}
DATE = "2026-01-01"


def text():
    lines = ["# Nominal (datasheet) calibration of the simulated Light Eagle sensors, for any",
             "# simulated logger: made by `python -m ledlmodel.nominal` (docs/CALIBRATION.md).",
             "# Measurably wrong on a given logger until `ledl calibrate` fits its own.", "",
             'reference_channel = "vref"', ""]
    k = FULL / VREF
    for name, (units, gain, offset, _noise, _pickup) in CHANNELS.items():
        udunits, factor = UDUNITS[units]
        cpu, off = gain * k, offset * k
        c0, c1 = -off / cpu * factor, factor / cpu
        lo, hi = sorted((c0 + c1 * 1, c0 + c1 * (FULL - 2)))
        lines += [f"[[channels.{name}]]", f"date = {DATE}", f'units = "{udunits}"',
                  'conversion = "linear"', f"coefficients = [{c0!r}, {c1!r}]",
                  f"valid_range = [{lo!r}, {hi!r}]",
                  'method = "datasheet nominal: gain and offset of the part, 3.3 V ADC '
                  'reference"', ""]
    return "\n".join(lines)


if __name__ == "__main__":
    print(text(), end="")
