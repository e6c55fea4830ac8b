"""Tags: what no sensor shows (`ledl tag FLIGHT liftwire=short`), kept in the flight file
as a JSON object in its root attribute `ledl_tags` (written atomically: a copy gains it
and replaces the file, as the manoeuvre table is written) and indexed by the catalogue.
"""
import json
import os
import re
import shutil
from pathlib import Path

from ..errors import FormatError

TAGS_ATTR = "ledl_tags"
KEY = re.compile(r"^[A-Za-z][A-Za-z0-9_.-]*$")


def parse_tags(items):
    """["liftwire=short", ...] -> {"liftwire": "short"}; FormatError on a bad item."""
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or not KEY.match(key) or not value:
            raise FormatError(f"{item!r}: a tag is KEY=VALUE, the key a name "
                              "(letters, digits, _ . -), e.g. liftwire=short")
        out[key] = value
    return out


def read_tags(attrs):
    """The tags in a flight file's root attributes (a dict of them)."""
    text = attrs.get(TAGS_ATTR)
    if isinstance(text, bytes):
        text = text.decode("utf-8", "replace")
    try:
        tags = json.loads(text) if text else {}
    except ValueError:
        return {}
    return {str(k): str(v) for k, v in tags.items()} if isinstance(tags, dict) else {}


def write_tags(path, tags):
    """Replace the flight file's tags (a copy gains them and replaces the file, so a
    crash leaves the old file whole, as the manoeuvre table is written)."""
    import h5py

    path = Path(path)
    tmp = path.with_name(f".{path.name}.tags.tmp")
    shutil.copyfile(path, tmp)
    try:
        with h5py.File(tmp, "r+") as h5:
            if "time" not in h5:
                raise FormatError(f"{path}: no `time` variable: not a ledl flight file")
            h5.attrs[TAGS_ATTR] = json.dumps(dict(sorted(tags.items())))
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        raise FormatError(f"{path}: cannot write its tags ({exc})") from None
    finally:
        if tmp.exists():
            tmp.unlink()
    return path
