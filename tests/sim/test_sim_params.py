"""`ledl sim --param NAME=VALUE`: flight-model overrides by the truth file's names."""
import pytest

from ledlmodel import Params
from ledlmodel.params import flat
from ledlsim import server


def test_param_names_are_the_truth_files():
    P = Params().with_flat({"lateral.Cnbeta": "0.0007", "control_through_boom": "false",
                            "atmosphere.sigma_uv": 0})
    f = flat(P)
    assert f["lateral.Cnbeta"] == 0.0007 and f["control_through_boom"] is False
    assert f["atmosphere.sigma_uv"] == 0.0
    assert flat(Params())["lateral.Cnbeta"] != 0.0007          # the default is untouched


@pytest.mark.parametrize("bad", [{"lateral.Cnbetaa": "1"}, {"control_through_boom": "maybe"},
                                 {"lateral.Cnbeta": "big"}])
def test_bad_overrides_are_refused(bad):
    with pytest.raises(ValueError):
        Params().with_flat(bad)


def test_parser_and_source_take_the_overrides():
    args = server.build_parser().parse_args(
        ["--scenario", "rudder-doublet", "--param", "lateral.Cnbeta=0.0007",
         "--param", "control_through_boom=false"])
    sim = server.SimLogger(scenario=args.scenario, flights=[25], params=args.param)
    src = sim.source
    assert src.P.lateral.Cnbeta == 0.0007 and not src.P.control_through_boom
    with pytest.raises(ValueError):
        server.SimLogger(scenario="synthetic", params=args.param)
    with pytest.raises(SystemExit):
        server.build_parser().parse_args(["--param", "novalue"])


def test_unknown_param_is_one_line_exit_1(capsys):
    assert server.main(["--scenario", "rudder-doublet", "--param", "lateral.nope=1"]) == 1
    assert "unknown flight-model parameter" in capsys.readouterr().err
