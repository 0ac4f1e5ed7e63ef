"""A planned transition as the tracker flies it: the knots, the nominal at the control rate and
its time-varying LQR gains; saved and loaded as one ``.npz`` with its metadata inside.

The tracker's gains (:func:`tracking_gains`): the plan's states at the control period (between
its knots, linear in time), the pitch-plane model's map over one control tick (one RK4 step,
the commands ramping as planned) linearised along them, and the discrete Riccati recursion run
backward over it with the tracker's weights (:class:`TrackerWeights`). The inputs are the two
commands themselves held over a tick (the columns of the commands in the state), so that
``command = nominal command + K (x - nominal x)`` over the eight physical states.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from tailsitter import schema
from tailsitter.planning import ilqr
from tailsitter.planning import pitch_plane as pp
from tailsitter.planning.problem import TransitionWindow
from tailsitter.planning.settings import check_speed_pairs

FORMAT = 1  # the file layout's version


@dataclasses.dataclass(frozen=True)
class TrackerWeights:
    """The tracker's LQR weights, per second: on the position (per m^2), velocity (per
    (m/s)^2), pitch (per rad^2) and pitch rate (per (rad/s)^2) errors, and on the two commands
    (per thrust fraction^2 and per rad^2 of elevator); ``smoothing_s``: the window the plant's
    linearisation is averaged over before the Riccati recursion (see :func:`_moving_average`).

    ``alpha``: a tip-over's weight on the wing's angle-of-attack error (per rad^2), faded in
    on the smoothstep between ``alpha_speeds_m_s`` of the plan's airspeed. Why: after its dash
    a tip-over glides on at idle thrust a degree short of the stall, and the other weights
    hold the *pitch*; a plant 10% heavier (or a propeller 10% weaker) then sinks below the
    plan, the pitch held nose up adds angle of attack, and the wing stalls (measured: 9 deg to
    24 deg in 0.4 s, a crash at 99.7 s on fig7_transition_6dof). Weighing the angle of attack
    makes the tracker answer a sinking plant with thrust instead (docs/planning.md). Not on a
    transition back: it decelerates at idle thrust, where a held angle of attack leaves
    nothing to hold the height with (with 1e4 the nominal flight left the path by 45 m).

    Two terms act at the tick only (:class:`tailsitter.control.planned.PlanTracker`), never
    on the gains:

    - ``takeover_s``: the takeover is bumpless. The state error met at the window's first
      tick fades out of the feedback with this time constant (Astrom and Murray, *Feedback
      Systems*, 2008, Sec. 10.4, bumpless transfer), so that a plant the wing-borne regime
      hands over off the plan (a plant 10% heavier arrives 0.68 m low) is not answered with a
      step of full elevator.
    - ``stall_guard_deg``, ``stall_guard_speeds_m_s``, ``stall_guard_gain``: a transition
      back's angle-of-attack protection. The measured angle of attack past the guard, times
      the gain and the smoothstep of the airspeed between the speeds, is added to the pitch
      error the gains see, so that the tracker noses down before the wing stalls (a linear
      feedback asks a sinking plant for more pitch, and past the stall that gives it less
      lift). The guard sits a degree over the plan's stall bound
      (:class:`~tailsitter.planning.settings.BackTerms`), so the nominal flight never meets
      it. Why 8.5 and not 9: the plan kept since the planner keeps its best minimax round
      pulls out of its dive at 171 s harder, and a plant 10% heavier met 13 deg there within
      0.25 s of 8 and rolled off with the guard at 9 (crashed at 178.8 s); at 8.5 and at 8 it
      lands (docs/planning.md). A tip-over has none: it crosses the stall at full thrust, in
      the jet.

    - ``saturation_thrust_gain``: on a transition back, an elevator the gains ask for past
      the throw asks for thrust instead: the excess (rad) times this gain is added to the
      thrust fraction. Why: in the flare at the window's slow end the plan's elevator sits at
      its own bound (the throw less the aileron's reserve) with the thrust near idle, so
      there is no elevator to spare; the elevons' moment there comes from the jet, whose
      dynamic pressure goes with the thrust (Eq. 3), so thrust is the only authority left
      to raise the nose. Measured on fig7 in ``hover_turbulence``'s light air
      (docs/planning.md): without it the flare's elevator sat at its throw nose up, the nose
      fell 15 deg behind the plan, the pitch-first mixing left the roll loop no aileron, and
      the flight rolled off (the back 11.7 / 23.3 m off the path); with it the back flies
      2.47 / 2.90 m and lands. The figures are the same with 1.5, 3 and 6 (the thrust meets
      its ceiling within a tick or two of the elevator's throw), and the still-air flights
      never meet it (their figures unchanged).

    Why guard and takeover both (docs/planning.md, fig7 with a plant 10% heavier): without
    the guard the wing stalls in the zoom at 170 s; with it and no fading, the takeover's
    step trips the guard and the elevator chatters between its throws; with both it lands."""

    position: float = schema.spec(20.0, ge=0.0)
    velocity: float = schema.spec(4.0, ge=0.0)
    pitch: float = schema.spec(40.0, ge=0.0)
    pitch_rate: float = schema.spec(1.0, ge=0.0)
    thrust: float = schema.spec(20.0, gt=0.0)
    elevator: float = schema.spec(10.0, gt=0.0)
    smoothing_s: float = schema.spec(0.25, ge=0.0, le=5.0)
    alpha: float = schema.spec(1.0e4, ge=0.0)
    alpha_speeds_m_s: tuple[float, float] = schema.spec((4.0, 6.0), ge=0.0)
    # The keys the tick reads and the gains do not: a plan's fingerprint leaves them out.
    TICK_ONLY: ClassVar[tuple[str, ...]] = (
        "takeover_s",
        "stall_guard_deg",
        "stall_guard_speeds_m_s",
        "stall_guard_gain",
        "saturation_thrust_gain",
    )

    takeover_s: float = schema.spec(1.0, ge=0.0, le=60.0)
    stall_guard_deg: float = schema.spec(8.5, gt=0.0, lt=90.0)
    stall_guard_speeds_m_s: tuple[float, float] = schema.spec((5.0, 7.0), ge=0.0)
    stall_guard_gain: float = schema.spec(4.0, ge=0.0)
    saturation_thrust_gain: float = schema.spec(3.0, ge=0.0)

    def __post_init__(self) -> None:
        check_speed_pairs(self, "alpha_speeds_m_s", "stall_guard_speeds_m_s")


@dataclasses.dataclass(frozen=True)
class Plan:
    """One planned transition (x along the path's heading, z up, from the path's origin)."""

    window: TransitionWindow
    knot_times_s: NDArray[np.float64]
    knot_states: NDArray[np.float64]  # (knots, pitch_plane.N_STATE)
    reference_m: NDArray[np.float64]  # (knots, 2): the path's (x, z) at the knots
    control_times_s: NDArray[np.float64]
    nominal: NDArray[np.float64]  # (ticks, N_STATE): the plan at the control rate
    gains: NDArray[np.float64]  # (ticks, 2, PHYSICAL): d(command) / d(state)
    info: dict[str, Any] = dataclasses.field(default_factory=dict)

    @property
    def start_s(self) -> float:
        return float(self.control_times_s[0])

    @property
    def end_s(self) -> float:
        return float(self.control_times_s[-1])

    def covers(self, time_s: float) -> bool:
        return self.start_s <= time_s < self.end_s

    def tick(self, time_s: float) -> int:
        """The index of the control tick at ``time_s`` (the nearest)."""
        dt = float(self.control_times_s[1] - self.control_times_s[0])
        i = round((time_s - self.start_s) / dt)
        return min(max(i, 0), self.control_times_s.size - 1)

    def predicted_errors_m(
        self, start_s: float | None = None, end_s: float | None = None
    ) -> tuple[float, float]:
        """The plan's worst |x| and |z| error to the path over [start, end] (the window), m."""
        t = self.knot_times_s
        keep = (t >= (self.window.start_s if start_s is None else start_s) - 1e-9) & (
            t <= (self.window.end_s if end_s is None else end_s) + 1e-9
        )
        e = np.abs(self.knot_states[keep][:, [pp.X, pp.Z]] - self.reference_m[keep])
        return float(e[:, 0].max()), float(e[:, 1].max())

    def save(self, path: Path) -> None:
        """One ``.npz``: the arrays and the metadata (JSON) inside; written whole or not at all
        by the caller's atomic rename."""
        meta = {"format": FORMAT, "window": dataclasses.asdict(self.window), "info": self.info}
        buffer = io.BytesIO()
        np.savez(
            buffer,
            knot_times_s=self.knot_times_s,
            knot_states=self.knot_states,
            reference_m=self.reference_m,
            control_times_s=self.control_times_s,
            nominal=self.nominal,
            gains=self.gains,
            meta=np.frombuffer(json.dumps(meta, sort_keys=True).encode(), dtype=np.uint8),
        )
        path.write_bytes(buffer.getvalue())

    @classmethod
    def load(cls, path: Path) -> Plan:
        """A plan written by :meth:`save`; ``ValueError`` if it is not one."""
        try:
            with np.load(path) as data:
                meta = json.loads(bytes(data["meta"]).decode())
                if meta.get("format") != FORMAT:
                    raise ValueError(f"{path}: plan format {meta.get('format')!r}, expected {FORMAT}")
                arrays = {k: np.array(data[k]) for k in data.files if k != "meta"}
        except (OSError, KeyError, json.JSONDecodeError, ValueError) as error:
            raise ValueError(f"{path}: not a plan ({error})") from None
        return cls(window=TransitionWindow(**meta["window"]), info=meta["info"], **arrays)

    def table(self) -> str:
        """The plan as CSV: one row per knot, time, the path, every state and command."""
        head = ["time_s", "x_ref_m", "z_ref_m", *pp.STATE_NAMES, "alpha_rad", "thrust_n"]
        lines = [",".join(head)]
        max_thrust = float(self.info["max_thrust_n"])
        for t, r, s in zip(self.knot_times_s, self.reference_m, self.knot_states, strict=True):
            alpha = s[pp.PITCH] - math.atan2(s[pp.Z_DOT], s[pp.X_DOT]) if s[pp.X_DOT] or s[pp.Z_DOT] else 0.0
            row = [t, r[0], r[1], *s, alpha, s[pp.THRUST] * max_thrust]
            lines.append(",".join(f"{v:.9g}" for v in row))
        return "\n".join(lines) + "\n"


def tracking_gains(
    model: pp.PitchPlane,
    knot_states: NDArray[np.float64],
    knot_controls: NDArray[np.float64],
    knot_s: float,
    control_s: float,
    weights: TrackerWeights,
    forward: bool = True,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The nominal at the control period and its LQR gains (see the module notes); ``forward``:
    a tip-over (its angle-of-attack weight, :class:`TrackerWeights`)."""
    per_knot = round(knot_s / control_s)
    if abs(per_knot * control_s - knot_s) > 1e-9 * knot_s:
        raise ValueError(f"the control period {control_s:g} s must divide the knot {knot_s:g} s")
    fine = model.with_knot(control_s, 1)
    steps = np.repeat(knot_controls / per_knot, per_knot, axis=0)
    ticks = steps.shape[0]
    # The plan's own states between its knots (an open-loop rollout of an unstable plant would
    # leave them): linear in time, exact for the commands, within millimetres for the rest.
    knot_index = np.arange(knot_states.shape[0]) * per_knot
    nominal = np.empty((ticks + 1, pp.N_STATE))
    for i in range(pp.N_STATE):
        nominal[:, i] = np.interp(np.arange(ticks + 1), knot_index, knot_states[:, i])
    a = np.zeros((ticks, pp.N_STATE, pp.N_STATE))
    b = np.zeros((ticks, pp.N_STATE, pp.N_CONTROL))
    ilqr.linearize(pp.knot, fine.dynamics, nominal, steps, a, b)
    a = _moving_average(a, max(round(weights.smoothing_s / control_s), 1))
    n = pp.PHYSICAL
    commands = [pp.THRUST_CMD, pp.ELEVATOR_CMD]
    w = weights
    diagonal = np.diag([w.position, w.position, w.velocity, w.velocity, w.pitch, w.pitch_rate, 0.0, 0.0])
    q = np.repeat(diagonal[np.newaxis] * control_s, ticks, axis=0)
    if forward and w.alpha > 0.0:
        q += w.alpha * control_s * alpha_forms(nominal[:ticks], w.alpha_speeds_m_s)
    r = np.diag([w.thrust, w.elevator]) * control_s
    terminal = diagonal.copy()  # a second's worth at the end: the steady flight the window ends in
    physical = np.ascontiguousarray(a[:, :n, :n])
    inputs = np.ascontiguousarray(a[:, :n, commands])
    gains = np.zeros((ticks + 1, pp.N_CONTROL, n))
    gains[:ticks] = ilqr.lqr_gains(physical, inputs, q, r, terminal)
    gains[ticks] = gains[ticks - 1]
    return nominal, gains


def alpha_forms(states: NDArray[np.float64], speeds_m_s: tuple[float, float]) -> NDArray[np.float64]:
    """Per state, the quadratic form ``f g g'`` over the physical states whose value at an error
    ``e`` is ``f (d alpha)^2``: ``g`` the angle of attack's gradient ``alpha = theta -
    atan2(z', x')`` (1 on the pitch, ``z'/V^2`` on x', ``-x'/V^2`` on z', per rad), ``f`` the
    smoothstep of the airspeed between ``speeds_m_s`` (0 below, 1 above)."""
    n = pp.PHYSICAL
    out = np.zeros((states.shape[0], n, n))
    for k, s in enumerate(states):
        vx, vz = float(s[pp.X_DOT]), float(s[pp.Z_DOT])
        v2 = vx * vx + vz * vz
        fade = speed_fade(math.sqrt(v2), speeds_m_s)
        if fade == 0.0:
            continue
        g = np.zeros(n)
        g[pp.PITCH], g[pp.X_DOT], g[pp.Z_DOT] = 1.0, vz / v2, -vx / v2
        out[k] = fade * np.outer(g, g)
    return out


def speed_fade(speed_m_s: float, speeds_m_s: tuple[float, float]) -> float:
    """The cubic smoothstep ``3u^2 - 2u^3`` of ``u = (V - low) / (high - low)`` clipped to
    [0, 1]: 0 below ``low``, 1 above ``high`` (m/s), with no kink at either end."""
    low, high = speeds_m_s
    u = min(max((speed_m_s - low) / (high - low), 0.0), 1.0)
    return u * u * (3.0 - 2.0 * u)


def _moving_average(values: NDArray[np.float64], width: int) -> NDArray[np.float64]:
    """A centred moving average along the first axis over ``width`` entries (the ends over
    what there is): the plant's local linearisation jumps across the strips' kinks (the stall,
    a momentum bound starting to bind) from one tick to the next, and the gains must not."""
    if width <= 1:
        return values
    total = np.cumsum(np.concatenate([np.zeros((1, *values.shape[1:])), values]), axis=0)
    n = values.shape[0]
    lo = np.clip(np.arange(n) - width // 2, 0, n)
    hi = np.clip(np.arange(n) + width - width // 2, 0, n)
    count = (hi - lo).reshape(-1, *([1] * (values.ndim - 1)))
    out: NDArray[np.float64] = (total[hi] - total[lo]) / count
    return out
