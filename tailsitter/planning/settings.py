"""The planner's settings: a scenario's ``[controller.planner]`` table (all keys optional)."""

from __future__ import annotations

import dataclasses
from typing import Literal

from tailsitter import schema


def check_speed_pairs(terms: object, *keys: str) -> None:
    """Each of ``keys`` a pair of speeds (m/s) in increasing order, else a FieldError naming it."""
    from tailsitter.errors import FieldError

    for key in keys:
        low, high = getattr(terms, key)
        if low >= high:
            raise FieldError(key, "expected the lower speed first")


@dataclasses.dataclass(frozen=True)
class BackTerms:
    """The transitions back's own cost terms (``[controller.planner.transition_back]``; the
    keys mean what the planner's keys of the same names mean).

    The stall penalty. Why a transition back gets its own: it slows on the wing with the
    thrust near idle, so where its wing stalls nothing but the free stream is left over the
    elevons. In 6-DOF a stalled wing departs in roll (the wing going down meets more angle of
    attack and loses lift: the roll damping changes sign), faster than the aileron of an idle
    jet can catch it: planned at the stall's edge, the zoom of the transition back rolled off
    at 9-11 m/s and crashed (``tests/test_transition_planned.py`` flies it). So here the
    penalty is nearly a hard bound, a degree and a half inside the regimes' 9 deg, from lower
    speeds. Why 7.5 and not 8: the margin is what a plant off the model flies in. Planned at
    8 deg, a plant 10% heavier stalls in the zoom at 170 s (its wing 1.5 deg over the plan's)
    and crashes, whatever the tracker does; at 7.5 deg, with the tracker's stall guard a
    degree above it (:class:`~tailsitter.planning.plan.TrackerWeights`), fig7 lands with the
    mass +-10% and C_T -10%, its transition back 2.57 / 2.63 m off the path (docs/planning.md
    has the bounds tried). A tip-over crosses the stall
    at full thrust, in the jet, in well under a second, and keeps the planner's terms.

    The commands' smoothness, ``command_rate_weight``: with the tip-over's 2.0 the transition
    back's plan stepped its elevator by 0.3 rad within 0.1 s and pulsed the thrust, and on
    fig7 it flew 3.39 / 2.96 m off the path; with 10, 2.23 / 2.03 m (docs/planning.md). The
    tip-over keeps 2.0: with 10 it finds another optimum, 15.8 m off.

    The starting guess, ``guess``: ``"flight"``, today's policy (the dashes) flown on the
    pitch-plane model, tracked and then optimised; or a guide, as a tip-over starts (the
    pitch ramped from the cruise to the hover over the pull-up and the transition back, the
    pitch pulled toward it in the first solves, ``guide_weights``), along the path at its
    own height (``"flare"``), or with a bump of ``guess_height_m`` (m, a half sine over the
    two segments) above it (``"zoom"``) or below it (``"descent"``) in every solve where the
    guide still pulls. Each is a manoeuvre a pilot would fly; the study of which is best is
    in docs/planning.md ("The best transition back"). ``free_timing_rate``: the planner's
    key of that name, for the transitions back.
    """

    stall_alpha_deg: float = schema.spec(7.5, gt=0.0, lt=90.0)
    stall_weight: float = schema.spec(1.0e6, ge=0.0)
    stall_speeds_m_s: tuple[float, float] = schema.spec((3.0, 5.0), ge=0.0)
    command_rate_weight: float = schema.spec(10.0, ge=0.0)
    segment_tolerance_m: tuple[float, float] = schema.spec((3.0, 5.0), gt=0.0)
    guess: Literal["flight", "flare", "zoom", "descent"] = "flight"
    guess_height_m: float = schema.spec(3.0, gt=0.0, le=50.0)
    free_timing_rate: float = schema.spec(0.0, ge=0.0, le=0.9)

    def __post_init__(self) -> None:
        check_speed_pairs(self, "stall_speeds_m_s")

    @property
    def starts_from_flight(self) -> bool:
        """The transitions back start from today's policy flown on the model (not a guide)."""
        return self.guess == "flight"


@dataclasses.dataclass(frozen=True)
class PlannerSettings:
    """How a transition is planned (``tailsitter/planning``), every number with its unit.

    The window: each transition of the path (a ``transition``, or a ``transition_back`` with
    the ``pull_up`` before it) from ``lead_s`` before it to ``trail_s`` after it. The knots:
    ``knot_s`` apart, RK4 in ``substeps`` steps each. The commands' limits: the thrust fraction
    within ``[thrust_min, thrust_max]`` of the maximum thrust (not down to zero: the jet's
    speed goes with the square root of the thrust, Eq. 3, whose slope is infinite at zero, and
    neither the optimiser's derivatives nor the tracker's gains survive it); the elevator within the throw
    less ``aileron_reserve`` of it (the elevons' share the roll loop keeps, ``delta_e +
    delta_a`` is at most the throw); the elevator's rate within ``rate_fraction`` of the servo's
    limit; the thrust command's rate at most ``thrust_rate_per_s``. The cost, per second of the
    window (each knot's term is scaled by ``knot_s``): ``position_weight`` per m^2 of distance
    to the path (fixed timing), ``velocity_weight`` per (m/s)^2, ``pitch_rate_weight`` per
    (rad/s)^2, ``command_rate_weight`` per (unit/s)^2 of each command's rate (the smoothness;
    the elevator's in rad/s), ``stall_weight`` per rad^2 of the wing's angle of attack past
    ``stall_alpha_deg`` (faded in between ``stall_speeds_m_s``: where its dynamic pressure
    matters; these are the tip-overs', ``transition_back`` holds the transitions back's:
    :class:`BackTerms`, with their own ``command_rate_weight``), and ``end_weight`` on every
    physical state's distance to the steady flight at the window's end. ``iterations`` and
    ``tolerance`` stop each solve; ``minimax_rounds``
    re-weigh the position cost toward the largest errors (each round ``minimax_power`` on the
    error's share of the largest) so that the plan's worst error, not only its mean, comes
    down. A round is a re-weighted least-squares step, not a descent of the worst error, so
    the plan kept is the round (or the solve before them) whose worst error against its
    tolerances is least: the largest over the knots of ``max(|e_x| / t_x, |e_z| / t_z)``,
    with ``(t_x, t_z) = segment_tolerance_m`` (m) in the transition's own segment (a
    tip-over's here, a transition back's in :class:`BackTerms`) and ``other_tolerance_m``
    at the window's other knots (the hover or climb before it, the pull-up, the flight
    after it). Why: on fig7 the tip-over's third round is 0.75 / 0.46 m off the path and its
    fourth 0.72 / 0.52 m; the transition back's second round flies the pull-up 0.06 m off
    and its fourth 0.51 m (docs/planning.md). The defaults are issue 18's bounds (1.0 / 0.5
    m for a tip-over, 3.0 / 5.0 m for a transition back, 0.5 m for every other segment).
    ``guide_weights``: the starting guess's pitch guide, its weight per rad^2 in the first
    solves (a continuation down to zero).

    Free timing, ``free_timing_rate`` (0: the timing fixed, the default): the position and
    velocity are measured against the path not at the knot's time but at a clock of the
    plan's own, which may run up to this fraction faster or slower than real time (0.3: at
    0.7-1.3 times; a tip-over's, ``transition_back`` holds the transitions back's) and must
    be back on time at the window's end
    (:func:`~tailsitter.planning.problem._with_free_timing`). The errors the planner prints
    and keeps its rounds by are then to the path at that clock; a flight's tracking figures
    stay on the path's own timing. With a zoom's or a descent's guide the bump is not applied
    at the knots the clock measures (those before the last).
    """

    lead_s: float = schema.spec(3.0, ge=0.0, le=60.0)
    trail_s: float = schema.spec(7.0, ge=0.5, le=60.0)
    knot_s: float = schema.spec(0.05, ge=0.005, le=0.2)
    substeps: int = schema.spec(4, ge=1, le=50)
    thrust_min: float = schema.spec(0.02, ge=0.0, lt=1.0)
    thrust_max: float = schema.spec(1.0, gt=0.0, le=1.0)
    aileron_reserve: float = schema.spec(0.1, ge=0.0, lt=1.0)
    rate_fraction: float = schema.spec(0.9, gt=0.0, le=1.0)
    thrust_rate_per_s: float = schema.spec(5.0, gt=0.0)
    position_weight: float = schema.spec(20.0, gt=0.0)
    velocity_weight: float = schema.spec(1.0, ge=0.0)
    pitch_rate_weight: float = schema.spec(0.2, ge=0.0)
    command_rate_weight: float = schema.spec(2.0, ge=0.0)
    stall_weight: float = schema.spec(5000.0, ge=0.0)
    stall_alpha_deg: float = schema.spec(9.0, gt=0.0, lt=90.0)
    stall_speeds_m_s: tuple[float, float] = schema.spec((4.0, 7.0), ge=0.0)
    end_weight: float = schema.spec(100.0, ge=0.0)
    iterations: int = schema.spec(60, ge=1, le=10000)
    tolerance: float = schema.spec(1e-5, gt=0.0, lt=1.0)
    minimax_rounds: int = schema.spec(4, ge=0, le=50)
    minimax_power: float = schema.spec(6.0, ge=2.0, le=20.0)
    segment_tolerance_m: tuple[float, float] = schema.spec((1.0, 0.5), gt=0.0)
    other_tolerance_m: tuple[float, float] = schema.spec((0.5, 0.5), gt=0.0)
    guide_weights: tuple[float, ...] = (2000.0, 200.0, 20.0, 2.0, 0.0)
    free_timing_rate: float = schema.spec(0.0, ge=0.0, le=0.9)
    transition_back: BackTerms = BackTerms()

    def __post_init__(self) -> None:
        from tailsitter.errors import FieldError

        if self.thrust_min >= self.thrust_max:
            raise FieldError("thrust_min", f"expected less than thrust_max = {self.thrust_max:g}")
        check_speed_pairs(self, "stall_speeds_m_s")
        if any(w < 0.0 for w in self.guide_weights):
            raise FieldError("guide_weights", "expected weights >= 0")

    def stall_terms(self, forward: bool) -> tuple[float, float, tuple[float, float]]:
        """The stall penalty of a tip-over (``forward``) or a transition back: its angle, deg,
        its weight, per rad^2 per s, and the speeds it fades in between, m/s."""
        terms = self if forward else self.transition_back
        return terms.stall_alpha_deg, terms.stall_weight, terms.stall_speeds_m_s

    def tolerances_m(self, forward: bool) -> tuple[tuple[float, float], tuple[float, float]]:
        """The (x, z) tolerances, m, of a tip-over's (``forward``) or a transition back's own
        segment, and of the window's other knots."""
        own = self.segment_tolerance_m if forward else self.transition_back.segment_tolerance_m
        return own, self.other_tolerance_m

    def guide_height_m(self, forward: bool) -> float:
        """The guide's bump above the path, m: a transition back's zoom (+) or descent (-),
        else zero."""
        if forward:
            return 0.0
        terms = self.transition_back
        sign = {"flight": 0.0, "flare": 0.0, "zoom": 1.0, "descent": -1.0}[terms.guess]
        return sign * terms.guess_height_m

    def free_timing(self, forward: bool) -> float:
        """How much faster or slower than real time the plan's clock may run in a tip-over
        (``forward``) or a transition back (0: the timing fixed)."""
        return self.free_timing_rate if forward else self.transition_back.free_timing_rate

    def command_rate_terms(self, forward: bool) -> float:
        """The weight on the commands' rates of a tip-over (``forward``) or a transition back,
        per (unit/s)^2 per s."""
        return self.command_rate_weight if forward else self.transition_back.command_rate_weight
