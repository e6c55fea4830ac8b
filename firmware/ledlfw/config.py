# The configuration area (page 0, two slots; docs/FORMAT.md) and the default channel table.
import json
import struct
import binascii
from micropython import const

CONFIG_SLOT_SIZE = const(1024)
SLOT_HEADER = const(16)
MAX_JSON = const(1008)
MAX_NOTES = const(200)
CONFIG_MAGIC = b"LECF"
N_INPUTS = const(16)
AXES = ("x", "y", "z")
# Data-page encodings (docs/FORMAT.md) for the "encoding" key: "arice" (encoding 3,
# adaptive, the default: ~3.5 times the flight in the same memory, and downloads that
# much shorter), "rice" (encoding 2, kept for loggers configured with it), "plain".
ENCODINGS = ("plain", "rice", "arice")

# name, ADC input, axis, description (docs/ARCHITECTURE.md, "The default channel table")
DEFAULT_CHANNELS = (
    ("rwing", 0, None, "Right wing spar bending at lift wire"),
    ("lwing", 1, None, "Left wing spar bending at lift wire"),
    ("tail_up", 2, None, "Tail-boom bending, up-down"),
    ("tail_side", 3, None, "Tail-boom bending, sideways"),
    ("gyro1", 4, "z", "Rate gyro 1 (rotatable mount)"),
    ("gyro2", 5, "x", "Rate gyro 2 (rotatable mount)"),
    ("accel1", 6, "y", "Accelerometer 1 (rotatable mount)"),
    ("accel2", 7, "z", "Accelerometer 2 (rotatable mount)"),
    ("elevator", 8, None, "Elevator position"),
    ("rudder", 9, None, "Rudder position"),
    ("aileron", 10, None, "Aileron position"),
    ("alpha", 11, None, "Angle-of-attack vane"),
    ("beta", 12, None, "Sideslip vane"),
    ("airspeed", 13, None, "Airspeed"),
    ("vref", 14, None, "ADC reference check (2.5 V)"),
    ("spare", 15, None, "Spare"),
)


def defaults(logger_id):
    return {
        "logger_id": logger_id,
        "channels": [{"name": n, "input": i, "axis": a, "desc": d}
                     for n, i, a, d in DEFAULT_CHANNELS],
        "ring": True,
        "notes": "",
        "commit_frames": 10,
        "encoding": "arice",
        "next_seq": 0,
        "next_flight": 1,
    }


class ConfigError(Exception):
    pass


def _check_channel(ch):
    if not isinstance(ch, dict):
        raise ConfigError("channel entries are objects")
    name = ch.get("name")
    if not isinstance(name, str) or not 0 < len(name) <= 16:
        raise ConfigError("channel name: 1-16 characters")
    inp = ch.get("input")
    if not isinstance(inp, int) or not 0 <= inp < N_INPUTS:
        raise ConfigError("channel input: 0-15")
    if ch.get("axis") not in (None,) + AXES:
        raise ConfigError("channel axis: x, y, z or null")
    if not isinstance(ch.get("desc", ""), str) or len(ch.get("desc", "")) > 48:
        raise ConfigError("channel desc: at most 48 characters")


def merge(cfg, changes):
    """A new configuration: `cfg` with `changes` applied and checked. Raises ConfigError."""
    if not isinstance(changes, dict):
        raise ConfigError("configuration changes must be a JSON object")
    new = dict(cfg)
    for key, value in changes.items():
        if key == "channels":
            new["channels"] = _merge_channels(cfg["channels"], value)
        elif key == "logger_id":
            if not isinstance(value, int) or not 0 <= value <= 0xFFFFFFFF:
                raise ConfigError("logger_id: 0..4294967295")
            new[key] = value
        elif key == "ring":
            if not isinstance(value, bool):
                raise ConfigError("ring: true or false")
            new[key] = value
        elif key == "notes":
            if not isinstance(value, str) or len(value) > MAX_NOTES:
                raise ConfigError("notes: text of at most 200 characters")
            new[key] = value
        elif key == "encoding":
            if value not in ENCODINGS:
                raise ConfigError("encoding: arice, rice or plain")
            new[key] = value
        elif key == "commit_frames":
            if not isinstance(value, int) or not 1 <= value <= 60:
                raise ConfigError("commit_frames: 1..60")
            new[key] = value
        else:
            raise ConfigError("unknown configuration key: " + str(key))
    if len(encode(new)) > MAX_JSON:
        raise ConfigError("configuration too long")
    return new


def _merge_channels(old, value):
    if not isinstance(value, list) or not 0 < len(value) <= N_INPUTS:
        raise ConfigError("channels: a list of 1-16 entries")
    out = []
    for i, ch in enumerate(value):
        base = dict(old[i]) if i < len(old) else {}
        if ch is not None:
            if not isinstance(ch, dict):
                raise ConfigError("channel entries are objects or null")
            base.update(ch)
        _check_channel(base)
        out.append(base)
    names = [c["name"] for c in out]
    for n in names:
        if names.count(n) > 1:
            raise ConfigError("channel names must be unique")
    return out


_DEFAULT_DESC = {n: d for n, _i, _a, d in DEFAULT_CHANNELS}


def encode(cfg):
    """The stored form: descriptions of the standard instruments are left out (the
    firmware knows them by name), so that 16 channels and notes fit in one slot."""
    stored = dict(cfg)
    stored["channels"] = [_stored_channel(c) for c in cfg["channels"]]
    return json.dumps(stored, separators=(",", ":")).encode()


def _stored_channel(ch):
    out = [ch["name"], ch["input"], ch.get("axis")]
    desc = ch.get("desc", "")
    if desc != _DEFAULT_DESC.get(ch["name"], ""):
        out.append(desc)
    return out


def _loaded_channel(entry):
    name, inp, axis = entry[0], entry[1], entry[2]
    desc = entry[3] if len(entry) > 3 else _DEFAULT_DESC.get(name, "")
    return {"name": name, "input": inp, "axis": axis, "desc": desc}


def _read_slot(memory, at):
    head = bytearray(SLOT_HEADER)
    memory.read(at, head)
    magic, version, _r, length, generation, crc = struct.unpack("<4sBBHII", head)
    if magic != CONFIG_MAGIC or version != 1 or length > MAX_JSON:
        return None
    body = bytearray(length)
    memory.read(at + SLOT_HEADER, body)
    if binascii.crc32(body, binascii.crc32(head[0:12])) != crc:
        return None
    try:
        return generation, json.loads(body)
    except ValueError:
        return None


class ConfigStore:
    """Keeps the configuration in page 0: read the newest valid slot, write the other."""

    def __init__(self, memory, default_logger_id):
        self.memory = memory
        slots = [s for s in (_read_slot(memory, 0), _read_slot(memory, CONFIG_SLOT_SIZE)) if s]
        if slots:
            slots.sort(key=lambda s: s[0])
            self.generation, stored = slots[-1]
            self.config = defaults(stored.get("logger_id", default_logger_id))
            if "channels" in stored:
                stored["channels"] = [_loaded_channel(e) for e in stored["channels"]]
            self.config.update(stored)
        else:
            self.generation = 0
            self.config = defaults(default_logger_id)
        self.present = bool(slots)

    def save(self, cfg):
        body = encode(cfg)
        if len(body) > MAX_JSON:
            raise ConfigError("configuration too long")
        gen = self.generation + 1
        at = CONFIG_SLOT_SIZE if gen & 1 else 0  # always the slot not holding the current one
        head = bytearray(SLOT_HEADER)
        struct.pack_into("<4sBBHI", head, 0, CONFIG_MAGIC, 1, 0, len(body), gen)
        struct.pack_into("<I", head, 12, binascii.crc32(body, binascii.crc32(head[0:12])))
        self.memory.write(at + SLOT_HEADER, body)
        self.memory.write(at, head)
        self.generation = gen
        self.config = cfg
        self.present = True
