# A stand-in for firmware/main_unix.py (MicroPython), with the same command line.
# It reads --flight seconds of ADC ticks, records how many ticks and their first bytes
# into the memory file, prints "ready", then echoes the UART (PING-like peer).
# Extra options: --die-after-ready (exit 3 right after "ready"), --fail (exit 2 at once).
import sys
import select
import termios

args = sys.argv[1:]
opts = {"--flight": []}
i = 0
while i < len(args):
    key = args[i]
    if key in ("--die-after-ready", "--fail"):
        opts[key] = True
        i += 1
        continue
    if key == "--flight":
        opts[key].append(float(args[i + 1]))
    else:
        opts[key] = args[i + 1]
    i += 2
if "--fail" in opts:
    sys.stderr.write("fake firmware: asked to fail\n")
    sys.exit(2)

try:
    mem = open(opts["--memory"], "r+b")
except OSError:
    mem = open(opts["--memory"], "w+b")
    mem.write(bytes(4096))
mem.seek(0)
boots = mem.read(1)[0] + 1
mem.seek(0)
mem.write(bytes([boots]))
adc = open(opts["--adc"], "rb")
n_ticks = 0
for seconds in opts["--flight"]:
    for _ in range(int(seconds * 200)):
        tick = adc.read(32)
        if n_ticks == 0:
            mem.seek(16)
            mem.write(tick)
        n_ticks += 1
mem.seek(8)
mem.write(n_ticks.to_bytes(4, "little"))
mem.close()

uart = open(opts["--uart"], "r+b")
termios.setraw(uart.fileno())
print("ready")
if "--die-after-ready" in opts:
    sys.exit(3)
poller = select.poll()
poller.register(uart, select.POLLIN)
while True:
    for obj, ev in poller.poll(1000):
        b = uart.read(1)
        uart.write(b)
