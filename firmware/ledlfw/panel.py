# The logger's front panel as the logger and the boards share it: the LED states the
# logger asks for (the board shows each as a pattern) and the button bits a board's
# `buttons()` reports.
from micropython import const

LED_IDLE = const(0)
LED_RECORDING = const(1)
LED_NEARLY_FULL = const(2)
LED_FAULT = const(3)
BUTTON_START_STOP = const(1)
BUTTON_MARK = const(2)
