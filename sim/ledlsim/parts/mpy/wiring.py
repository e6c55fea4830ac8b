# The logger board of docs/HARDWARE.md on the simulated Pico: FRAM on SPI0 CS GP17, the
# two MCP3208 on CS GP20 and GP21 (inputs 0-7, 8-15), MISO pulled up, buttons on GP14
# and GP15 (released), UART0 to `port`, VSYS at `vsys_mv`.
from rp2sim import world
from mcp3208 import Mcp3208
from mb85rs4mt import Mb85rs4mt

FRAM_CS = 17
ADC0_CS = 20
ADC1_CS = 21
BUTTON_START = 14
BUTTON_MARK = 15
VSYS_ADC = 3


class Parts:
    def __init__(self, fram, adc0, adc1, port):
        self.fram, self.adc0, self.adc1, self.port = fram, adc0, adc1, port

    def conversions(self):
        return self.adc0.conversions + self.adc1.conversions


def set_vsys_mv(mv):
    world.internal_adc[VSYS_ADC] = min(4095, mv * 4096 // 9900)


def wire(port=None, fram=None, with_fram=True, vsys_mv=4000):
    from rp2sim import LoopPort
    world.reset_world()
    adc0 = Mcp3208(world.analog, 0)
    adc1 = Mcp3208(world.analog, 8)
    if with_fram and fram is None:
        fram = Mb85rs4mt()
    if fram is not None:
        world.attach_spi(0, FRAM_CS, fram)
    world.attach_spi(0, ADC0_CS, adc0)
    world.attach_spi(0, ADC1_CS, adc1)
    port = port if port is not None else LoopPort()
    world.uart_ports[0] = port
    world.set_input(BUTTON_START, 1)
    world.set_input(BUTTON_MARK, 1)
    set_vsys_mv(vsys_mv)
    return Parts(fram, adc0, adc1, port)
