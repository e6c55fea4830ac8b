# Entry point on the logger board (Raspberry Pi Pico): runs at power-on.
from ledlfw.board_rp2 import Rp2Board, BoardFault
from ledlfw.logger import Logger


def main():
    try:
        board = Rp2Board()
    except BoardFault as e:
        print("ledl: board fault:", e)
        import time
        from machine import Pin
        led = Pin(25, Pin.OUT)
        while True:  # fast blink: fault
            led.toggle()
            time.sleep_ms(100)
    Logger(board).run()


main()
