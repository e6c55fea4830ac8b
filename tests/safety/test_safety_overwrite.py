"""Nothing on the PC is written over except as a command's documented result (issue
25): each case here destroyed data before (a dump, a flight file, a calibration, an
estimate replaced by another command's output, a flight by a shorter salvage, the
estimate/ groups dropped by a re-conversion, a file another program was writing)."""
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np
import pytest

from safetyfiles import (CALIBRATION, LOGGER_ID, converted, digest, one_line, run,
                         write_dump)
from ledl.errors import Exit, OverwriteRefused
from ledl.store import guard


@pytest.fixture
def day(tmp_path):
    """A logger folder: dump, calibration, converted flight, an estimate's JSON."""
    dump, flights = converted(tmp_path / str(LOGGER_ID))
    est = flights[0].with_name("flight-001-estimate-lag.json")
    est.write_text('{"model": "lag", "parameters": {"Cn_beta": {"estimate": 0.001}}}\n')
    return dump, flights[0], dump.parent / "calibration.toml", est


def _sums(*paths):
    return [digest(p) for p in paths]


@pytest.mark.parametrize("victim", ["calibration", "flight", "dump", "estimate"])
def test_estimate_json_never_replaces_a_precious_file(day, victim):
    dump, flight, cal, est = day
    target = {"calibration": cal, "flight": flight, "dump": dump, "estimate": est}[victim]
    before = _sums(dump, flight, cal, est)
    if victim == "estimate":  # an estimate's JSON is what --json writes: allowed kind,
        other = flight.with_name("priors.json")  # but never over an input (the priors;
        other.write_text("")  # empty: valid TOML, no kind of its own)
        line = one_line(run("estimate", flight, "--no-save", "--json", other,
                            "--priors", other), {Exit.ERROR})
        assert other.read_text() == ""
    else:
        line = one_line(run("estimate", flight, "--no-save", "--json", target), {Exit.ERROR})
    assert "never" in line
    assert _sums(dump, flight, cal, est) == before


def test_estimate_plot_is_checked_before_the_fit(day):
    dump, flight, cal, est = day
    assert "matplotlib cannot write .xyz" in one_line(
        run("estimate", flight, "--no-save", "--plot", flight.with_suffix(".xyz")))
    assert "never" in one_line(run("estimate", flight, "--no-save", "--plot", flight))
    assert "never" in one_line(run("estimate", flight, "--no-save", "--plot", cal))


@pytest.mark.parametrize("victim", ["flight", "dump", "calibration"])
def test_export_never_writes_over_its_input_or_a_dump(day, victim):
    dump, flight, cal, est = day
    target = {"flight": flight, "dump": dump, "calibration": cal}[victim]
    before = _sums(dump, flight, cal)
    one_line(run("export", flight, "--csv", "-o", target, "--force"), {Exit.ERROR})
    assert _sums(dump, flight, cal) == before


def test_figures_and_text_outputs_refuse_precious_files(day, tmp_path):
    from ledl.analysis.figures import new_figure, save
    from ledl.store.atomic import write_text

    dump, flight, cal, est = day
    fig = new_figure(3, 2)
    for target in (dump, flight, cal, est):
        with pytest.raises(OverwriteRefused):
            write_text(target, "x", force=True)
    for target in (dump, flight):  # told by their content, whatever their name
        disguised = shutil.copy(target, tmp_path / f"{target.stem}.png")
        with pytest.raises(OverwriteRefused):
            save(fig, disguised)
        assert digest(disguised) == digest(target)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(OverwriteRefused, match="FIFO"):
        write_text(fifo, "x", force=True)
    assert guard.kind(dump) == guard.DUMP and guard.kind(est) == guard.ESTIMATE


def test_a_truncated_dump_never_replaces_the_longer_flight(day):
    dump, flight, cal, est = day
    with h5py.File(flight, "r") as h5:
        frames = int(h5.attrs["frames"])
    before = digest(flight)
    blob = dump.read_bytes()
    dump.write_bytes(blob[:len(blob) // 2])
    r = run("convert", dump, "--force")
    line = one_line(r, {Exit.DATA_LOST})
    assert "DATA LOST" in line
    assert f"it holds {frames} frames of data of flight 1" in r.output
    assert digest(flight) == before
    # verify counts what the truncation cost against the flight file beside the dump
    r = run("verify", dump)
    with h5py.File(flight, "r") as h5:
        kept = int(h5.attrs["frames"])
    assert r.exit_code == Exit.DATA_LOST
    assert "beside the dump holds them" in r.output and "at least" in r.output
    lost = int(r.output.split("(at least ")[1].split(" frames")[0])
    assert 0 < lost < kept


def test_a_shorter_download_keeps_the_flight_and_the_memory_image(tmp_path):
    dump, flights = converted(tmp_path / "a", calibrated=False)
    image = dump.with_name(f"logger-{LOGGER_ID}.hex")
    before = _sums(flights[0], image)
    write_dump(dump.with_name("short.dump"), drop_last=3)
    short = dump.with_name("short.dump")
    dump.unlink()
    short.rename(dump)
    r = run("convert", dump, "--force")
    assert r.exit_code == Exit.DATA_LOST, r.output
    assert "kept (it holds more data" in r.output
    assert _sums(flights[0], image) == before


def _add_estimate(flight):
    with h5py.File(flight, "a") as h5:
        g = h5.require_group("estimate").create_group("lag")
        g.attrs["json"] = '{"model": "lag"}'
        g.create_dataset("estimate", data=np.arange(3.0))
        h5.attrs["tag"] = "good day"


def test_reconversion_of_unchanged_data_keeps_estimates_tables_and_tags(day):
    dump, flight, cal, est = day
    _add_estimate(flight)
    with h5py.File(flight, "r") as h5:
        table = list(h5["manoeuvre_type"].asstr()[...]) if "manoeuvre_type" in h5 else None
    # a new calibration entry: the data are unchanged, the file is rewritten
    cal.write_text(CALIBRATION.replace("[-30.0, 0.0146]", "[-31.0, 0.0146]"))
    r = run("convert", dump, "--force")
    assert r.exit_code == 0, r.output
    assert "estimate" in r.output and "kept from the old file" in r.output
    with h5py.File(flight, "r") as h5:
        assert h5["estimate/lag"].attrs["json"] == '{"model": "lag"}'
        assert list(h5["estimate/lag/estimate"][...]) == [0.0, 1.0, 2.0]
        assert h5.attrs["tag"] == "good day"
        assert h5["rudder"].attrs["calibration_coefficients"][0] == -31.0
        if table is not None:
            assert list(h5["manoeuvre_type"].asstr()[...]) == table
            assert h5["manoeuvre_type"].dims[0][0].name == "/manoeuvre"


def test_a_conversion_without_annotate_carries_the_manoeuvre_table_with_its_scale(day):
    from ledl.store.convert import convert

    dump, flight, cal, est = day
    with h5py.File(flight, "r") as h5:
        table = list(h5["manoeuvre_type"].asstr()[...])
    report = convert(dump, force=True)  # the library call: nobody rewrites the table
    assert "manoeuvre_type" in report.flights[0].carried
    with h5py.File(flight, "r") as h5:
        assert list(h5["manoeuvre_type"].asstr()[...]) == table
        assert h5["manoeuvre_type"].dims[0][0].name == "/manoeuvre"


def test_reconversion_of_other_data_says_what_it_did_not_carry(tmp_path):
    dump, flights = converted(tmp_path / "a")
    _add_estimate(flights[0])
    other = write_dump(tmp_path / "b" / f"logger-{LOGGER_ID}.dump", ((1, 460),), seed=5)
    blob = other.read_bytes()
    dump.write_bytes(blob)  # more frames, and (other seed) other data in the first ones
    r = run("convert", dump, "--force")
    assert r.exit_code == 0, r.output
    assert "estimate of the old flight-001.h5 not carried over: its data changed" in r.output


HOLDER = "import h5py, sys; f = h5py.File(sys.argv[1], 'a'); print('open', flush=True); " \
         "sys.stdin.read()"


def test_a_flight_held_open_for_writing_is_busy(day):
    dump, flight, cal, est = day
    before = digest(flight)
    # another program writing it (HDF5 takes an exclusive flock)
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(flight)],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "open"
        line = one_line(run("convert", dump, "--force"), {Exit.BUSY})
        assert "open for writing in another program" in line
        one_line(run("export", flight, "--csv", "-o", flight.with_suffix(".csv")),
                 {Exit.BUSY})
    finally:
        holder.communicate("", timeout=30)
    assert digest(flight) == before


def test_a_dump_in_out_is_replaced_only_by_one_holding_all_its_records(tmp_path):
    out = tmp_path / "out"
    dump, _ = converted(out / str(LOGGER_ID), calibrated=False)
    before = digest(dump)
    short = write_dump(tmp_path / f"logger-{LOGGER_ID}.dump", drop_last=2)
    line = one_line(run("convert", short, "--out", out, "--force"), {Exit.ERROR})
    assert "never replaced by less" in line
    assert digest(dump) == before
    longer = write_dump(tmp_path / "longer" / f"logger-{LOGGER_ID}.dump", ((1, 400), (2, 100)))
    assert run("convert", longer, "--out", out, "--force").exit_code == 0
    assert digest(dump) == digest(longer)


def test_new_outputs_are_readable_by_others(day):
    dump, flight, cal, est = day
    assert run("export", flight, "--csv").exit_code == 0
    for path in (flight.with_suffix(".csv"), dump.with_suffix(".hex")):
        assert path.stat().st_mode & 0o044, path  # not mkstemp's 0600


def test_estimate_waits_for_a_convert_in_the_folder_before_adding_its_group(day):
    import threading
    import time

    from ledl.cli.estimate import _holding
    from ledl.store.lock import FolderLock

    dump, flight, cal, est = day
    convert_running = FolderLock(flight.parent).__enter__()
    done = threading.Event()
    threading.Timer(0.3, lambda: (convert_running.__exit__(None, None, None),
                                  done.set())).start()
    t0 = time.monotonic()
    with _holding(flight):
        assert done.is_set()  # entered only once the other writer let go
    assert time.monotonic() - t0 >= 0.25
