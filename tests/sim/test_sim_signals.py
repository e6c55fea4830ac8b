"""The synthetic signal source: shape, range, determinism, the plug-in interface."""

import numpy as np
import pytest

from ledlsim import signals


def test_shape_dtype_range():
    s = signals.get_source("synthetic", seed=3)
    assert (s.n_channels, s.tick_hz) == (16, 200)
    x = s.next_ticks(2000)
    assert x.shape == (2000, 16) and x.dtype == np.dtype("<i2")
    assert x.min() >= 0 and x.max() <= 4095
    assert s.next_ticks(0).shape == (0, 16)


def test_deterministic_for_a_seed_whatever_the_chunking():
    a = signals.synthetic(7).next_ticks(1000)
    s = signals.synthetic(7)
    b = np.concatenate([s.next_ticks(n) for n in (1, 10, 189, 400, 400)])
    assert np.array_equal(a, b)
    assert not np.array_equal(a, signals.synthetic(8).next_ticks(1000))


def test_plausible_signals():
    x = signals.synthetic(1).next_ticks(60 * 200).astype(float)
    std = x.std(axis=0)
    assert np.all(std[:14] > 10)  # every sensor moves...
    assert np.all(std[:14] < 400)  # ...by a few hundred counts at most
    assert abs(x[:, signals.VREF].mean() - signals._VREF_COUNTS) < 1 and std[signals.VREF] < 2
    assert np.all(np.abs(x[:, :14].mean(axis=0) - 2048) < 700)


def _peak_near(x, hz, width=0.1):
    spec = np.abs(np.fft.rfft(x - x.mean()))
    f = np.fft.rfftfreq(len(x), 1 / 200)
    band = (f > hz - width) & (f < hz + width)
    others = (f > 1.5) & (f < 2.5) & ~band
    return spec[band].max() / np.median(spec[others])


def test_pedalling_only_when_powered():
    powered = signals.get_source("synthetic", 2).next_ticks(60 * 200)[:, signals.ACCEL2]
    glide = signals.get_source("synthetic-glide", 2).next_ticks(60 * 200)[:, signals.ACCEL2]
    assert _peak_near(powered.astype(float), 2.0, 0.05) > 20
    assert _peak_near(glide.astype(float), 2.0, 0.05) < 10


def test_structural_mode_shows_on_the_wing():
    x = signals.get_source("synthetic-glide", 4).next_ticks(120 * 200)[:, signals.RWING]
    assert _peak_near(x.astype(float), 0.559, 0.03) > 5


def test_scenarios_and_unknown_names():
    names = signals.scenario_names()
    assert names[:2] == ["synthetic", "synthetic-glide"]
    with pytest.raises(KeyError):
        signals.get_source("no-such-scenario")


class _StandInModel:
    """A flight model offering one scenario whose source writes a truth file."""

    @staticmethod
    def scenario_names():
        return ["rudder-doublet"]

    @staticmethod
    def scenario_source(name, seed, **kw):
        source = signals.synthetic(seed, powered=False)
        source.write_truth = lambda path: None
        source.kw = kw
        return source


def test_other_scenarios_go_to_the_flight_model(monkeypatch):
    monkeypatch.setitem(__import__("sys").modules, "ledlmodel", _StandInModel)
    assert signals.scenario_names() == ["synthetic", "synthetic-glide", "rudder-doublet"]
    source = signals.get_source("rudder-doublet", 5, axes="lateral")
    assert source.kw == {"axes": "lateral"} and source.next_ticks(3).shape == (3, 16)
    assert signals.supports_truth(source)
    assert not signals.supports_truth(signals.get_source("synthetic"))
    with pytest.raises(KeyError):
        signals.get_source("spin", 5)
