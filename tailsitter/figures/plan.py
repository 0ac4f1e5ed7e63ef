"""The figure of ``tailsitter plan``: each planned transition against the path, one column each."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.artist import Artist
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from tailsitter.planning import pitch_plane as pp
from tailsitter.planning.plan import Plan

ROWS = (
    "x position, forward (m)",
    "z position, up (m)",
    "pitch above the horizon (deg)",
    "angle of attack (deg)",
    "thrust (N)",
    "elevator (deg)",
    "airspeed (m/s)",
)
SEGMENT, GAP = "0.92", "tab:red"  # the shades: the transition's own segments; the level-flight gap


def plans_figure(
    plans: tuple[Plan, ...], *, gap_m_s: tuple[float, float] | None = None, title: str = ""
) -> Figure:
    """Per transition (columns) the path's and the plan's x and z, the pitch, the
    angle of attack (the wing's outside the jet: the nose above the flight path), the thrust,
    the elevator with the throw and the plan's own bound (the throw less the aileron's reserve),
    and the airspeed with the corridor's level-flight gap (``gap_m_s``, no steady flight
    between the two speeds) shaded. The transition's own segments are shaded in every panel.
    One legend under the panels names every line and shade."""
    columns = max(len(plans), 1)
    fig = Figure(figsize=(5.2 * columns, 15.0), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(ROWS), columns, squeeze=False, sharex="col")
    for c, plan in enumerate(plans):
        t, s, ref = plan.knot_times_s, plan.knot_states, plan.reference_m
        throw = math.degrees(float(plan.info["elevator_limit_rad"]))
        bound = throw * (1.0 - float(plan.info["aileron_reserve"]))
        speed = np.hypot(s[:, pp.X_DOT], s[:, pp.Z_DOT])
        alpha = np.degrees(
            np.angle(np.exp(1j * (s[:, pp.PITCH] - np.arctan2(s[:, pp.Z_DOT], s[:, pp.X_DOT]))))
        )
        alpha[speed < 0.2] = np.nan  # no flight path to measure it from
        series = (
            (ref[:, 0], s[:, pp.X]),
            (ref[:, 1], s[:, pp.Z]),
            (None, np.degrees(s[:, pp.PITCH])),
            (None, alpha),
            (None, s[:, pp.THRUST] * float(plan.info["max_thrust_n"])),
            (None, np.degrees(s[:, pp.ELEVATOR])),
            (None, speed),
        )
        for r, (label, (reference, planned)) in enumerate(zip(ROWS, series, strict=True)):
            ax = axes[r, c]
            ax.axvspan(plan.window.segment_start_s, plan.window.segment_end_s, color=SEGMENT, zorder=0)
            if reference is not None:
                ax.plot(t, reference, "k--", lw=1.0)
            ax.plot(t, planned, color="tab:blue", lw=1.4)
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        ax = axes[5, c]
        for sign in (1.0, -1.0):
            ax.axhline(sign * throw, color="tab:red", lw=1.0)
            ax.axhline(sign * bound, color="tab:red", lw=0.8, ls=":")
        ax.plot(t, np.degrees(s[:, pp.ELEVATOR_CMD]), color="tab:orange", lw=0.8)
        if gap_m_s is not None:
            axes[6, c].axhspan(*gap_m_s, color=GAP, alpha=0.15)
        ex, ez = plan.predicted_errors_m()
        # Free timing: the dashed path is where the plan's own clock is on it.
        clock = "\nto the path at the plan's own clock" if plan.info.get("clock_offset_s") is not None else ""
        axes[0, c].set_title(
            f"{plan.window.name} ({plan.start_s:.0f}-{plan.end_s:.0f} s): "
            f"worst |x| {ex:.2f} m, |z| {ez:.2f} m{clock}"
        )
        axes[-1, c].set_xlabel("time (s)")
    handles: list[Artist] = [
        Line2D([], [], color="k", ls="--", lw=1.0),
        Line2D([], [], color="tab:blue", lw=1.4),
        Line2D([], [], color="tab:orange", lw=0.8),
        Line2D([], [], color="tab:red", lw=1.0),
        Line2D([], [], color="tab:red", lw=0.8, ls=":"),
        Patch(color=SEGMENT),
    ]
    names = [
        "the path",
        "the plan",
        "elevator command",
        "elevator throw",
        "the plan's elevator bound (the throw less the aileron's reserve)",
        "the transition's segments",
    ]
    if gap_m_s is not None:
        handles.append(Patch(color=GAP, alpha=0.15))
        names.append("no steady level flight (the corridor's gap)")
    fig.legend(handles, names, loc="outside lower center", ncol=min(columns * 2, 4), fontsize=8)
    if title:
        fig.suptitle(title)
    return fig


def plot_plans(
    path: Path,
    plans: tuple[Plan, ...],
    *,
    gap_m_s: tuple[float, float] | None = None,
    title: str = "",
    dpi: int = 110,
) -> Path:
    """Write :func:`plans_figure` to a PNG at ``path``. Returns ``path``."""
    plans_figure(plans, gap_m_s=gap_m_s, title=title).savefig(path, dpi=dpi)
    return path
