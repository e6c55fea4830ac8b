"""How the three derivatives the seed does not give were chosen (run as a script).

* Cnr, so that 3 deg of rudder holds the seed's Fig. 5 turn at 3 deg/s (steady state of
  the linear lateral model). Sideslip is then a prediction: Table 6's Clbeta against
  Clr (sign corrected, see params.py) puts it near 12 deg.
* Clda and Cnda, so that the aileron-doublet scenario (+-8 deg, 0.5 Hz, 8 s) gives the
  seed's Fig. 6: peak yaw rate 4 deg/s against the commanded roll, peak roll rate
  1 deg/s in the commanded direction. Calm air, no noise.

    python -m ledlmodel.tune
"""

import numpy as np

from .lateral import steady_turn
from .params import Params

TURN = {"rudder_deg": -3.0, "yaw_rate_dps": 3.0}
ADVERSE = {"yaw_dps": 4.0, "roll_dps": 1.0}


def calm(P=None):
    return (P or Params()).with_(atmosphere=dict(sigma_w=0.0, sigma_uv=0.0))


def solve_cnr(P=None):
    P = P or Params()
    def err(cnr):
        return steady_turn(P.with_(lateral=dict(Cnr=cnr)), TURN["rudder_deg"])["r"] \
            - TURN["yaw_rate_dps"]
    a, b = -0.2, -0.01
    for _ in range(60):
        m = 0.5 * (a + b)
        if err(m) > 0:
            b = m
        else:
            a = m
    return 0.5 * (a + b)


def aileron_response(P):
    """(peak adverse yaw rate, peak commanded roll rate), deg/s, of the aileron doublet."""
    from .sensors import SensorConfig
    from .source import FlightSource
    src = FlightSource("aileron-doublet", params=calm(P),
                       sensor_config=SensorConfig(noise=False))
    src.next_ticks(int(src.seconds * src.tick_hz))
    tr = src.truth()
    st = src.model.sys.states
    sel = (tr["t"] > 5.0) & (tr["t"] < 14.0)
    r = np.degrees(tr["X"][sel, st.index("r")])
    p = np.degrees(tr["X"][sel, st.index("p")])
    sgn = np.sign(tr["signals"]["da"][sel])
    m = sgn != 0
    return float(np.max(-sgn[m] * r[m])), float(np.max(sgn[m] * p[m]))


def solve_aileron(P=None, x=(2.0e-3, -0.6e-3)):
    P = P or Params()
    target = np.array([ADVERSE["yaw_dps"], ADVERSE["roll_dps"]])
    x = np.array(x)
    def f(x):
        return np.array(aileron_response(P.with_(lateral=dict(Clda=x[0], Cnda=x[1])))) \
            - target
    for _ in range(8):
        fx = f(x)
        if np.abs(fx).max() < 1e-4:
            break
        J = np.column_stack([(f(x + dx) - fx) / 1e-6 for dx in np.eye(2) * 1e-6])
        x = x - np.linalg.solve(J, fx)
    return tuple(x)


if __name__ == "__main__":
    cnr = solve_cnr()
    print(f"Cnr = {cnr:.5f}", steady_turn(Params().with_(lateral=dict(Cnr=cnr)), -3.0))
    P = Params().with_(lateral=dict(Cnr=cnr))
    clda, cnda = solve_aileron(P)
    print(f"Clda = {clda:.6f} /deg, Cnda = {cnda:.6f} /deg",
          aileron_response(P.with_(lateral=dict(Clda=clda, Cnda=cnda))))
