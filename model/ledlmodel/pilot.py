"""The pilot as powerplant: pedalling forces at ~2 Hz.

"The pilot must pedal, reciprocating his legs (perhaps 21 kg or 20 % of the gross
aircraft weight) through a distance of some 40 cm. The pedaling frequency is about 2 Hz
... coinciding with a natural structural frequency" [seed II]. Each leg (10.5 kg, +-0.2 m
at 2 Hz) needs 10.5 * 0.2 * (4 pi)^2 = 330 N peak; the two legs move in anti-phase, so
what reaches the airframe is their imbalance (heave at the cadence), the couple between
them (roll at the cadence), the second harmonic of the crank kinematics (heave and
pitch), and the thrust ripple of two power strokes per crank turn. Amplitudes are in
``params.Pilot``.

The cadence wanders slowly (a few per cent over tens of seconds): the crank phase is a
closed-form function of absolute time, so any block of ticks gives the same phase.
Unpowered (towed, gliding) flights have no pedalling at all.

The pilot as controller: between manoeuvres a loose regulator holds wings level, heading
and pitch attitude with rudder and elevator (the ailerons are nearly useless [seed IV]);
before a manoeuvre it eases out and the pilot holds the controls still at trim
(``settle_before``), during a manoeuvre and ``hands_off_after`` seconds after it the
controls are held and only the manoeuvre's inputs move them (``schedule``). Without it
the nearly neutral directional stability lets turbulence walk the sideslip to tens of
degrees over a few minutes.
"""

import math

import numpy as np

INPUTS = ("ped_heave", "ped_roll", "ped_pitch", "ped_thrust")


def crank_phase(P, t, seed):
    """Crank angle (rad) at times t (s)."""
    pi = P.pilot
    rng = np.random.default_rng([seed, 11])
    nu = rng.uniform(0.01, 0.05, 3)           # Hz, wander frequencies
    ph = rng.uniform(0, 2 * math.pi, 3)
    a = rng.uniform(0.5, 1.0, 3)
    a = a / a.sum()
    t = np.asarray(t, dtype=float)[:, None]
    wander = (a * (np.cos(ph) - np.cos(2 * math.pi * nu * t + ph)) / (2 * math.pi * nu)).sum(1)
    phi0 = rng.uniform(0, 2 * math.pi)
    return 2 * math.pi * pi.cadence_hz * (t[:, 0] + pi.cadence_wander * wander) + phi0


def pedal_inputs(P, t, seed, on=None):
    """The four pedalling inputs (N, N m) at times t; zeros when not powered.

    on: optional array of 0..1 gating the pedalling (e.g. to stop it in a glide).
    """
    n = len(t)
    out = np.zeros((n, len(INPUTS)))
    if not P.pilot.powered:
        return out
    pi = P.pilot
    th = crank_phase(P, t, seed)
    out[:, 0] = pi.heave_force * np.sin(th) + pi.heave_force_2 * np.sin(2 * th + 0.7)
    out[:, 1] = pi.roll_moment * np.sin(th + 1.3)
    out[:, 2] = pi.pitch_moment * np.sin(2 * th + 0.3)
    out[:, 3] = pi.thrust_ripple * np.sin(2 * th)
    if on is not None:
        out *= np.asarray(on)[:, None]
    return out


EASE_STEPS = 5    # the regulator's gain eases in and out in this many steps (Pilot.ease)


def regulator(model):
    """Feedback matrix K (3 controls x states): control (rad) = K x while hands on."""
    pi, st = model.P.pilot, model.sys.states
    K = np.zeros((3, len(st)))
    K[1, st.index("phi")] = pi.hold_phi
    K[1, st.index("r")] = pi.hold_r
    K[1, st.index("psi")] = pi.hold_psi
    K[0, st.index("theta")] = pi.hold_theta
    K[0, st.index("q")] = pi.hold_q
    return K


def tracking(model, track):
    """Feedback matrix for a manoeuvre flown closed loop: ((control, state, gain), ...)."""
    st = model.sys.states
    K = np.zeros((3, len(st)))
    for control, state, gain in track:
        K["de dr da".split().index(control), st.index(state)] += gain
    return K


def loops(model, plan):
    """The feedback matrices the pilot flies with, as schedule() indexes them: 0 none
    (controls held at trim, only the manoeuvre moves them), 1 the regulator, 2 ..
    EASE_STEPS the regulator at part gain (4/5, 3/5, ...: easing out before a manoeuvre
    and back in after it), then one tracking loop per plan item."""
    reg = regulator(model)
    Ks = [np.zeros_like(reg), reg]
    Ks += [reg * (k / EASE_STEPS) for k in range(EASE_STEPS - 1, 0, -1)]
    return Ks + [tracking(model, m.track) for _, m in plan.items]


def schedule(P, plan, t, seconds):
    """Which of loops() flies at each time t (the 0.1 s block grid).

    Before each manoeuvre the pilot establishes steady flight [seed III] and then holds
    the controls still at trim for ``settle_before`` seconds (the regulator easing out over
    ``ease`` before that), so the input starts from a steady trim; during it and
    ``hands_off_after`` seconds after its inputs end the controls are held; then the
    regulator eases back in. A manoeuvre flown closed loop (``track``) is flown by its
    tracking loop from its start through its 2 s ramp out."""
    pi = P.pilot
    gain = np.ones(len(t))
    tracked = np.full(len(t), -1, dtype=np.intp)
    for j, (t0, m) in enumerate(plan.items):
        if t0 >= seconds:
            continue
        end = min(t0 + m.length, seconds)
        off = t0 - pi.settle_before
        on = end + (2.0 if m.track else pi.hands_off_after)
        if m.track:
            tracked[(t >= t0) & (t < on)] = j
        ramp = np.where(t < off, (off - t) / pi.ease, np.where(t < on, 0.0, (t - on) / pi.ease))
        gain = np.minimum(gain, np.clip(ramp, 0.0, 1.0))
    level = np.ceil(gain * EASE_STEPS - 1e-9).astype(np.intp)      # 0 .. EASE_STEPS
    who = np.where(level == 0, 0, 1 + EASE_STEPS - level)
    return np.where(tracked >= 0, 1 + EASE_STEPS + tracked, who).astype(np.intp)
