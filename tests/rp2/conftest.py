"""tests/rp2/board/ holds MicroPython scripts: test_rp2_board.py runs them on the unix port."""
collect_ignore_glob = ["board/*"]
