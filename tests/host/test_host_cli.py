"""The ledl command through click's CliRunner: help, outputs, one-line errors."""
import pytest
from click.testing import CliRunner

import pagebuilder as pb
from ledl.cli import cli

COMMANDS = ["download", "convert", "info", "start", "stop", "mark", "sim"]


def run(*args):
    return CliRunner().invoke(cli, list(args), catch_exceptions=False)


def one_line_error(result, code=None):
    assert result.exit_code != 0
    if code is not None:
        assert result.exit_code == code
    lines = [ln for ln in result.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("Error:"), result.output
    assert "Traceback" not in result.output
    return lines[0]


def test_every_command_has_help_with_an_example():
    assert set(COMMANDS) <= set(cli.list_commands(None))
    for name in COMMANDS:
        cmd = cli.get_command(None, name)
        assert cmd.help and "Example: ledl" in cmd.help, name
        if name != "sim":  # sim hands --help to the simulator
            result = run(name, "--help")
            assert result.exit_code == 0 and "Example" in result.output


def test_convert_and_info(dump_file, tmp_path):
    out = tmp_path / "out"
    result = run("convert", str(dump_file), "--out", str(out))
    assert result.exit_code == 0, result.output
    assert "flight 2: 135 frames, 1 gaps" in result.output
    assert (out / str(pb.LOGGER_ID) / "flight-001.h5").exists()
    info = run("info", str(dump_file))
    assert info.exit_code == 0 and "logger 305419896" in info.output
    rows = [ln.split() for ln in info.output.splitlines()[2:]]
    assert rows[0][0] == "1" and rows[1][:2] == ["2", "cut"]


def test_existing_outputs_need_force(dump_file, tmp_path):
    assert run("convert", str(dump_file)).exit_code == 0
    line = one_line_error(run("convert", str(dump_file)))
    assert "exists" in line and "--force" in line
    assert run("convert", str(dump_file), "--force").exit_code == 0


def test_not_a_dump(tmp_path):
    bad = tmp_path / "notes.txt"
    bad.write_text("hello")
    assert "not a ledl dump" in one_line_error(run("convert", str(bad)))
    assert "not a ledl dump" in one_line_error(run("info", str(bad)))


def test_missing_file(tmp_path):
    line = one_line_error(run("convert", str(tmp_path / "nothing.dump")))
    assert "cannot read" in line


def test_bad_port_is_a_link_error(tmp_path):
    port = str(tmp_path / "ttyNONE")
    one_line_error(run("start", "--port", port), code=3)
    one_line_error(run("info", "/dev/ttyNONE-ledl-test"), code=3)
    one_line_error(run("download", "--port", port, "--out", str(tmp_path)), code=3)


def test_info_of_a_missing_file_or_a_folder_is_no_port(tmp_path):
    # was: both taken for serial ports (a link error after the port timeout)
    assert "no such file" in one_line_error(run("info", str(tmp_path / "nothing.dump")))
    assert "is a folder" in one_line_error(run("info", str(tmp_path)))


def test_usage_error_exit_code():
    assert run("convert").exit_code == 2
    assert run("download").exit_code == 2  # --port missing


def test_device_commands_and_download(fake_logger, tmp_path):
    assert "recording flight 7" in run("start", "--port", fake_logger.port, "--no-clock").output
    assert "stopped flight 7 after 1234" in run("stop", "--port", fake_logger.port).output
    line = one_line_error(run("mark", "--port", fake_logger.port), code=4)
    assert "NOT_RECORDING" in line
    result = run("download", "--port", fake_logger.port, "--baud", "115200",
                 "--out", str(tmp_path))
    assert result.exit_code == 0, result.output
    assert "8 pages fetched" in result.output
    folder = tmp_path / str(pb.LOGGER_ID)
    assert (folder / "flight-002.h5").exists() and (folder / f"logger-{pb.LOGGER_ID}.hex").exists()
    again = run("download", "--port", fake_logger.port, "--baud", "115200", "--out", str(tmp_path))
    assert again.exit_code == 0 and "up to date" in again.output  # nothing new: untouched
    listing = run("info", fake_logger.port, "--baud", "115200")
    assert listing.exit_code == 0 and "2 flight(s)" in listing.output


@pytest.mark.parametrize("args", [["sim", "--help"]])
def test_sim_delegates(args):
    result = CliRunner().invoke(cli, args)
    # The simulator's own parser answers (exit 0) or, without it, a one-line error.
    assert result.exit_code in (0, 1) and "Traceback" not in result.output


def test_a_logger_of_another_geometry_is_refused_with_what_differs(fake_logger):
    fake_logger.page_size = 4096
    result = run("info", fake_logger.port)
    message = one_line_error(result, code=4)
    assert "page size 4096" in message and "2048" in message
    assert "refused with" not in message  # not a logger ERROR reply: what differs, said plainly


def test_every_command_summary_in_ledl_help_reads_whole():
    # click cuts a summary past the terminal's width with "..."; the first sentence of
    # each command's help must be short enough to read whole (as sqlite-utils keeps them)
    result = run("--help")
    commands = result.output.split("Commands:")[1]
    cut = [line.split()[0] for line in commands.splitlines() if line.rstrip().endswith("...")]
    assert result.exit_code == 0 and not cut, cut
