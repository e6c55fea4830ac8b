"""Intel HEX of the downloaded memory image (REFERENCE.md §7), via bincopy.

Addresses are logger memory addresses; above 64 KiB bincopy emits type-04 (extended
linear address) records. The image may be sparse: only what was downloaded is there.
"""
from . import guard
from .atomic import write_text
from ..errors import FormatError


def memory_binfile(image):
    """A bincopy BinFile of `image` (address -> bytes, non-overlapping)."""
    import bincopy  # imported here: only the HEX output needs it

    binfile = bincopy.BinFile()
    for address in sorted(image):
        try:
            binfile.add_binary(bytes(image[address]), address)
        except bincopy.AddDataError as exc:
            raise FormatError(f"overlapping memory at 0x{address:05X}: {exc}") from None
    return binfile


def memory_hex(image, bytes_per_record=16):
    """Intel HEX text of `image` (address -> bytes, non-overlapping)."""
    return memory_binfile(image).as_ihex(number_of_data_bytes=bytes_per_record,
                                         address_length_bits=32)


def write_hex(path, image, force=False):
    """Write the image as Intel HEX to `path` atomically."""
    return write_text(path, memory_hex(image), force, replaces=(guard.IMAGE,),
                      encoding="ascii")
