"""The ground model and the sensor faults of the simulator (ledlsim.ground,
ledlsim.sensorfaults) and their `ledl sim` options."""
import numpy as np
import pytest

from ledlsim import ground, sensorfaults, server
from ledlsim.ground import CHANNEL_NAMES, CREW_ORDER, GroundSource
from ledlsim.sensorfaults import FaultySource, parse

TICKS = 200 * 60


def test_ground_source_is_deterministic_and_in_range():
    a = GroundSource(seed=3).next_ticks(TICKS)
    b_src = GroundSource(seed=3)
    b = np.concatenate([b_src.next_ticks(n) for n in (7, 993, TICKS - 1000)])
    assert a.dtype == np.dtype("<i2") and a.shape == (TICKS, 16)
    assert np.array_equal(a, b)
    assert a.min() >= 0 and a.max() <= 4095
    assert not np.array_equal(a, GroundSource(seed=4).next_ticks(TICKS))


def test_the_crew_moves_one_control_at_a_time_through_its_range_over_and_over():
    x = GroundSource(seed=1, crew=True).next_ticks(TICKS).astype(float)
    rest = GroundSource(seed=1, crew=False).next_ticks(TICKS).astype(float)
    moved = np.abs(x - rest) > 50
    controls = [ch for _n, ch, _a, _b in CREW_ORDER]
    assert not moved[:, [c for c in range(16) if c not in controls]].any()
    assert (moved[:, controls].sum(axis=1) <= 1).all()  # never two at once
    for name, ch, first, second in CREW_ORDER:
        d = x[:, ch] - rest[:, ch]
        assert d.max() == pytest.approx(max(first, second), abs=15), name
        assert d.min() == pytest.approx(min(first, second), abs=15), name
        first_move = np.flatnonzero(np.abs(d) > 100)[0]
        assert np.sign(d[first_move]) == np.sign(first), name
        starts = np.flatnonzero(np.diff((np.abs(d) > 100).astype(int)) == 1)
        assert len(starts) >= 2  # the cycle repeats (27 s) within the minute


@pytest.mark.parametrize("kind", sensorfaults.KINDS)
def test_each_fault_changes_only_its_channel(kind):
    clean = GroundSource(seed=2).next_ticks(4000).astype(float)
    src = FaultySource(GroundSource(seed=2), [parse(f"gyro1:{kind}", CHANNEL_NAMES)], seed=2)
    got = np.concatenate([src.next_ticks(1000) for _ in range(4)]).astype(float)
    others = [c for c in range(16) if c != 4]
    assert np.array_equal(got[:, others], clean[:, others])
    g, c = got[:, 4], clean[:, 4]
    if kind == "stuck":
        assert np.ptp(g) == 0 and g[0] == c[0]
    elif kind == "saturated":
        assert (g == 4095).all()
    elif kind == "noisy":
        assert np.std(g - c) > 15
    elif kind == "reversed":
        assert np.array_equal(g, 4095 - c)
    elif kind == "drift":
        assert np.mean(g[-200:] - c[-200:]) == pytest.approx(5.0 * 19, abs=3)
    elif kind == "floating":
        assert np.std(np.diff(g)) > 20 and abs(np.mean(g) - c[0]) < 400


def test_fault_specs_are_checked():
    assert parse("rudder:reversed", CHANNEL_NAMES) == sensorfaults.SensorFault(9, "reversed",
                                                                               "rudder")
    assert parse("9:stuck", CHANNEL_NAMES).name == "rudder"
    for bad in ("rudder", "rudder:bent", "wing:stuck", "16:stuck"):
        with pytest.raises(ValueError):
            parse(bad, CHANNEL_NAMES)


def test_sim_options_choose_the_source():
    args = server.build_parser().parse_args(["--ground-crew", "--sensor-fault", "vref:drift",
                                             "--sensor-fault", "rudder:stuck", "--seed", "5"])
    src = ground.source_from_args(args)
    assert isinstance(src, FaultySource) and isinstance(src.source, GroundSource)
    assert [(x.name, x.kind) for x in src.faults] == [("vref", "drift"), ("rudder", "stuck")]
    assert ground.source_from_args(server.build_parser().parse_args([])) is None
    plain = ground.source_from_args(server.build_parser().parse_args(["--ground-crew"]))
    assert isinstance(plain, GroundSource) and plain.crew


def test_a_bad_fault_is_one_line_and_exit_1(capsys):
    assert server.main(["--sensor-fault", "rudder:bent"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "rudder:bent" in err[0] and err[0].startswith("ledl sim:")


def test_battery_option_goes_to_the_firmware():
    args = server.build_parser().parse_args(["--battery-mv", "3300", "--firmware-arg=-x"])
    assert ground.firmware_args(args) == ["-x", "--battery-mv", "3300"]
    assert ground.firmware_args(server.build_parser().parse_args([])) == []
