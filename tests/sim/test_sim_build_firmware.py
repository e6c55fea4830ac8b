"""Every firmware file compiles with mpy-cross for the board (armv6m)."""

import pytest

from ledlsim import build_firmware as bf


def test_every_firmware_file_compiles_for_armv6m(tmp_path):
    files = bf.sources()
    if not any(f.parts[0] == "ledlfw" for f in files):
        pytest.skip("firmware/ledlfw has no .py files yet")
    assert bf.main(["--out", str(tmp_path), "--arch", "armv6m"]) == 0
    for rel in files:
        if rel.name in bf.UNIX_ONLY:  # compiled as a check, not shipped to the board
            assert not (tmp_path / rel).with_suffix(".mpy").exists()
        elif rel.name in bf.KEEP_SOURCE:
            assert (tmp_path / rel).read_bytes() == (bf.FIRMWARE / rel).read_bytes()
        else:
            mpy = (tmp_path / rel).with_suffix(".mpy")
            assert mpy.read_bytes()[:1] == b"M"  # the .mpy magic
    assert not list(tmp_path.rglob("*.py")) or all(
        p.name in bf.KEEP_SOURCE for p in tmp_path.rglob("*.py"))


def test_a_file_that_does_not_compile_fails_the_build(tmp_path):
    root = tmp_path / "firmware"
    (root / "ledlfw").mkdir(parents=True)
    (root / "main.py").write_text("import ledlfw.ok\n")
    (root / "ledlfw" / "ok.py").write_text("X = 1\n")
    (root / "ledlfw" / "bad.py").write_text("def broken(:\n")
    with pytest.raises(bf.BuildError, match="bad.py"):
        bf.build(tmp_path / "out", root=root)


def test_viper_needs_the_native_arch(tmp_path):
    root = tmp_path / "firmware"
    (root / "ledlfw").mkdir(parents=True)
    (root / "ledlfw" / "v.py").write_text(
        "import micropython\n@micropython.viper\ndef f(x: int) -> int:\n    return x + 1\n")
    written = bf.build(tmp_path / "out", root=root, arch="armv7m")
    assert [p.name for p in written] == ["v.mpy"]
