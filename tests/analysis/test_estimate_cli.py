"""`ledl estimate`'s edges (issue 25): bad priors, aircraft constants and windows are one
line and a documented exit status; manoeuvres are numbered as the report numbers them;
a manoeuvre of one axis is not fitted with the other's model; a fit that did not
converge is not a success; an output never replaces an input."""
import h5py
import pytest
from click.testing import CliRunner

import flightgen as fg
from ledl.analysis.estimate import oe
from ledl.cli import cli
from ledl.errors import Exit

STILL = {"atmosphere.sigma_uv": 0, "atmosphere.sigma_w": 0, "control_through_boom": "false"}
ROWS = [(0.5, 2.5, "elevator_doublet", "estimation"),
        (5.0, 10.2, "rudder_doublet", "estimation")]


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    frames, _ = fg.simulate(seed=0, overrides=STILL)
    return fg.write_flight(tmp_path_factory.mktemp("cli") / "flight-001.h5", frames, ROWS)


def _run(*args):
    r = CliRunner().invoke(cli, ["estimate", *map(str, args)])
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    return r, lines


@pytest.mark.parametrize("prior, code, says", [
    ("Cn_beta=nan", Exit.USAGE, "finite"),
    ("Cn_beta=inf", Exit.USAGE, "finite"),
    ("tau=-0.1", Exit.ERROR, "lag cannot be negative"),
])
def test_non_finite_or_non_physical_priors_are_refused(flight, prior, code, says):
    r, lines = _run(flight, "--prior", prior, "--no-save")
    assert r.exit_code == code and says in r.output, r.output
    assert len(lines) <= 3 and "Traceback" not in r.output    # click's usage + one line


@pytest.mark.parametrize("text, says", [
    ("mass = 0", "mass = 0 must be positive"),
    ("rho = -1.2", "rho = -1.2 must be positive"),
    ("Ix = nan", "Ix = nan is not a number"),
    ("Iy = \"big\"", "Iy must be a number"),
    ("span = inf", "span = inf is not a number"),
])
def test_non_physical_aircraft_constants_are_refused(flight, tmp_path, text, says):
    ac = tmp_path / "aircraft.toml"
    ac.write_text(text + "\n")
    r, lines = _run(flight, "--aircraft", ac, "--no-save")
    assert r.exit_code == Exit.ERROR and says in r.output, r.output
    assert len(lines) == 1


def test_priors_file_values_are_checked(flight, tmp_path):
    pf = tmp_path / "priors.toml"
    pf.write_text("Cn_beta = nan\n")
    r, lines = _run(flight, "--priors", pf, "--no-save")
    assert r.exit_code == Exit.ERROR and "finite" in r.output and len(lines) == 1
    pf.write_text("Cn_beta = \"x\"\n")
    r, lines = _run(flight, "--priors", pf, "--no-save")
    assert r.exit_code == Exit.ERROR and "must be a number" in r.output


@pytest.mark.parametrize("window, code, says", [
    ("100:200", Exit.ERROR, "not inside the flight"),
    ("10:1e9", Exit.ERROR, "not inside the flight"),
    ("0:inf", Exit.USAGE, "finite"),
    ("nan:3", Exit.USAGE, "finite"),
])
def test_windows_beyond_the_flight_are_refused_at_once(flight, window, code, says):
    r, _ = _run(flight, "--window", window, "--no-save")
    assert r.exit_code == code and says in r.output, r.output


def test_manoeuvres_count_from_one_and_keep_to_their_axis(flight, tmp_path):
    out = tmp_path / "e.json"
    r, _ = _run(flight, "--manoeuvre", 2, "--json", out, "--no-save")
    assert r.exit_code == 0, r.output
    assert "M2 rudder doublet" in r.output and "longitudinal" not in r.output
    r, _ = _run(flight, "--manoeuvre", 0, "--no-save")
    assert r.exit_code == Exit.USAGE
    # row 1 says elevator doublet, but the elevator never moves in this flight
    r, lines = _run(flight, "--manoeuvre", 1, "--no-save")
    assert r.exit_code == Exit.ERROR and "no control moves" in r.output and len(lines) == 1
    r, lines = _run(flight, "--manoeuvre", 2, "--axis", "longitudinal", "--no-save")
    assert r.exit_code == Exit.ERROR and "moves no longitudinal control" in r.output


def test_a_fit_that_did_not_converge_is_exit_10_and_not_stored(flight, tmp_path,
                                                               monkeypatch):
    real = oe.fit

    def stuck(problem, **kw):
        f = real(problem, **kw)
        f.converged, f.reason = False, "iteration limit (test)"
        return f

    monkeypatch.setattr(oe, "fit", stuck)
    path = fg.write_flight(tmp_path / "flight-002.h5",
                           fg.simulate(seed=1, overrides=STILL)[0])
    out = tmp_path / "e.json"
    r, _ = _run(path, "--method", "output-error", "--json", out)
    assert r.exit_code == Exit.NOT_CONVERGED == 11 and "did not converge" in r.output
    assert out.exists() and '"converged": false' in out.read_text()
    with h5py.File(path) as h5:
        assert "estimate" not in h5


def test_outputs_never_replace_inputs(flight, tmp_path):
    before = flight.read_bytes()
    r, lines = _run(flight, "--no-save", "--json", flight)
    assert r.exit_code == Exit.ERROR and "input of this command" in r.output
    assert flight.read_bytes() == before
    ac = tmp_path / "aircraft.toml"
    ac.write_text("mass = 110\n")
    r, _ = _run(flight, "--no-save", "--aircraft", ac, "--plot", ac)
    assert r.exit_code == Exit.ERROR and ac.read_text() == "mass = 110\n"


def test_doublets_left_out_by_their_verdict_are_named():
    """The default selection takes doublets judged usable; when it finds none, the error
    names those it left out and how to fit one anyway."""
    from types import SimpleNamespace

    from ledl.analysis.estimate.flight import judged_out

    table = [dict(number=1, type="rudder_doublet", verdict="estimation"),
             dict(number=2, type="elevator_doublet", verdict="qualitative"),
             dict(number=3, type="aileron_doublet", verdict="refly"),
             dict(number=4, type="rudder_sweep", verdict="qualitative")]
    fl = SimpleNamespace(manoeuvres=table)
    assert judged_out(fl, "longitudinal") == ["M2 elevator doublet: qualitative"]
    assert judged_out(fl) == ["M2 elevator doublet: qualitative",
                              "M3 aileron doublet: refly"]
    assert judged_out(SimpleNamespace(manoeuvres=[])) == []
