"""HDF5 per flight (read back by xarray/h5netcdf) and the Intel HEX image (objcopy)."""
import shutil
import subprocess

import h5py
import numpy as np
import pytest
import xarray as xr

import pagebuilder as pb
from ledl.store.convert import convert
from ledl.store.verify import load
from ledl.errors import OutputExistsError
from ledl.store.hdf5 import write_flight
from ledl.store.ihex import memory_hex, write_hex


def _flight(dump_file, number):
    _dump, flights, _ = load(dump_file)
    return next(fl for fl in flights if fl.number == number)


def test_xarray_sees_time_and_channels_in_order(dump_file, tmp_path):
    path = write_flight(tmp_path / "flight-002.h5", _flight(dump_file, 2), pb.LOGGER_ID)
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert set(ds.coords) == {"time", "gap", "mark"}
        channels = [n for n in ds.data_vars if ds[n].dims == ("time",)]
        assert channels == [f"c{i}" for i in range(16)]
        assert ds.sizes["time"] == 135
        assert np.issubdtype(ds["time"].dtype, np.datetime64)  # CF units decoded
        c0 = ds["c0"].values
        assert np.isnan(c0[70:75]).all()  # _FillValue -> NaN: the gap
        assert c0[0] == 0 and c0[76] == 76 * 16
        assert ds["c3"].attrs["units"] == "count"
        assert ds["c3"].attrs["long_name"] == "channel 3"
        assert ds.attrs["Conventions"] == "CF-1.8" and ds.attrs["flight"] == 2
        assert ds["gap_start_frame"].values.tolist() == [70]
        assert ds["gap_frames"].values.tolist() == [5]
        assert ds.sizes["mark"] == 0


def test_hdf5_raw_layout(dump_file, tmp_path):
    path = write_flight(tmp_path / "f.h5", _flight(dump_file, 1), pb.LOGGER_ID)
    with h5py.File(path) as h5:
        t = h5["time"]
        assert t.attrs["units"].startswith("seconds since 2025-12-13T04:26:40.25")
        assert t.attrs["axis"] == "T" and t.fletcher32
        c0 = h5["c0"]
        assert c0.dtype == np.int16 and c0.fletcher32 and c0.fillvalue == -32768
        assert c0.dims[0][0] == t
        assert c0.attrs["adc_input"] == 0 and c0.attrs["sensor_axis"] == "none"
        assert c0.attrs["filter_delay_s"] == pytest.approx(0.0296)
        assert c0.attrs["TimeLag"] == pytest.approx(29.6)
        assert h5["mark_frame"][:].tolist() == [12, 100]
        assert h5["mark_time"][:].tolist() == [0.6, 5.0]
        assert h5.attrs["logger_id"] == pb.LOGGER_ID and h5.attrs["ended_cleanly"] == 1


def test_unknown_start_time_gives_plain_seconds(tmp_path):
    from ledl.store.decode import decode_pages
    from ledl.store.pages import check_page

    pages = pb.flight_pages(9, 1, 20, start_time=None)
    (fl,), _ = decode_pages([check_page(r) for _, r in pages])
    path = write_flight(tmp_path / "f.h5", fl, 1)
    with xr.open_dataset(path, engine="h5netcdf", decode_timedelta=False) as ds:
        assert ds["time"].attrs["units"] == "s"
        assert ds["time"].values[1] == pytest.approx(0.05)


def test_never_overwrites_without_force(dump_file, tmp_path):
    fl = _flight(dump_file, 1)
    out = tmp_path / "out"
    path = write_flight(out / "f.h5", fl, 1)
    before = path.read_bytes()
    with pytest.raises(OutputExistsError):
        write_flight(path, fl, 2)
    assert path.read_bytes() == before
    write_flight(path, fl, 2, force=True)
    assert list(out.iterdir()) == [path]  # no temp files left


def test_without_a_calibration_channels_stay_counts_and_say_so(dump_file, tmp_path):
    path = write_flight(tmp_path / "o" / "f.h5", _flight(dump_file, 1), 1)
    with h5py.File(path) as f:
        assert f["c0"].dtype == np.int16 and f["c0"].attrs["units"] == "count"
        assert "none" in f["c0"].attrs["calibration"] and "c0_counts" not in f
        assert "none" in f.attrs["calibration_file"]


@pytest.mark.skipif(not shutil.which("objcopy"), reason="objcopy not installed")
def test_intel_hex_read_back_by_objcopy(tmp_path):
    rng = np.random.default_rng(1)
    image = {0: rng.bytes(2048), 2048 * 40: rng.bytes(2048), 2048 * 255: rng.bytes(2048)}
    hex_path = write_hex(tmp_path / "m.hex", image)
    text = hex_path.read_text()
    assert ":02000004" in text  # type-04 extended linear address records
    out = tmp_path / "m.bin"
    subprocess.run(["objcopy", "-I", "ihex", "-O", "binary", "--gap-fill", "0",
                    str(hex_path), str(out)], check=True)
    blob = out.read_bytes()  # objcopy starts at the lowest address: 0 here
    assert len(blob) == 2048 * 256
    for address, data in image.items():
        assert blob[address:address + len(data)] == data
    assert blob[4096:8192] == bytes(4096)


def test_intel_hex_records_checksum():
    text = memory_hex({0x10000: b"\x01\x02"})
    lines = text.split()
    for line in lines:
        raw = bytes.fromhex(line[1:])
        assert sum(raw) % 256 == 0
    assert lines[0] == ":020000040001F9" and lines[-1] == ":00000001FF"


def test_convert_writes_everything(dump_file, tmp_path):
    out = tmp_path / "out"
    report = convert(dump_file, out)
    folder = out / str(pb.LOGGER_ID)
    names = sorted(p.name for p in folder.iterdir() if p.name != ".ledl.lock")
    assert names == ["flight-001.h5", "flight-002.h5", f"logger-{pb.LOGGER_ID}.dump",
                     f"logger-{pb.LOGGER_ID}.hex"]
    assert [(r.number, r.frames, r.gaps, r.marks) for r in report.flights] == [
        (1, 150, 0, 2), (2, 135, 1, 0)]
    with pytest.raises(OutputExistsError):
        convert(dump_file, out)
    kept = convert(dump_file, out, existing="keep")
    assert not any(r.written for r in kept.flights)
    assert all(r.written for r in convert(dump_file, out, force=True).flights)


def test_update_rewrites_only_what_ledl_made_from_less_of_the_dump(tmp_path, dump_file):
    from ledl.store.convert import UPDATE, convert as run

    out = tmp_path / "upd"
    first = run(dump_file, out)
    assert all(r.action == "written" for r in first.flights)
    again = run(dump_file, out, existing=UPDATE)
    assert all(r.action == "up to date" for r in again.flights)
    assert again.hex_action == "up to date"
    # somebody else's file where ledl would write: never overwritten without --force
    target = again.flights[0].path
    target.write_bytes(b"my own notes")
    third = run(dump_file, out, existing=UPDATE)
    assert third.flights[0].action == "kept" and target.read_bytes() == b"my own notes"
    assert any("not made by ledl" in p for p in third.problems)
