"""Jobs that join a logger and the PC's store: downloading (download.py), erasing only
what is verified on disk (erase.py) and putting the firmware on a board (flash.py)."""
