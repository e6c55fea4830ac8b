"""The debrief pack: figures carry the axes, labels and units expected (checked on the
Figure objects), the same flight gives the same PNG bytes, the HTML refers only to files
that exist, and `ledl report` takes a flight file, a dump or a logger folder."""
import html.parser
import re

import numpy as np
import pytest
from click.testing import CliRunner

import dayflights as flightgen
from ledl.analysis import figures
from ledl.analysis.debrief import plots
from ledl.analysis.frequency import spectra
from ledl.analysis.flightdata import load_flight
from ledl.analysis.debrief import render
from ledl.analysis.debrief.flight import render_flight
from ledl.analysis.debrief.report import build_report
from ledl.analysis.debrief.section import FlightContext, Section
from ledl.analysis.manoeuvres.table import analyse
from ledl.cli import cli
from ledl.errors import LedlError


class _Refs(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs = []

    def handle_starttag(self, tag, attrs):
        for k, v in attrs:
            if k in ("src", "href"):
                self.refs.append(v)


def _refs(page):
    p = _Refs()
    p.feed(page.read_text())
    return p.refs


def _assert_links_resolve(out):
    pages = list(out.glob("*.html"))
    assert pages
    for page in pages:
        for ref in _refs(page):
            assert not re.match(r"^[a-z]+:", ref), f"{page.name}: external {ref}"
            target = ref.split("#")[0]
            if target:
                assert (out / target).is_file(), f"{page.name} refers to missing {ref}"


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    d = tmp_path_factory.mktemp("fig")
    samples, truth = flightgen.model_counts("day", seed=0)
    eng = load_flight(flightgen.write(d / "eng.h5", samples, marks=truth["marks"],
                                      gaps=[(150.0, 40)], calibrated=True))
    raw = load_flight(flightgen.write(d / "raw.h5", samples, marks=truth["marks"]))
    return eng, analyse(eng), raw, analyse(raw)


def _ylabels(fig):
    return [ax.get_ylabel() for ax in fig.axes]


def test_strip_chart_panels_units_marks_gaps_and_manoeuvres(flights):
    fl, found, raw, raw_found = flights
    fig = plots.strip_chart(fl, found, "t")
    labels = _ylabels(fig)
    assert labels[0] == "Controls\n[deg]" and "Rates\n[deg/s]" in labels
    assert "Normal accel\n[m/s²]" in labels and "Wing bending\n[N m]" in labels
    assert "Airspeed\n[m/s]" in labels
    assert fig.axes[-1].get_xlabel() == "time since flight start [s]"
    # one shared time axis
    assert all(ax.get_shared_x_axes().joined(fig.axes[0], ax) for ax in fig.axes)
    legend = [t.get_text() for t in fig.axes[1].get_legend().get_texts()]
    assert legend == ["yaw rate r (gyro1)", "roll rate p (gyro2)"]
    top = fig.axes[0]
    spans = [p for p in top.patches]
    colours = {tuple(np.round(p.get_facecolor()[:3], 3)) for p in spans}
    assert len(spans) == len(found) + 1  # every manoeuvre shaded, plus the gap
    assert len(colours) >= 2
    dashed = [ln for ln in top.get_lines() if ln.get_linestyle() == "--"]
    assert len(dashed) == len(fl.marks)
    # counts-only flight: the same panels in counts
    assert _ylabels(plots.strip_chart(raw, raw_found))[0] == "Controls\n[counts]"


def test_a_flight_whose_header_was_lost_still_gets_a_page(tmp_path):
    from ledl.store.decode import Flight
    from ledl.store.hdf5 import write_flight

    samples, _ = flightgen.model_counts("day", seed=0)
    chans = [{"name": None, "input": i} for i in range(16)]
    fl = Flight(number=3, header=None, channels=chans, rate_hz=20, start_frame=0,
                samples=samples[:2000], gaps=[], marks=[], ended=False, seqs=[5])
    path = write_flight(tmp_path / "flight-003.h5", fl, 7)
    data = load_flight(path)
    assert set(data.channels) == {f"ch{i:02d}" for i in range(16)}
    fig = plots.strip_chart(data, [])
    assert _ylabels(fig) == ["Other channels\n[counts]"] * 4
    index = build_report(path, tmp_path / "r").index
    _assert_links_resolve(index.parent)
    assert "No manoeuvres found" in (index.parent / "flight-003.html").read_text()
    page = render_flight(path, tmp_path / "one", "flight-003")   # one page alone
    assert page.html.read_text() == (index.parent / "flight-003.html").read_text()
    assert [p.name for p in page.images] == ["strip.png"]   # no named strains: no spectra


def test_manoeuvre_figure_has_the_inputs_on_top(flights):
    fl, found, *_ = flights
    turn = next(m for m in found if m.type == "steady_turn")
    fig = plots.manoeuvre_figure(fl, turn, 5)
    assert fig.axes[0].get_ylabel() == "Controls\n[deg]"
    assert [ln.get_label() for ln in fig.axes[0].get_lines() if ln.get_linestyle() == "-"] \
        == ["rudder"]
    assert "Sideslip\n[deg]" in _ylabels(fig)
    lo, hi = fig.axes[0].get_xlim()
    assert lo == pytest.approx(turn.start - 5) and hi == pytest.approx(turn.end + 10)
    assert turn.verdict in fig.texts[0].get_text()
    sweep = next(m for m in found if m.type == "elevator_sweep")
    assert "Angle of attack\n[deg]" in _ylabels(plots.manoeuvre_figure(fl, sweep, 7))


def test_spectra_figure_marks_table4_modes(flights):
    fl, *_ = flights
    sp = spectra.flight_spectra(fl)
    assert [s.channel for s in sp] == ["rwing", "lwing", "tail_up", "tail_side", "gyro1", "gyro2"]
    fig = plots.spectra_figure(fl, sp, spectra.TABLE4_MODES)
    assert _ylabels(fig) == ["Strain gauges\nPSD [(N m)²/Hz]", "Rate gyros\nPSD [(deg/s)²/Hz]"]
    assert fig.axes[0].get_yscale() == "log"
    assert "frequency [Hz]" in fig.axes[-1].get_xlabel()
    vlines = [ln.get_xdata()[0] for ln in fig.axes[0].get_lines() if ln.get_linestyle() == ":"]
    assert vlines == [f for _, f, _ in spectra.TABLE4_MODES]
    rows = spectra.mode_table(sp)
    assert [r[0] for r in rows] == list(range(7, 17))
    assert all(r[3] is None or abs(r[3] - r[1]) <= 0.15 * r[1] for r in rows)


def test_spectrum_finds_a_known_peak():
    rng = np.random.default_rng(3)
    t = np.arange(0, 300, 0.05)
    x = np.sin(2 * np.pi * 2.267 * t) + rng.normal(0, 1, t.size)
    x[2000:2100] = np.nan  # a gap is skipped, not smeared
    f, p = spectra.welch_psd(x, 20.0)
    assert abs(spectra.find_peaks(f, p)[0] - 2.267) < 0.05


def test_same_flight_same_png_bytes(flights, tmp_path):
    fl, found, *_ = flights
    a = figures.save(plots.manoeuvre_figure(fl, found[0], 1), tmp_path / "a.png")
    b = figures.save(plots.manoeuvre_figure(fl, found[0], 1), tmp_path / "b.png")
    assert a.read_bytes() == b.read_bytes()


def test_report_of_a_folder_a_file_and_a_dump(day_download, tmp_path):
    folder, h5, _truth = day_download
    rep = build_report(folder, tmp_path / "r1", workers=1)      # in this process, in order
    index = rep.index
    assert index == tmp_path / "r1" / "index.html" and str(rep) == str(index)
    assert [p.name for p in rep.pages] == ["flight-001"] and rep.skipped == []
    _assert_links_resolve(index.parent)
    text = (index.parent / "flight-001.html").read_text()
    for word in ("rudder doublet", "steady turn", "estimation", "Table 4", "strip.png"):
        assert word in text
    assert len(list((index.parent / "flight-001").glob("manoeuvre-*.png"))) == 8
    r = CliRunner().invoke(cli, ["report", str(h5), "--out", str(tmp_path / "r2")])
    assert r.exit_code == 0, r.output
    assert "index.html" in r.output
    _assert_links_resolve(tmp_path / "r2")
    # rendered on every core (forked workers): the same figures, byte for byte
    for png in rep.pages[0].images:
        assert (tmp_path / "r2" / "flight-001" / png.name).read_bytes() == png.read_bytes()
    dump = next(folder.glob("*.dump"))
    r = CliRunner().invoke(cli, ["report", str(dump), "--out", str(tmp_path / "r3")])
    assert r.exit_code == 0, r.output
    _assert_links_resolve(tmp_path / "r3")
    assert "dutch roll" in (tmp_path / "r3" / "index.html").read_text()


def test_bad_input_is_one_line_and_exit_1(tmp_path):
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"not hdf5 at all")
    r = CliRunner().invoke(cli, ["report", str(junk), "--out", str(tmp_path / "o")])
    assert r.exit_code == 1 and "not an HDF5 file" in r.output
    assert "Traceback" not in r.output and len(r.output.strip().splitlines()) == 1
    empty = tmp_path / "empty"
    empty.mkdir()
    r = CliRunner().invoke(cli, ["report", str(empty)])
    assert r.exit_code == 1 and "no flight-*.h5" in r.output
    r = CliRunner().invoke(cli, ["report", "--help"])
    assert r.exit_code == 0 and "PATH" in r.output


def _line_figure(data):
    fig = figures.new_figure(2.0, 1.5)
    fig.add_subplot().plot(data.y)
    return fig


def _with_figure(ctx):
    return Section([f"<p>{ctx.name}</p>"], [ctx.figure("line.png", _line_figure, ctx.fl)])


def _nothing(ctx):
    return None


def _fails_on_bad(ctx):
    if ctx.name == "bad":
        raise LedlError("bad: cannot be shown")
    return Section(["<p>more</p>"])


@pytest.mark.parametrize("workers", [1, 2])
def test_renderer_runs_every_pages_sections_and_figures(tmp_path, workers):
    """In order here (1) or in forked workers (2): the parts in section order, a section
    with nothing to show left out, a failing page reported alone, figures written."""
    from types import SimpleNamespace

    ctxs = [FlightContext(tmp_path / f"{n}.h5", SimpleNamespace(y=np.arange(10.0) * k), [],
                          tmp_path, n, n) for k, n in enumerate(("a", "bad", "c"))]
    done = render.render([(c, (_with_figure, _nothing, _fails_on_bad)) for c in ctxs], workers)
    assert [d.error is None for d in done] == [True, False, True]
    assert str(done[1].error) == "bad: cannot be shown"
    assert [p for s in done[2].sections for p in s.parts] == ["<p>c</p>", "<p>more</p>"]
    assert done[2].images == [tmp_path / "c" / "line.png"]
    assert done[2].images[0].read_bytes()[:4] == b"\x89PNG"


def test_a_pages_shared_objects_cross_to_workers_by_reference(tmp_path):
    from types import SimpleNamespace

    big = SimpleNamespace(y=np.zeros(1_000_000))
    ctx = FlightContext(tmp_path / "f.h5", big, [], tmp_path, "f", "f")
    job = ctx.figure("line.png", _line_figure, ctx.fl)
    assert len(render._dumps(job)) > 8e6             # by value: the data itself
    render._SHARED[id(big)] = big
    try:
        blob = render._dumps(job)
        assert len(blob) < 1000 and render._loads(blob).args[0] is big
    finally:
        render._SHARED.clear()
