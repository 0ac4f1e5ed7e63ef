"""What planning costs: one transition planned from scratch on one core, and the tracker's tick.

- Planning: the tip-over of ``fig7_transition_6dof`` (and, with ``--back``, the transition
  back, whose starting guess flies today's policy on the pitch-plane model first), no cache,
  numba held to one thread (``NUMBA_NUM_THREADS=1`` must be set before numba is imported:
  this script sets it), the compile timed apart (warmed on a small problem first); then the
  same plans again, from the cache (issue 18's target: 60 s a transition, cached after).
- The tracker: the trajectory policy's ``act()`` timed in flight inside the tip-over's window,
  planned against dashed (the same ticks of the same 6-DOF flight time), both shown per
  physics step as ratios against a bare ``mj_step`` measured in the same run.

    python benchmarks/bench_planning.py [--back]
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse
import dataclasses
import tempfile
import time
from typing import Literal

from bench_full_envelope import _TimedPolicy
from bench_hover_callback import hover_trim, mj_step_seconds

from tailsitter.aero.sections import section_curves
from tailsitter.plant.simulator import Simulator
from tailsitter.policies import build_policy, transition_plans
from tailsitter.runner import build_simulator, fly
from tailsitter.scenario import load_scenario
from tailsitter.state import Command, VehicleState

WINDOW_S = (84.0, 110.0)  # the tip-over's planned window in fig7_transition_6dof


class _WindowTimed(_TimedPolicy):
    """act() timed inside the window only."""

    def act(self, time_s: float, state: VehicleState) -> Command:
        if not WINDOW_S[0] <= time_s < WINDOW_S[1]:
            return self.policy.act(time_s, state)
        return super().act(time_s, state)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--back", action="store_true", help="plan the transition back too")
    args = parser.parse_args()
    base = load_scenario("fig7_transition_6dof")
    back: Literal["dash", "planned"] = "planned" if args.back else "dash"
    planned = dataclasses.replace(
        base, controller=dataclasses.replace(base.controller, transition="planned", transition_back=back)
    )
    params = planned.vehicle_params()
    with tempfile.TemporaryDirectory() as cache:
        os.environ["TAILSITTER_CACHE_DIR"] = cache
        # Compile the kernels on a problem too short to matter (their compile is once a process).
        began = time.perf_counter()
        short = dataclasses.replace(
            planned,
            controller=dataclasses.replace(
                planned.controller,
                planner=dataclasses.replace(planned.controller.planner, iterations=1, minimax_rounds=0),
            ),
        )
        transition_plans(short, params, use_cache=False)
        compile_s = time.perf_counter() - began
        times: dict[str, float] = {}

        def progress(window: object, stage: str, iteration: int, cost: float) -> None:
            times.setdefault(f"{window.name} start", time.perf_counter())  # type: ignore[attr-defined]

        began = time.perf_counter()
        plans = transition_plans(planned, params, use_cache=True, progress=progress)
        total = time.perf_counter() - began
        for plan in plans:
            ex, ez = plan.predicted_errors_m()
            print(
                f"planning {plan.window.name} ({plan.start_s:g}-{plan.end_s:g} s): "
                f"{plan.info['planning_s']:.1f} s on one core (compile {compile_s:.1f} s apart); "
                f"predicted worst |x| {ex:.2f} m, |z| {ez:.2f} m"
            )
        print(f"all transitions: {total:.1f} s")
        began = time.perf_counter()
        again = transition_plans(planned, params, use_cache=True)
        cached = time.perf_counter() - began
        assert all(plan.info.get("from_cache") for plan in again)
        print(f"all transitions again, from the cache: {cached:.2f} s")
        for plan in plans:
            stages = ", ".join(f"{name} {n}" for name, n, _, _ in plan.info["stages"])
            print(f"  {plan.window.name}'s accepted iterations per stage: {stages}")
        section = section_curves("naca0012")
        command, initial, _ = hover_trim(params)
        sim = Simulator(params, aero="none", section=section, initial=initial)
        sim.step(command, 1)
        bare = mj_step_seconds(sim, False, 500)
        per_tick = {}
        for name, scenario in (("dash", base), ("planned", planned)):
            policy = _WindowTimed(build_policy(scenario, params))  # type: ignore[arg-type]
            fly(build_simulator(scenario), policy, WINDOW_S[1])
            per_tick[name] = policy.seconds / policy.calls
        steps = round(0.01 / base.simulation.timestep_s)
        for name, seconds in per_tick.items():
            print(
                f"policy tick in the window, {name}: {seconds * 1e6:.0f} us "
                f"({seconds / steps / bare:.2f}x bare mj_step per physics step)"
            )
        print(f"tracker / today's policy per tick: {per_tick['planned'] / per_tick['dash']:.2f}")


if __name__ == "__main__":
    main()
