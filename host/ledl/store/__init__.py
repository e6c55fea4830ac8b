"""What the PC keeps: the append-only dump (dump.py), checking pages (pages.py), the
compressed encodings (codec.py), pages to flights (decode.py), the outputs (hdf5.py,
ihex.py, atomic.py), putting them under OUT/<logger-id>/ (convert.py) and tables of
what a dump holds (info.py). No serial port in here."""
