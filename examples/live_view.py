"""Watch a controller live in the browser while your own loop runs it.

The loop is yours (here the closed loop of the shipped ``paper-sim1`` scenario: its controller
and pendulum-cart plant); one ``viewer.update(t, state, outcome)`` per tick hands the tick to a
:class:`vhwalkgen.viz.live.LiveViewer`, which sends a snapshot at most ``rate`` times a second of
wall time to a drawing process of its own, so the tick is not slowed. Needs the view extra (viser).

Run: ``python examples/live_view.py --realtime --hold`` and open the printed URL. By default it
walks ``--seconds`` (3) as fast as it can and exits, without waiting for a browser.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from vhwalkgen.scenario import load_scenario
from vhwalkgen.sim.loop import closed_loop
from vhwalkgen.viz.live import LiveViewer


def main(
    seconds: float = 3.0, port: int = 0, host: str = "127.0.0.1", realtime: bool = False, hold: bool = False
) -> dict[str, float]:
    """Walk ``seconds`` [s] of paper-sim1 with the live viewer attached; return the timings."""
    scenario = load_scenario("paper-sim1")
    controller, plant = closed_loop(scenario)
    tick_ms = []
    with LiveViewer(controller, host=host, port=port, rate=20.0) as viewer:
        print(f"live viewer on {viewer.url}", flush=True)
        start = time.perf_counter()
        for i in range(int(round(seconds / scenario.tick))):
            t = i * scenario.tick
            state = plant.state
            t0 = time.perf_counter()
            outcome = controller.tick(t, state)
            tick_ms.append(1e3 * (time.perf_counter() - t0))
            viewer.update(t, state, outcome)
            plant.advance(outcome.jerk)
            if realtime:  # keep pace with the simulated time, for a person watching
                time.sleep(max(0.0, start + t + scenario.tick - time.perf_counter()))
        cost = viewer.cost()
        if hold:
            print("walk done; serving until Ctrl-C", flush=True)
            try:
                while True:
                    time.sleep(1.0)
            except KeyboardInterrupt:
                pass
    print(
        f"{cost['calls']:.0f} updates, {cost['redraws']:.0f} redraws: "
        f"update() {cost['mean_us']:.1f} us mean, "
        f"{cost['p99_us']:.1f} us p99, {cost['max_us']:.1f} us max; tick {np.mean(tick_ms):.3f} ms mean"
    )
    return {"x": float(plant.state[0, 0]), "tick_ms": float(np.mean(tick_ms)), **cost}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seconds", type=float, default=3.0, help="simulated time [s]")
    parser.add_argument("--port", type=int, default=8080, help="port (0: any free one)")
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--realtime", action="store_true", help="pace the loop to wall time")
    parser.add_argument("--hold", action="store_true", help="keep serving after the walk, until Ctrl-C")
    args = parser.parse_args()
    main(args.seconds, args.port, args.host, args.realtime, args.hold)
