"""The truth file: everything about a simulated flight, as HDF5.

Layout (all per-tick datasets have the ``time`` dimension scale attached, so xarray
reads them with a real time axis):

    /time                    s since the start of the flight, 200 Hz
    /inputs/<name>           de, dr, da (rad); n_u, n_v, n_w, n_p (gust noise);
                             w_th (thermal updraft, m/s); ped_* (N, N m)
    /states/<name>           every state of the linear model (SI, rad; increments about
                             trim), e.g. beta, p, r, phi, psi, u, alpha, q, theta, h
    /signals/<name>          derived quantities (load factor nz in g, gust velocities,
                             effective deflections, strain loads, ...)
    /channels/<name>         noise-free channel value in engineering units, attributes
                             units, counts_per_unit, offset_counts, axis
    /counts                  (n, 16) int16, the ADC counts handed to the logger
    /calibration             table: name, units, counts_per_unit, offset_counts
    /modes/structural        table: number, freq_hz, zeta, name (Table 4 + damping)
    /modes/eigenvalues       complex eigenvalues of the whole linear model
    /modes/rigid             attributes <mode>_freq_hz, <mode>_zeta, <mode>_time_constant_s
    /events                  tick, time and name (kind) of each manoeuvre start
    /linear                  A, B, C, D, y0 of the noise-free linear model from every input
                             to every channel (response.py; attributes name the states,
                             inputs, outputs and units): H(f) = C (sI - A)^-1 B + D
    root attributes          scenario, seed, tick_hz, axes, accel_pos_m, vane_pos_m,
                             powered, analog_cutoff_hz, trim,
                             and /parameters attributes: every model parameter

Counts back to engineering units: ``(counts - offset_counts) / counts_per_unit``.
"""

import json

import h5py
import numpy as np

from . import longitudinal, response, sensors, structure
from .params import flat


def _series(group, name, data, time, attrs=None):
    ds = group.create_dataset(name, data=data)
    ds.dims[0].attach_scale(time)
    for k, v in (attrs or {}).items():
        ds.attrs[k] = v
    return ds


def write(path, src, tr):
    model, P = src.model, src.P
    with h5py.File(path, "w", track_order=True) as f:
        f.attrs.update({
            "scenario": src.plan.name, "description": src.plan.description,
            "seed": src.seed, "tick_hz": src.tick_hz, "seconds": src.seconds,
            "axes": json.dumps(src.cfg.axes),
            "accel_pos_m": json.dumps(src.cfg.accel_pos),
            # the vanes, ahead of the CG on the nose boom: alpha - x q/V, beta + x r/V
            "vane_pos_m": json.dumps({v: [src.cfg.vane_arm, 0.0, 0.0]
                                      for v in ("alpha", "beta")}),
            "powered": bool(P.pilot.powered),
            "analog_cutoff_hz": src.cfg.analog_cutoff_hz,
            "trim": json.dumps(longitudinal.trim(P)),
            "channel_order": json.dumps(list(sensors.NAMES)),
            "logger_id": -1 if src.logger_id is None else int(src.logger_id),
        })
        time = f.create_dataset("time", data=tr["t"] if len(tr["t"]) else np.zeros(0))
        time.make_scale("time")
        time.attrs.update({"units": "seconds since start of flight", "axis": "T"})
        for gname, names, data in (("inputs", model.sys.inputs, tr["U"]),
                                   ("states", model.sys.states, tr["X"])):
            g = f.create_group(gname, track_order=True)
            for i, n in enumerate(names):
                _series(g, n, data[:, i] if len(data) else np.zeros(0), time)
        g = f.create_group("signals", track_order=True)
        for n, v in tr["signals"].items():
            _series(g, n, np.asarray(v, dtype=np.float32), time)
        cal = sensors.calibration(getattr(src, "logger_id", None))
        g = f.create_group("channels", track_order=True)
        for i, n in enumerate(sensors.NAMES):
            attrs = dict(cal[n])
            attrs["axis"] = src.cfg.axes.get(n, "-")
            _series(g, n, tr["eng"][:, i] if len(tr["eng"]) else np.zeros(0), time, attrs)
        _series(f, "counts", tr["counts"] if len(tr["counts"]) else
                np.zeros((0, 16), "<i2"), time)
        f.create_dataset("calibration", data=np.array(
            [(n, c["units"], c["counts_per_unit"], c["offset_counts"]) for n, c in cal.items()],
            dtype=[("name", "S12"), ("units", "S8"), ("counts_per_unit", "f8"),
                   ("offset_counts", "f8")]))
        m = f.create_group("modes")
        m.create_dataset("structural", data=np.array(
            structure.configured(P),
            dtype=[("number", "i4"), ("freq_hz", "f8"), ("zeta", "f8"), ("name", "S40")]))
        m.create_dataset("eigenvalues", data=model.eigenvalues())
        rg = m.create_group("rigid")
        for mode, d in model.rigid_modes().items():
            for k, v in d.items():
                if k != "eig":
                    rg.attrs[f"{mode}_{k}"] = float(v)
            rg.attrs[f"{mode}_eig"] = np.array(d["eig"], dtype=complex)
        ev = f.create_group("events")
        ev.create_dataset("tick", data=np.array(src.event_marks, dtype="i8"))
        ev.create_dataset("time", data=np.array(src.event_marks, dtype="f8") / src.tick_hz)
        ev.create_dataset("name", data=np.array(
            [m.name for t0, m in src.plan.items if t0 < src.seconds], dtype="S20"))
        response.write(f.create_group("linear"), response.linear_model(P, src.cfg.axes))
        pg = f.create_group("parameters")
        for k, v in flat(P).items():
            pg.attrs[k] = v
