"""Calibrated flight files for the estimator's tests, made without the logger.

The flight model's ADC counts go through the firmware's filter and decimation (the
integer filter of docs/FORMAT.md "Sampling", as tests/e2e/reference.py) and are then
turned into engineering units with the simulated sensors' own calibration() -- a
stand-in, allowed in tests only, for the calibration issue's fitted calibration. The
file has the layout the host writes plus the engineering-unit interface (COMMON.md):
float64 channels with `units`, `sensor_axis`, the filter attributes, a `time` scale,
and optionally a manoeuvre table.
"""
import json
import sys
from pathlib import Path

import h5py
import numpy as np

sys.path.insert(0, str(Path(__file__).parents[1] / "e2e"))

from reference import reference_samples  # noqa: E402

from ledlmodel import Params, calibration, scenario_source  # noqa: E402

G0 = 9.80665
UNITS = {"N m": "N m", "deg/s": "degree/s", "g": "m s-2", "deg": "degree", "m/s": "m/s",
         "V": "V"}
ORDER = ("rwing", "lwing", "tail_up", "tail_side", "gyro1", "gyro2", "accel1", "accel2",
         "elevator", "rudder", "aileron", "alpha", "beta", "airspeed", "vref", "spare")
AXES = {"gyro1": "z", "gyro2": "x", "accel1": "y", "accel2": "z"}
HEADER = {"format": 1, "rate_hz": 20, "oversample": 10, "adc_bits": 12,
          "filter": {"type": "single-pole IIR", "alpha": [37, 256], "cutoff_hz": 4.979,
                     "delay_s": 0.0296}}


def simulate(scenario="rudder-doublet", seed=0, overrides=None, seconds=None, axes=None):
    """Fly the flight model; returns (frames int16 (n, 16), source). axes: the gyro and
    accelerometer mount (None: the scenario's own; write_flight(axes=src.axes))."""
    P = Params().with_flat(overrides or {})
    src = scenario_source(scenario, seed=seed, seconds=seconds, params=P, axes=axes)
    n = int(round(src.seconds * src.tick_hz))
    counts = src.next_ticks(n)
    return reference_samples(counts), src


def write_flight(path, frames, manoeuvres=None, drop_filter=False, axes=None):
    """Write frames (counts) as a calibrated flight file; manoeuvres: [(start, end, type,
    verdict)]; axes: the mount ({channel: axis}, e.g. the source's .axes; default
    lateral)."""
    axes = {**AXES, **(axes or {})}
    cal = calibration()
    t = np.arange(len(frames)) / 20.0
    with h5py.File(path, "w", track_order=True) as h5:
        header = dict(HEADER)
        if drop_filter:
            header.pop("filter")
        h5.attrs["rate_hz"] = 20.0
        h5.attrs["header_json"] = json.dumps(header)
        h5.attrs["flight"] = 1
        ts = h5.create_dataset("time", data=t)
        ts.attrs["units"] = "s"
        ts.make_scale("time")
        for i, name in enumerate(ORDER):
            c = cal[name]
            value = (frames[:, i] - c["offset_counts"]) / c["counts_per_unit"]
            if c["units"] == "g":
                value = value * G0
            d = h5.create_dataset(name, data=value.astype(np.float64))
            d.attrs["units"] = UNITS[c["units"]]
            d.attrs["long_name"] = name
            d.attrs["sensor_axis"] = axes.get(name, "none")
            d.attrs["calibration"] = "flight model calibration() (test stand-in)"
            if not drop_filter:
                d.attrs["filter_cutoff_hz"] = 4.979
                d.attrs["filter_delay_s"] = 0.0296
            d.dims[0].attach_scale(ts)
            raw = h5.create_dataset(f"{name}_counts", data=frames[:, i])
            raw.attrs["units"] = "count"
        if manoeuvres:
            n = len(manoeuvres)
            sc = h5.create_dataset("manoeuvre", data=np.arange(n, dtype=np.int32))
            sc.make_scale("manoeuvre")
            cols = list(zip(*manoeuvres))
            for name, data in (("manoeuvre_start_time", np.array(cols[0], float)),
                               ("manoeuvre_end_time", np.array(cols[1], float)),
                               ("manoeuvre_type", np.array(cols[2], dtype=object)),
                               ("manoeuvre_verdict", np.array(cols[3], dtype=object))):
                kw = {"dtype": h5py.string_dtype()} if data.dtype == object else {}
                d = h5.create_dataset(name, data=data, **kw)
                d.dims[0].attach_scale(sc)
    return path


def truth_parameters(src):
    """The simulator's lateral parameters in the estimator's names (seed units)."""
    la = src.P.lateral
    return {"Cy_beta": la.Cybeta, "Cy_p": la.Cyp, "Cy_r": la.Cyr, "Cy_dr": la.Cydr,
            "Cl_beta": la.Clbeta, "Cl_p": la.Clp, "Cl_r": la.Clr, "Cl_dr": la.Cldr,
            "Cn_beta": la.Cnbeta, "Cn_p": la.Cnp, "Cn_r": la.Cnr, "Cn_dr": la.Cndr,
            "Cy0": la.Cy0, "Cl0": la.Cl0, "Cn0": la.Cn0, "tau": la.tau_rudder,
            "Cl_da": la.Clda, "Cn_da": la.Cnda, "tau_a": la.tau_aileron,
            "vane_x": src.cfg.vane_arm}


def longitudinal_truth(src):
    """The simulator's longitudinal parameters in the estimator's names (per rad):
    Cm_q is the pitch damping a short period identifies, Cm_q + Cm_alphadot."""
    lo = src.P.longitudinal
    return {"CL_alpha": lo.CLalpha, "CL_q": lo.CLq, "CL_de": lo.CLde,
            "CD_alpha": lo.CDalpha, "Cm_alpha": lo.Cmalpha,
            "Cm_q": lo.Cmq + lo.Cmalphadot, "Cm_de": lo.Cmde, "tau_e": lo.tau_elevator,
            "Cm0": 0.0, "alpha_vane_x": src.cfg.vane_arm}


def installation_toml(src, path):
    """The simulated installation as the estimator's --aircraft file, *measured* from
    the truth as one would measure a real one: where the sideslip vane effectively sits
    (the vane channel against the true sideslip and yaw rate), where the lateral
    accelerometer is. Checking only: the host never sees the truth itself."""
    tr = src.truth()
    sig, eng = tr["signals"], tr["eng"]
    beta_deg = eng[:, ORDER.index("beta")]
    V = src.P.airframe.speed
    r = sig["r"]
    excess = beta_deg / 57.29577951308232 - sig["beta_air"]
    vane_x = float(np.dot(excess, r) / np.dot(r, r) * V)      # reads beta + x r / V
    x, _, z = src.cfg.accel_pos["accel1"]
    Path = __import__("pathlib").Path
    Path(path).write_text(f"vane_x = {vane_x:.4f}\naccel_x = {x}\naccel_z = {z}\n"
                          f"tail_arm = {src.P.airframe.tail_gauge_to_rudder}\n")
    return str(path), vane_x
