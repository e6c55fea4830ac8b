"""The debrief pack: figures carry the axes, labels and units expected (checked on the
Figure objects), the same flight gives the same PNG bytes, the HTML refers only to files
that exist, and `ledl report` takes a flight file, a dump or a logger folder."""
import html.parser
import re
from types import SimpleNamespace

import numpy as np
import pytest
from click.testing import CliRunner
from matplotlib.collections import LineCollection, PolyCollection

import dayflights as flightgen
from ledl.analysis import figures
from ledl.analysis.debrief import plots
from ledl.analysis.frequency import spectra
from ledl.analysis.flightdata import load_flight
from ledl.analysis.debrief import pool, render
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
    # one time axis: the same limits everywhere, ticks labelled on the bottom panel only,
    # grid lines at those ticks on every panel
    ticks = list(fig.axes[-1].get_xticks())
    assert len(ticks) >= 5 and all(len(ax.get_xticks()) == 0 for ax in fig.axes[:-1])
    for ax in fig.axes:
        assert ax.get_xlim() == fig.axes[-1].get_xlim()
        grid = next(c for c in ax.collections if c.get_zorder() == figures.GRID_LOOK["zorder"])
        assert [seg[0][0] for seg in grid.get_segments()] == ticks
    legend = [t.get_text() for t in fig.axes[1].get_legend().get_texts()]
    assert legend == ["yaw rate r (gyro1)", "roll rate p (gyro2)"]
    top = fig.axes[0]
    spans = [(tuple(np.round(c.get_facecolor()[k][:3], 3)), p) for c in top.collections
             if isinstance(c, PolyCollection) for k, p in enumerate(c.get_paths())]
    assert len(spans) == len(found) + 1  # every manoeuvre shaded, plus the gap
    assert len({colour for colour, _ in spans}) >= 2
    gap = next(p for colour, p in spans if colour == (0.69, 0.69, 0.69))
    assert gap.vertices[:, 0].min() == pytest.approx(fl.gaps[0][0])
    dashed = [c for c in top.collections if isinstance(c, LineCollection)
              and c.get_linestyle()[0][1] is not None]
    assert len(dashed) == 1 and len(dashed[0].get_segments()) == len(fl.marks)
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


def test_the_estimates_saved_with_a_flight_get_their_section(tmp_path):
    from ledl.analysis.debrief.flight import context
    from ledl.analysis.debrief.sections import estimate
    from ledl.analysis.estimate.results import write_hdf5

    samples, truth = flightgen.model_counts("day", seed=0)
    path = flightgen.write(tmp_path / "flight-001.h5", samples[:1200])
    ctx = context(path, tmp_path / "r", "flight-001")
    assert estimate.section(ctx) is None               # nothing saved: nothing shown
    cn = dict(prior=0.001, estimate=0.0012, cr_bound=0.0001, fixed=False, identified=True)
    write_hdf5(path, {"lag": {"parameters": {"Cn_beta": cn}, "converged": True, "notes": [],
                              "residuals": {"r": {"rms": 0.1, "units": "degree/s"}},
                              "high_correlations": []}})
    plot = tmp_path / "flight-001-estimate-lag.png"      # the fit plot, beside the flight
    figures.save(_line_figure(SimpleNamespace(y=[0.0, 1.0])), plot)
    sec = estimate.section(ctx)
    text = "".join(sec.parts)
    assert "Stability derivatives" in text and "Cn_beta" in text and "0.0012" in text
    assert sec.files == [ctx.img_dir / "flight-001-estimate-lag.png"]
    assert sec.files[0].read_bytes() == plot.read_bytes()
    assert 'src="flight-001/flight-001-estimate-lag.png"' in text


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
    dotted = [c for c in fig.axes[0].collections if c.get_linestyle()[0][1]]   # dashed
    assert [seg[0, 0] for seg in dotted[0].get_segments()] == \
        [f for _, f, _ in spectra.TABLE4_MODES]
    numbers = [t for t in fig.axes[0].texts if t.get_text().isdigit()]
    assert [int(t.get_text()) for t in numbers] == [n for n, _, _ in spectra.TABLE4_MODES]
    # close modes' numbers (10 and 11, 12 and 13) do not sit on each other
    assert len({(t.xy[0] // 0.1, t.xyann[1]) for t in numbers}) == len(numbers)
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


def test_numpy_welch_and_peaks_are_scipys():
    """spectra.py does without scipy.signal (its import is a third of the pack's time):
    the same spectra and the same peaks, plateaus included."""
    from scipy.signal import find_peaks, welch

    rng = np.random.default_rng(7)
    for n, nper in ((6200, 512), (333, 100), (64, 17)):
        x = np.cumsum(rng.normal(size=n)) + 3 * np.sin(0.3 * np.arange(n))
        f1, p1 = welch(x, fs=20.0, nperseg=nper, detrend="linear")
        f2, p2 = spectra.welch(x, 20.0, nper)
        assert np.array_equal(f1, f2) and np.allclose(p1, p2, rtol=1e-10, atol=0)
    for _ in range(20):
        y = np.round(rng.normal(size=200), 1)           # ties: flat tops and bases
        idx, props = find_peaks(y, prominence=0.3)
        mine, prominences = spectra._prominent_peaks(y, 0.3)
        assert np.array_equal(idx, mine) and np.allclose(props["prominences"], prominences)


def test_saved_png_has_savefigs_pixels(flights, tmp_path):
    import io

    from PIL import Image

    fl, found, *_ = flights
    fig = plots.manoeuvre_figure(fl, found[0], 1)
    mine = np.asarray(Image.open(figures.save(fig, tmp_path / "a.png")))
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    assert mine.shape[1:] == (1000, 4) and np.array_equal(mine, np.asarray(Image.open(buf)))
    assert figures.save(fig, tmp_path / "a.svg").read_text().startswith("<?xml")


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
    ctxs = [FlightContext(tmp_path / f"{n}.h5", SimpleNamespace(y=np.arange(10.0) * k), [],
                          tmp_path, n, n) for k, n in enumerate(("a", "bad", "c"))]
    done = render.render([(c, (_with_figure, _nothing, _fails_on_bad)) for c in ctxs], workers)
    assert [d.error is None for d in done] == [True, False, True]
    assert str(done[1].error) == "bad: cannot be shown"
    assert [p for s in done[2].sections for p in s.parts] == ["<p>c</p>", "<p>more</p>"]
    assert done[2].images == [tmp_path / "c" / "line.png"]
    assert done[2].images[0].read_bytes()[:4] == b"\x89PNG"


def _with_a_page(ctx):
    fig = ctx.figure("own.png", _line_figure, ctx.fl)
    name = ctx.page_name("own")
    return Section([f'<a href="{name}">more</a>'], [fig],
                   pages={name: ("Own page", f'<a href="{ctx.name}.html">back</a>'
                                             + fig.img("own figure"))})


def test_a_section_may_add_a_page_of_its_own(tmp_path):
    from ledl.analysis.debrief.flight import write

    ctx = FlightContext(tmp_path / "f.h5", SimpleNamespace(y=np.arange(4.0)), [], tmp_path,
                        "flight-001", "Flight")
    done, = render.render([(ctx, (_with_a_page,))], 2)
    page = write(ctx, done)
    assert page.pages == [tmp_path / "flight-001-own.html"]
    assert "Own page" in page.pages[0].read_text()
    _assert_links_resolve(tmp_path)


def test_a_pages_shared_objects_cross_to_workers_by_reference(tmp_path):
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


def _crashes(ctx):
    raise ValueError("a bug in a section")


def _dies(ctx):
    import os

    os._exit(3)


def test_a_worker_that_crashes_or_dies_is_an_error_not_a_hang(tmp_path):
    ctx = FlightContext(tmp_path / "f.h5", SimpleNamespace(y=np.arange(3.0)), [], tmp_path,
                        "f", "f")
    with pytest.raises(pool.WorkerFailed, match="ValueError: a bug in a section"):
        render.render([(ctx, (_with_figure, _crashes))], 2)
    with pytest.raises(pool.WorkerFailed, match="died"):
        render.render([(ctx, (_dies, _nothing))], 2)


def test_a_free_worker_keeps_to_its_batch():
    me, other = SimpleNamespace(batches={"a"}), SimpleNamespace(batches={"b"})
    queue = [pool.Task(None, 0, "b"), pool.Task(None, 1, "c"), pool.Task(None, 2),
             pool.Task(None, 3, "a")]
    for expected in (3, 2, 1, 0):  # its own batch, none, one nobody started, another's
        assert queue.pop(pool._pick(queue, me, [me, other])).arg == expected
