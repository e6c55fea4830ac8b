"""`ledl modes` on a simulated five-minute powered cruise against the flight model's own
structural modes (the truth file's /modes; issue 23), through the command a user runs.

The default "calm dawn" air and its local gusts shake the structure; the pilot pedals at
~2 Hz. One seed here (the suite's budget): the issue's goal holds on 27 of 36 seeds at
five minutes (docs/FREQUENCY.md "Modes now"), and this is one of them, so the test guards
the method against regressions, not its recall; bench/modes_second.py flies more and
scores them.
"""
import json

import pytest
from click.testing import CliRunner

import freqtruth
from ledl.cli import cli

SEED = 16    # a seed the goal holds on (7 matched, none false: docs/FREQUENCY.md)


@pytest.fixture(scope="module")
def cruise(tmp_path_factory):
    """(JSON of `ledl modes`, its text, truth modes, the flight, the diagram)."""
    d = tmp_path_factory.mktemp("cruise")
    path, truth = freqtruth.cruise(d, SEED)
    r = CliRunner().invoke(cli, ["modes", str(path), "--json", str(d / "modes.json")])
    assert r.exit_code == 0, r.output
    return (json.loads((d / "modes.json").read_text()), r.output, truth, path,
            path.with_name(f"{path.stem}-stabilisation.png"))


def test_modes_of_the_simulator_are_found_with_their_damping(cruise):
    """At least 4 of the 10 within 3 % in frequency and 40 % in damping (or within 3 of
    an informative damping bound), at most one reported mode that is not one of them."""
    data, _, truth, _, _ = cruise
    matched, false = freqtruth.score_modes(data["modes"], truth)
    assert len(matched) >= 4, (sorted(matched), data["modes"])
    assert len(false) <= 1, false
    for m in data["modes"]:
        assert {"frequency_hz", "damping", "frequency_bound", "damping_bound", "kind",
                "table4", "channels"} <= set(m)
        if m["kind"] == "mode":
            assert 0 < m["damping"] < 0.35 and m["damping_bound"] > 0
            # never below the loads' colour term (modes.COLOUR_BIAS)
            assert m["frequency_bound"] >= 0.5 * m["damping"] ** 2 * m["frequency_hz"] * 0.999
            assert m["channels"] and set(m["channels"]) <= set(data["channels"])
            assert m["table4"] is None or abs(
                dict((n, f) for n, f, _ in truth)[m["table4"]] / m["frequency_hz"] - 1) < 0.15


def test_pedalling_and_its_harmonic_are_harmonics_not_modes(cruise):
    data, text, _, _, _ = cruise
    harmonics = [m for m in data["modes"] if m["kind"] == "harmonic"]
    fundamental = [h for h in harmonics if abs(h["frequency_hz"] - 2.0) < 0.15]
    second = [h for h in harmonics if abs(h["frequency_hz"] - 4.0) < 0.3]
    assert fundamental and second, harmonics
    f0 = fundamental[0]["frequency_hz"]
    assert not freqtruth.modes_at_lines(data["modes"], f0)  # nothing lightly damped there
    assert "harmonic" in text


def test_close_pairs_and_the_diagram_are_reported(cruise):
    data, text, _, _, png = cruise
    pairs = {tuple(p["table4"]): p for p in data["close_pairs"]}
    assert set(pairs) == {(10, 11), (12, 13)}
    for p in pairs.values():
        assert isinstance(p["resolved"], bool) and p["note"]
    assert "Table 4 10/11" in text and "Table 4 12/13" in text
    assert png.exists() and png.stat().st_size > 20_000
    assert f"stabilisation diagram: {png}" in text


def test_window_and_bad_requests(cruise, tmp_path):
    _, _, _, path, _ = cruise
    r = CliRunner().invoke(cli, ["modes", str(path), "--window", "10:40",
                                 "--plot", str(tmp_path / "d.png")])
    assert r.exit_code == 1 and "too short a stretch" in r.output
    assert "Traceback" not in r.output
    r = CliRunner().invoke(cli, ["modes", str(path), "--window", "40:10"])
    assert r.exit_code == 2
    r = CliRunner().invoke(cli, ["modes", str(path), "--json", str(path)])
    assert r.exit_code == 2 and "never replace inputs" in r.output


def test_the_spectral_fit_is_asked_for_by_its_flag(cruise, monkeypatch):
    """The spectral-fit pass runs by default and --no-spectral-fit turns it off
    (FREQUENCY.md 5b); the pass itself is tested on arrays (test_mlfit.py)."""
    from ledl.analysis.frequency import modes

    _, _, _, path, _ = cruise
    real, asked = modes.flight_modes, []

    def spy(fl, window=None, s=modes.MODAL):
        asked.append(s.ml_pass)
        return real(fl, window, s)

    monkeypatch.setattr(modes, "flight_modes", spy)
    for flag in ([], ["--no-spectral-fit"], ["--spectral-fit"]):   # a short window:
        r = CliRunner().invoke(cli, ["modes", str(path), "--window", "10:40", *flag])
        assert r.exit_code == 1 and "too short a stretch" in r.output     # refused, cheaply
    assert asked == [1, 0, 1]
