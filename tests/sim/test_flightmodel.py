"""The Light Eagle flight model: modes, the seed's manoeuvre figures, trim, determinism."""

import math

import numpy as np
import pytest

from ledlmodel import FlightSource, Params, scenario_names, scenario_source
from ledlmodel.tune import calm
from ledlmodel.lateral import steady_turn
from ledlmodel.linsys import Stepper, run_loop
from ledlmodel.model import Model
from ledlmodel.sensors import NAMES, SensorConfig


def fly(name, P=None, **kw):
    """A calm, noise-free flight of the whole scenario; returns (source, truth)."""
    src = FlightSource(name, params=calm(P), sensor_config=SensorConfig(noise=False), **kw)
    src.next_ticks(int(src.seconds * src.tick_hz))
    return src, src.truth()


def state(src, tr, name):
    return tr["X"][:, src.model.sys.states.index(name)].astype(float)


def test_scenario_names_are_the_issues():
    assert scenario_names() == ["rudder-doublet", "elevator-doublet", "aileron-doublet",
                                "rudder-sweep", "elevator-sweep", "steady-turn",
                                "dutch-roll", "powered-cruise", "day",
                                # the estimation and frequency-response card (issues 22-24)
                                "rudder-doublets", "elevator-doublets", "aileron-doublets",
                                "dutch-roll-doublets", "rudder-sweeps", "elevator-sweeps"]


# -- modes ------------------------------------------------------------------------------

def test_structural_modes_are_eigenvalues_of_the_whole_model():
    """Each configured (frequency, damping) is an eigenvalue pair of the full A matrix:
    the modes are driven one-way, so nothing shifts them. Tolerance 1e-6 relative, not
    machine precision: where a mode appears twice in series (the elevator's path through
    mode 12 feeds the tail_up gauge's mode-12 filter) the pair is defective and numpy's
    eigenvalues are only good to ~sqrt(machine epsilon)."""
    P = Params()
    ev = Model(P).eigenvalues()
    for m in P.modes:
        w = 2 * math.pi * m.freq_hz
        want = complex(-m.zeta * w, w * math.sqrt(1 - m.zeta ** 2))
        assert np.min(np.abs(ev - want)) < 1e-6 * w, m


def test_changed_mode_configuration_moves_the_eigenvalues():
    P = Params()
    modes = tuple(m.__class__(m.number, m.freq_hz * 1.1, 0.3, m.name) for m in P.modes)
    ev = Model(Params(modes=modes)).eigenvalues()
    for m in modes:
        w = 2 * math.pi * m.freq_hz
        assert np.min(np.abs(ev - complex(-0.3 * w, w * math.sqrt(1 - 0.09)))) < 1e-6 * w


def test_simulated_modes_ring_at_the_configured_frequency_and_damping():
    """Free response of every mode filter in the discrete-time run: it follows
    exp(-zeta w t)(cos wd t + zeta w / wd sin wd t) to 1e-8, and the zero crossings give
    the damped frequency to 0.5 %."""
    from ledlmodel.structure import SHARES
    model = Model()
    Ad, Bd = model.discrete(0.005)
    st = model.sys.states
    N = 2000
    t = np.arange(N) * 0.005
    for group, shares in SHARES.items():
        for number in shares:
            x0 = np.zeros(len(st))
            x0[st.index(f"{group}.m{number}.eta")] = 1.0
            X, _ = Stepper([Ad], Bd).run(x0, np.zeros((N, len(model.sys.inputs))))
            eta = X[:, st.index(f"{group}.m{number}.eta")]
            m = model.P.mode(number)
            w = 2 * math.pi * m.freq_hz
            wd = w * math.sqrt(1 - m.zeta ** 2)
            want = np.exp(-m.zeta * w * t) * (np.cos(wd * t) + m.zeta * w / wd * np.sin(wd * t))
            assert np.abs(eta - want).max() < 1e-8, (group, number)
            live = np.abs(want) > 0  # crossings, interpolated
            k = np.nonzero(np.diff(np.sign(eta[live])) != 0)[0][:4]
            tz = t[k] - eta[k] * 0.005 / (eta[k + 1] - eta[k])
            assert np.mean(np.diff(tz)) == pytest.approx(math.pi / wd, rel=0.005)


def test_rigid_body_modes_against_textbook_approximations():
    """Roll subsidence vs the one-degree-of-freedom Lp within 10 %; short period vs the
    two-degree-of-freedom approximation within 5 %; everything stable."""
    P = Params()
    model = Model(P)
    rm = model.rigid_modes()
    af, la, _lo = P.airframe, P.lateral, P.longitudinal
    Lp = af.qbar * af.area * af.span ** 2 / (2 * af.speed) * la.Clp / af.Ix
    assert rm["roll"]["time_constant_s"] == pytest.approx(-1 / Lp, rel=0.10)
    st = model.sys.states
    i = [st.index("alpha"), st.index("q")]
    sp = np.linalg.eigvals(model.A[np.ix_(i, i)])
    wn = math.sqrt(abs(np.prod(sp)))
    assert rm["short_period"]["freq_hz"] == pytest.approx(wn / (2 * math.pi), rel=0.05)
    for mode in rm.values():
        assert all(e.real < 0 for e in mode["eig"])


# -- the seed's figures -----------------------------------------------------------------

def test_steady_turn_matches_seed_fig5():
    """Seed Fig. 5: yaw rate ~3 deg/s, sideslip ~12 deg, rudder ~3 deg into the turn.

    Yaw rate per rudder is calibrated (Cnr is chosen for it), so it is held to 0.1 deg/s
    and the rudder to 0.1 deg. Sideslip is a prediction of Table 6's Clbeta / Clr; the
    model gives 11.9 deg and the seed reads "approximately 12" off a plot: +-1.5 deg.
    Measured over 30-40 s of the turn, in calm air.
    """
    src, tr = fly("steady-turn")
    sel = (tr["t"] > 30) & (tr["t"] < 40)
    r = np.degrees(state(src, tr, "r")[sel]).mean()
    beta = np.degrees(state(src, tr, "beta")[sel]).mean()
    rudder = np.degrees(tr["signals"]["dr"][sel]).mean()
    phi = np.degrees(state(src, tr, "phi")[sel]).mean()
    assert r == pytest.approx(3.0, abs=0.1)
    assert rudder == pytest.approx(-3.0, abs=0.1)      # trailing edge right: right turn
    assert beta == pytest.approx(12.0, abs=1.5)        # slipping: wind from inside
    coordinated = math.degrees(math.atan(src.P.airframe.speed * math.radians(r) / 9.81))
    assert phi > 2 * coordinated                       # "the aircraft has rolled too far"


def test_steady_turn_linear_steady_state_agrees_with_simulation():
    t = steady_turn(Params(), -3.0)
    assert t["r"] == pytest.approx(3.0, abs=0.01)
    assert t["beta"] == pytest.approx(12.0, abs=1.5)


def test_aileron_doublet_shows_adverse_yaw():
    """Seed Fig. 6: yaw ~4 deg/s the wrong way, roll only ~1 deg/s (calibrated Clda,
    Cnda: held to 0.3 deg/s). Adverse means yaw rate anti-correlated with aileron."""
    src, tr = fly("aileron-doublet")
    sel = (tr["t"] > 5) & (tr["t"] < 14)
    r = np.degrees(state(src, tr, "r")[sel])
    p = np.degrees(state(src, tr, "p")[sel])
    da = tr["signals"]["da"][sel]
    sgn = np.sign(da)
    on = sgn != 0
    assert np.max(-sgn[on] * r[on]) == pytest.approx(4.0, abs=0.3)
    assert np.max(sgn[on] * p[on]) == pytest.approx(1.0, abs=0.3)
    first = (tr["t"][sel] > 5.2) & (tr["t"][sel] < 6.0)   # first pulse: roll right
    assert np.mean(r[first]) < -1.0                     # ... yaws left
    assert 0 < np.mean(p[first]) < 1.0                  # ... and barely rolls right
    assert np.max(np.abs(r)) > 3 * np.max(np.abs(p))


def test_rudder_rolls_and_yaws_toward_a_turn():
    """Seed: 'rudder deflection rolls and yaws the aircraft toward a coordinated turn'."""
    src, tr = fly("rudder-doublet")
    sel = (tr["t"] > 5) & (tr["t"] < 7.5)              # first half: rudder +5 deg
    assert np.degrees(state(src, tr, "r")[sel]).mean() < -0.5    # yaw left
    assert np.degrees(state(src, tr, "phi")[sel])[-1] < 0         # rolling left


# -- trim and units ---------------------------------------------------------------------

def test_trim_matches_the_seed():
    af = Params().airframe
    assert af.qbar * af.area * af.CD * af.speed == pytest.approx(230, rel=0.05)   # W
    assert af.mass * 9.81 / af.area == pytest.approx(37, rel=0.1)               # N/m^2
    assert af.CL / af.CD == pytest.approx(36, rel=0.1)
    assert Params().airframe.Ix > 2002                  # misprint fixed: with apparent mass


def test_trimmed_flight_stays_trimmed_in_calm_air():
    """Before the first input (calm, unpowered) every state stays at trim, and the
    channels read the trim values in their units."""
    src, tr = fly("rudder-doublet")
    before = tr["t"] < 4.5
    gust_filters = [i for i, n in enumerate(src.model.sys.states) if n[:2] in (
        "ug", "vg", "wg", "pg", "wk")]       # driven, but their outputs are zero in calm
    X = np.delete(tr["X"][before], gust_filters, axis=1)
    assert np.abs(X).max() < 1e-12
    for g in ("gust_u", "gust_v", "gust_w", "gust_p"):
        assert np.abs(tr["signals"][g][before]).max() < 1e-12
    val = dict(zip(NAMES, tr["eng"][before].mean(0)))
    assert val["accel2"] == pytest.approx(1.0)          # z: load factor, 1 g in trim
    assert val["accel1"] == pytest.approx(-0.003343, abs=1e-6)   # Table 6 a_y bias
    assert val["gyro1"] == val["gyro2"] == 0.0
    assert val["airspeed"] == pytest.approx(7.8, abs=1e-4)          # m/s (float32)
    assert val["alpha"] == pytest.approx(2.0, abs=1e-4)             # deg
    assert val["rwing"] == val["lwing"] == pytest.approx(1600, abs=1e-3)   # N m at 1 g
    assert val["vref"] == pytest.approx(2.5, abs=1e-6)              # V


def test_gust_intensity_is_what_is_configured():
    """sigma_w is the point intensity; the wing sees its spanwise average (x 0.45) after
    the gust-penetration lag (which removes another ~20 % of the variance here)."""
    src = scenario_source("powered-cruise", seed=3, seconds=600)
    src.next_ticks(600 * 200)
    sig = src.truth()["signals"]
    span = math.sqrt(2 * 3.5 / 34.7)
    assert np.std(sig["gust_w"]) == pytest.approx(0.10 * span, rel=0.3)
    assert np.std(sig["gust_w"]) < 0.10 * span
    assert np.std(sig["gust_u"]) == pytest.approx(0.20, rel=0.35)   # 26 m scale: few samples


def test_pedalling_appears_at_two_hertz_only_when_powered():
    def peak(name):
        src = scenario_source(name, seconds=60)
        c = src.next_ticks(60 * 200).astype(float)
        x = c[:, 7] - c[:, 7].mean()                   # accel2 (z)
        f = np.fft.rfftfreq(len(x), 1 / 200)
        a = np.abs(np.fft.rfft(x))
        band = (f > 1.8) & (f < 2.2)
        return a[band].max() / np.median(a[(f > 1) & (f < 3)])
    powered, glide = peak("powered-cruise"), peak("rudder-doublet")
    assert powered > 12 and glide < 6, (powered, glide)


# -- counts, determinism ----------------------------------------------------------------

@pytest.mark.parametrize("name", scenario_names())
def test_counts_in_range_and_no_wrap(name):
    src = scenario_source(name, seed=1)
    c = src.next_ticks(int(src.seconds * 200) + 400)   # past the end: trimmed flight
    assert c.dtype == np.dtype("<i2") and c.shape[1] == 16
    assert c.min() >= 0 and c.max() <= 4095
    # no channel sits at a rail for long (that would mean a calibration clips)
    assert ((c == 0) | (c == 4095)).mean() < 0.001
    # no wrap: tick-to-tick steps are small beside the range
    assert np.abs(np.diff(c.astype(int), axis=0)).max() < 1500


def test_same_seed_same_flight_whatever_the_block_size():
    a = scenario_source("day", seed=7).next_ticks(12000)
    src = scenario_source("day", seed=7)
    b = np.concatenate([src.next_ticks(n) for n in (1, 199, 200, 3600, 8000)])
    assert np.array_equal(a, b)
    c = scenario_source("day", seed=8).next_ticks(12000)
    assert not np.array_equal(a, c)


def test_event_marks_of_day():
    src = scenario_source("day")
    assert len(src.event_marks) == 8
    assert src.event_marks == sorted(src.event_marks)
    assert src.event_marks[0] == 10 * 200


def test_axes_per_flight_configuration():
    lat = scenario_source("elevator-doublet", axes="lateral")
    lon = scenario_source("elevator-doublet", axes="longitudinal")
    assert lat.cfg.axes["gyro1"] == "z" and lon.cfg.axes["gyro1"] == "y"
    a, b = lat.next_ticks(3000), lon.next_ticks(3000)
    assert np.ptp(b[:, 4]) > 3 * np.ptp(a[:, 4])       # pitch gyro sees the doublet
    with pytest.raises(ValueError):
        scenario_source("day", axes={"gyro1": "x"})      # gyro 1 turns only z <-> y


def test_stepper_matches_the_plain_recursion():
    m = Model()
    Ad, Bd = m.discrete(0.005)
    rng = np.random.default_rng(0)
    U = rng.standard_normal((400, len(m.sys.inputs)))
    x0 = rng.standard_normal(m.n_states)
    X1, x1 = run_loop(Ad, Bd, x0, U)
    X2, x2 = Stepper([Ad], Bd).run(x0, U)
    assert np.allclose(X1, X2, rtol=1e-10, atol=1e-10)
    assert np.allclose(x1, x2, rtol=1e-10, atol=1e-10)
