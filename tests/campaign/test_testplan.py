"""The test card: the seed's Table 5 as the starting card, and each point's status
derived from the verdicts of the manoeuvres flown in its condition (never typed)."""
import pytest

from ledl.campaign import testplan as tp
from ledl.errors import FormatError


@pytest.mark.parametrize("verdicts, repeats, status", [
    ([], 3, tp.NOT_FLOWN),
    (["estimation"] * 3, 3, tp.COMPLETE),
    (["estimation", "refly", "estimation", "qualitative", "estimation"], 3, tp.COMPLETE),
    (["estimation", "refly"], 3, tp.AWAITING),
    (["qualitative", "refly"], 3, tp.REFLY),
    (["refly"], 1, tp.REFLY),
    (["qualitative", "qualitative"], 2, tp.QUALITATIVE_ONLY),
    (["estimation"], 1, tp.COMPLETE),
])
def test_status_from_hand_made_verdicts(verdicts, repeats, status):
    assert tp.status_of(verdicts, repeats) == status


def test_table5_is_the_starting_card():
    plan = tp.parse(tp.table5_text())
    assert [c.name for c in plan.conditions] == [c[0] for c in tp.TABLE5_CONDITIONS]
    assert [i.type for i in plan.inputs] == [r[0] for r in tp.TABLE5_INPUTS]
    cells = {(p.input, p.condition): p.cell for p in plan.points}
    assert cells[("rudder_doublet", "towed")] == "2"
    assert cells[("aileron_doublet", "powered_18mph")] == "0.5"
    assert cells[("rudder_sweep", "long_liftwire")] == "*"
    assert ("elevator_doublet", "long_liftwire") not in cells        # Table 5: "_"
    assert len(plan.points) == 3 * 7 + 2 + 6
    assert all(p.repeats == tp.REPEATS for p in plan.points)
    assert plan.condition("towed").priority == 1                      # seed: first column
    v15 = plan.condition("powered_15mph").speed
    assert v15[0] < 6.7 < v15[1] and plan.condition("powered_15mph").powered is True
    assert plan.condition("short_liftwire").tags == (("liftwire", "short"),)


def _flight(powered=None, speed=7.8, launch=None, tags=None):
    return dict(powered=powered, trim_speed=speed, launch=launch, tag_dict=tags or {})


def test_coverage_matches_condition_by_measurement_and_tags():
    plan = tp.parse(tp.table5_text())
    flights = {"a": _flight(powered=0, speed=7.8), "b": _flight(powered=1, speed=6.8),
               "c": _flight(powered=None, launch="towed", tags={"liftwire": "short"}),
               "d": _flight(powered=1, speed=7.4)}
    ms = [dict(flight="a", number=1, type="rudder_doublet", verdict="estimation",
               trim_speed=7.8),
          dict(flight="a", number=2, type="rudder_doublet", verdict="refly", trim_speed=7.7),
          dict(flight="b", number=1, type="rudder_doublet", verdict="refly", trim_speed=6.7),
          dict(flight="c", number=1, type="rudder_sweep", verdict="qualitative",
               trim_speed=None),
          dict(flight="d", number=1, type="rudder_doublet", verdict="estimation",
               trim_speed=7.4)]
    got = {(c.point.input, c.point.condition): c for c in tp.coverage(plan, ms, flights)}
    towed = got[("rudder_doublet", "towed")]
    assert towed.status == tp.AWAITING and [m["number"] for m in towed.manoeuvres] == [1, 2]
    assert got[("rudder_doublet", "powered_15mph")].status == tp.REFLY
    assert got[("rudder_doublet", "powered_18mph")].status == tp.NOT_FLOWN  # 7.4: between
    short = got[("rudder_sweep", "short_liftwire")]
    assert short.status == tp.QUALITATIVE_ONLY
    assert got[("rudder_sweep", "towed")].status == tp.QUALITATIVE_ONLY    # notes: towed
    assert got[("rudder_sweep", "long_liftwire")].status == tp.NOT_FLOWN


def test_a_card_of_ones_own(tmp_path):
    (tmp_path / tp.FILE_NAME).write_text(
        'title = "rudder at two speeds"\n'
        '[conditions.slow]\nspeed = [6.0, 7.0]\n[conditions.fast]\nspeed = [8.5, 9.5]\n'
        'priority = 2\n[[inputs]]\ntype = "rudder_doublet"\nrepeats = 2\n'
        'points = { slow = "2", fast = { cell = "2", repeats = 5, priority = 1 } }\n')
    plan = tp.load(tmp_path)
    assert [(p.condition, p.repeats, p.priority) for p in plan.points] == \
        [("slow", 2, 1), ("fast", 5, 1)]
    assert tp.load(tmp_path / "elsewhere") is None


@pytest.mark.parametrize("text, why", [
    ("title = ", "not TOML"),
    ("title = 'x'\n", r"no \[conditions"),
    ("[conditions.a]\nspeed = [9, 7]\n[[inputs]]\ntype = 'x'\npoints = {a = '1'}\n",
     "speed must be"),
    ("[conditions.a]\n[[inputs]]\ntype = 'x'\npoints = {b = '1'}\n", "no condition named"),
    ("[conditions.a]\n[[inputs]]\ntype = 'x'\nrepeats = 0\npoints = {a = '1'}\n",
     "repeats must be"),
])
def test_a_bad_card_is_one_line(text, why):
    with pytest.raises(FormatError, match=why) as exc:
        tp.parse(text, "card.toml")
    assert "\n" not in str(exc.value) and str(exc.value).startswith("card.toml: ")
