"""What the host-side tests check their science against (issues 22-24): the vanes read the
local flow, the linear model and H(f) are what the simulator flies, the pilot holds a
steady trim before every input at any speed, and the trim follows the speed."""

import json
import math

import h5py
import numpy as np
import pytest

from ledlmodel import FlightSource, Params, pilot, scenario_source
from ledlmodel.linsys import run_loop
from ledlmodel.response import (frequency_response, from_truth, linear_model,
                                recording_filter)
from ledlmodel.sensors import NAMES, SensorConfig
from ledlmodel.tune import calm

R = 180 / math.pi


def _fly(name, P=None, seconds=None, noise=False, **kw):
    src = FlightSource(name, params=P, seconds=seconds,
                       sensor_config=SensorConfig(noise=noise), **kw)
    src.next_ticks(int(src.seconds * src.tick_hz))
    return src, src.truth()


def test_vanes_ahead_of_the_cg_read_the_local_flow(tmp_path):
    """A vane x ahead of the CG sits in the flow (v + r x, w - q x): it reads beta + x r/V
    and alpha - x q/V; the truth file says where the vanes are."""
    src, tr = _fly("dutch-roll-doublets", Params(), seconds=40)
    sig, eng = tr["signals"], tr["eng"].astype(float)
    x, V = src.cfg.vane_arm, src.P.airframe.speed
    assert x == 1.5
    beta = (sig["beta_air"] + x * sig["r"] / V) * R
    alpha = src.P.alpha_trim_deg + (sig["alpha_air"] - x * sig["q"] / V) * R
    assert np.abs(eng[:, NAMES.index("beta")] - beta).max() < 1e-4
    assert np.abs(eng[:, NAMES.index("alpha")] - alpha).max() < 1e-4
    # the yaw-rate term is there and has the sign of a vane ahead (not behind)
    r_part = x * sig["r"] / V * R
    assert np.abs(r_part).max() > 0.3
    src.write_truth(tmp_path / "t.h5")
    with h5py.File(tmp_path / "t.h5") as f:
        pos = json.loads(f.attrs["vane_pos_m"])
    assert pos == {"alpha": [1.5, 0.0, 0.0], "beta": [1.5, 0.0, 0.0]}


@pytest.mark.parametrize("axes", ["lateral", "longitudinal"])
def test_linear_model_is_what_the_simulator_flies(axes):
    """channel = y0 + C x + D u, stepped with the model's own discretisation, gives the
    truth's noise-free channels to float32 rounding, in turbulence with the pilot flying."""
    src, tr = _fly("day", Params().with_flat({"airframe.speed": 6.7}), seconds=60, axes=axes)
    lm = linear_model(src.P, axes)
    U = tr["U"].astype(float)
    for i, n in enumerate(lm.inputs):
        if n in ("elevator", "rudder", "aileron"):
            U[:, i] *= R                                   # the model's controls in deg
    X, _ = run_loop(*lm.discrete(), np.zeros(len(lm.states)), U)
    Y = lm.y0 + X @ lm.C.T + U @ lm.D.T
    eng = tr["eng"].astype(float)
    scale = np.abs(eng - lm.y0).max(0) + 1e-3
    assert (np.abs(Y - eng).max(0) / scale).max() < 1e-4


def test_frequency_response_of_a_held_sine():
    """A rudder sine held per tick, noise-free, calm: the yaw rate's steady amplitude and
    phase are H's (the exact 200 Hz response); the continuous H is within 1 deg."""
    P = calm()
    lm = linear_model(P, "lateral")
    Ad, Bd = lm.discrete()
    f, n = 0.7, 200 * 40
    t = np.arange(n) / 200
    U = np.zeros((n, len(lm.inputs)))
    U[:, lm.inputs.index("rudder")] = np.sin(2 * math.pi * f * t)
    X, _ = run_loop(Ad, Bd, np.zeros(len(lm.states)), U)
    y = X @ lm.C[NAMES.index("gyro1")] + U @ lm.D[NAMES.index("gyro1")]
    last = t >= 20                                           # transients gone
    z = np.exp(-2j * math.pi * f * t[last])
    measured = 2 * np.mean(y[last] * z) / np.mean(2 * U[last, lm.inputs.index("rudder")] * z)
    fr = frequency_response([f], inputs=("rudder",), outputs=("gyro1",), model=lm)
    assert abs(measured / fr.of("gyro1", "rudder")[0] - 1) < 1e-3
    cont = frequency_response([f], inputs=("rudder",), outputs=("gyro1",), model=lm,
                              discrete=False).of("gyro1", "rudder")[0]
    # the zero-order hold's half tick: 2.5 ms, 0.63 deg at 0.7 Hz
    assert abs(math.degrees(np.angle(cont / fr.of("gyro1", "rudder")[0]))) < 1.0
    assert fr.units["gyro1"] == "deg/s per deg"
    pots = frequency_response([0.1, 2.0], inputs=("rudder",), outputs=("rudder",), model=lm)
    assert np.allclose(pots.of("rudder", "rudder"), 1.0)      # the pot reads the input


def test_truth_file_holds_the_linear_model(tmp_path):
    src = scenario_source("elevator-doublets", seed=1)
    src.next_ticks(2000)
    src.write_truth(tmp_path / "t.h5")
    back = from_truth(tmp_path / "t.h5")
    f = [0.3, 1.0, 2.5]
    a = frequency_response(f, inputs=("elevator",), model=back)
    b = frequency_response(f, inputs=("elevator",), params=src.P, axes="longitudinal")
    assert np.allclose(a.H, b.H)
    assert back.units["accel2"] == "g" and back.input_units["elevator"] == "deg"


def test_recording_filter_is_what_a_channel_passes():
    """A 1 Hz sine through the simulated analog filter and ADC (sensors.Converter, no
    noise) and the logger's filter (y += (x - y) 37/256 per tick): amplitude and phase per
    tick are recording_filter's; -3 dB near the logger's 5 Hz."""
    from ledlmodel.sensors import Converter
    n, f = 200 * 20, 1.0
    t = np.arange(n) / 200
    conv = Converter(SensorConfig(noise=False), 1 / 200, np.random.default_rng(0))
    volts = np.full((n, 16), 1.65)
    volts[:, 0] = 1.65 + 1.2 * np.sin(2 * math.pi * f * t)
    x = conv.counts(volts)[:, 0].astype(float)
    y = np.empty(n)
    y[0] = x[0]
    for i in range(1, n):
        y[i] = y[i - 1] + (x[i] - y[i - 1]) * 37 / 256
    last = t >= 5
    z = np.exp(-2j * math.pi * f * t[last])
    gain = np.mean((y[last] - y[last].mean()) * z) / np.mean((volts[last, 0] - 1.65) * z)
    gain /= 4096 / 3.3                                        # counts per volt
    assert abs(gain / recording_filter([f])[0] - 1) < 2e-3
    assert 20 * np.log10(abs(recording_filter([4.98])[0])) == pytest.approx(-3.0, abs=0.1)


@pytest.mark.parametrize("speed", [6.7, 8.9])
def test_the_pilot_holds_a_steady_trim_before_every_input(speed):
    """In the default turbulence the controls rest at trim for Pilot.settle_before seconds
    before each manoeuvre (more than the debrief's 5 s lead-in), and the regulator lets go
    of them in steps of at most a fifth of what it held (no jump to trim)."""
    src, tr = _fly("day", Params().with_flat({"airframe.speed": speed}), seconds=130,
                   noise=True)                     # four inputs, the turn's start among them
    t = tr["t"]
    ctl = np.degrees(tr["signals"]["dr"]), np.degrees(tr["signals"]["de"])
    settle = src.P.pilot.settle_before
    regulator = pilot.regulator(src.model)
    for t0 in [t0 for t0 in src.plan.starts() if t0 < src.seconds]:
        lead = (t >= t0 - settle + 0.05) & (t < t0)
        for c in ctl:
            assert np.abs(c[lead]).max() < 1e-6
        ease = (t >= t0 - settle - src.P.pilot.ease - 0.5) & (t < t0 - settle + 0.05)
        wants = np.degrees(tr["X"][ease].astype(float) @ regulator[1])   # its full rudder
        assert np.abs(np.diff(ctl[0][ease])).max() <= 0.2 * np.abs(wants).max() + 0.01


def test_trim_follows_the_speed():
    """Slower needs more lift coefficient: the trim angle of attack rises by the extra CL
    over the lift slope, and the alpha vane reads it."""
    slow = Params().with_flat({"airframe.speed": 6.7})
    assert Params().alpha_trim_deg == pytest.approx(2.0)
    extra = (slow.airframe.CL - Params().airframe.CL) / slow.longitudinal.CLalpha * R
    assert slow.alpha_trim_deg == pytest.approx(2.0 + extra)
    assert 4.5 < slow.alpha_trim_deg < 6.0
    src, tr = _fly("rudder-doublet", calm(slow), seconds=4)
    assert tr["eng"][:, NAMES.index("alpha")].mean() == pytest.approx(slow.alpha_trim_deg,
                                                                        abs=1e-4)
    assert tr["eng"][:, NAMES.index("airspeed")].mean() == pytest.approx(6.7, abs=1e-4)


def test_powered_or_gliding_when_asked():
    glide = scenario_source("day", params=Params())
    powered = scenario_source("day", powered=True)
    cruise = scenario_source("powered-cruise", powered=False)
    assert not glide.P.pilot.powered and powered.P.pilot.powered
    assert not cruise.P.pilot.powered and cruise.P.gamma0 < 0      # gliding: descends
    assert powered.P.gamma0 == 0.0                                 # level, thrust = drag
