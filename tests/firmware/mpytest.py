# A minimal test runner for MicroPython: runs every test_* function of a module,
# prints one line per test and exits 1 if any failed. Used by tests/test_firmware.py.
import sys


def run(module_globals):
    names = sorted(k for k in module_globals if k.startswith("test_"))
    failed = 0
    for name in names:
        try:
            module_globals[name]()
            print("PASS", name)
        except Exception as e:
            failed += 1
            print("FAIL", name)
            sys.print_exception(e)
    print("%d passed, %d failed" % (len(names) - failed, failed))
    sys.exit(1 if failed else 0)


def raises(exc, fn, *args):
    try:
        fn(*args)
    except exc as e:
        return e
    raise AssertionError("did not raise " + exc.__name__)
