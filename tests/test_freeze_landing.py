"""Late-swing freezing: in the last ``freeze_landing`` seconds of a swing the landing stays put."""

from __future__ import annotations

import numpy as np

from vhwalkgen.footsteps.support import Support
from vhwalkgen.scenario import load_scenario
from vhwalkgen.sim.run import simulate


def test_frozen_landing_does_not_move_while_free_landing_does(monkeypatch):
    from vhwalkgen.sim.plant import Impulse

    # A sideways push late in the left foot's swing (right stance 3.0-3.8 s), inside the window.
    base = load_scenario("paper-sim1").replace(duration=5.0, disturbances=(Impulse(3.55, (0.0, 0.15, 0.0)),))
    freeze = 0.3

    def late_landing_motion(scenario):
        from vhwalkgen.sim import controller as ctl

        records = []
        original_tick = ctl.WalkingController.tick

        def tick(self, t, state):
            outcome = original_tick(self, t, state)
            support = outcome.support
            if support is not Support.DOUBLE:
                phase = self.footsteps.phases[self.footsteps.phase_at(t)]
                swing = 1 if support is Support.LEFT else 0
                if t >= phase.end - freeze + 1e-9:
                    records.append((phase.start, outcome.plan.feet[1, swing, :2].copy()))
            return outcome

        monkeypatch.setattr(ctl.WalkingController, "tick", tick)
        simulate(scenario)
        monkeypatch.undo()
        spread = {}
        for start, landing in records:
            spread.setdefault(start, []).append(landing)
        return max(float(np.ptp(np.array(v), axis=0).max()) for v in spread.values())

    assert late_landing_motion(base.replace(freeze_landing=freeze)) < 1e-9
    assert late_landing_motion(base) > 1e-3  # without freezing the landing reacts to the push
