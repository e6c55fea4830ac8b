"""Engineering units (docs/CALIBRATION.md): counts -> values with a channel's calibration.

    file.py      the calibration file (TOML): parse and check strictly, write, crew units
    convert.py   counts -> engineering units; the entry in force on a flight's date; the
                 look-up store/convert.py is handed (the store never imports this room)
    sheet.py     the ground crew's calibration sheet
    fit.py       a channel's fit from a calibration recording, and its refusals
    run.py       `ledl calibrate`'s job: recording + sheet -> entries in the file

May import: the shared analysis helpers, store.atomic (writing the file), errors, formats.
"""
