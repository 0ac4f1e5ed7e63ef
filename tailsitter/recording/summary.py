"""A run's summary.json and timeseries.csv, and the tracking metrics they report."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

POSITION_ERROR = (
    ("north_m", "north_cmd_m"),
    ("east_m", "east_cmd_m"),
    ("altitude_m", "altitude_cmd_m"),
)


SETTLED_DEG = 5.0  # an attitude within this of its command has recovered


def settling_time(time: NDArray[np.float64], error: NDArray[np.float64], band: float) -> float:
    """The first time after which ``|error|`` stays within ``band`` to the end, s (NaN if it
    ends outside it; the first sample's time if it never leaves)."""
    outside = np.flatnonzero(np.abs(error) > band)
    if len(outside) == 0:
        return float(time[0]) if len(time) else math.nan
    last = int(outside[-1])
    return float(time[last + 1]) if last + 1 < len(time) else math.nan


def _stats(error: NDArray[np.float64]) -> dict[str, float]:
    if len(error) == 0:
        return {"rms": math.nan, "max": math.nan, "final": math.nan}
    return {
        "rms": float(np.sqrt(np.mean(error**2))),
        "max": float(np.max(np.abs(error))),
        "final": float(abs(error[-1])),
    }


def tracking_metrics(
    columns: Mapping[str, NDArray[np.float64]], segments: tuple[tuple[str, float], ...] = ()
) -> dict[str, Any]:
    """RMS, max and final tracking errors over the run and per segment.

    Position error: the distance between the vehicle and the reference, m (when the log has
    the commanded position). Attitude error: the angle of the error quaternion, deg (when it
    has eta_eps4). ``segments`` are (name, end time, s); a segment runs from the previous
    one's end (the first from t = 0). With a paced reference, how far behind its schedule it
    ended, s (``reference_lag_s``).
    """
    time = columns["time_s"]
    errors: dict[str, NDArray[np.float64]] = {}
    if all(c in columns and cmd in columns for c, cmd in POSITION_ERROR):
        diffs = [columns[c] - columns[cmd] for c, cmd in POSITION_ERROR]
        errors["position_error_m"] = np.sqrt(sum(d * d for d in diffs))
    if "eta_eps4" in columns:
        errors["attitude_error_deg"] = np.degrees(
            2.0 * np.arccos(np.clip(np.abs(columns["eta_eps4"]), 0.0, 1.0))
        )
    for name in ("x_error_m", "z_error_m"):
        if name in columns:
            errors[name] = columns[name]
    metrics: dict[str, Any] = {name: _stats(e) for name, e in errors.items()}
    if "reference_lag_s" in columns:  # a paced reference (ReferencePace): how late it ran
        metrics["reference_lag_s"] = float(columns["reference_lag_s"][-1])
    if "attitude_error_deg" in errors:
        metrics["attitude_error_deg"]["settled_s"] = settling_time(
            time, errors["attitude_error_deg"], SETTLED_DEG
        )
    if segments and errors:
        rows = []
        start = 0.0
        for i, (label, end) in enumerate(segments):
            inside = (time >= start) & (time <= end) if i else (time <= end)
            if np.any(inside):
                row: dict[str, Any] = {"index": i, "name": label, "start_s": start, "end_s": end}
                row.update({name: _stats(e[inside]) for name, e in errors.items()})
                rows.append(row)
            start = end
        metrics["segments"] = rows
    return metrics


def estimation_metrics(columns: Mapping[str, NDArray[np.float64]]) -> dict[str, Any]:
    """RMS, max and final errors of the estimate against the truth (empty without an
    estimator): position (distance, m, and its horizontal and vertical parts), speed (m/s),
    attitude (angle, deg)."""
    if "est_error_north_m" not in columns:
        return {}
    north, east, down = (columns[f"est_error_{a}_m"] for a in ("north", "east", "down"))
    return {
        "position_m": _stats(np.sqrt(north**2 + east**2 + down**2)),
        "horizontal_m": _stats(np.hypot(north, east)),
        "vertical_m": _stats(down),
        "velocity_m_s": _stats(columns["est_error_speed_m_s"]),
        "attitude_deg": _stats(columns["est_error_attitude_deg"]),
    }


def _clean(value: Any) -> Any:
    """JSON without NaN (as null) and with plain Python numbers."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def write_summary(path: Path, summary: Mapping[str, Any]) -> Path:
    path.write_text(json.dumps(_clean(dict(summary)), indent=2) + "\n", encoding="utf-8")
    return path


def write_csv(path: Path, names: tuple[str, ...], table: NDArray[np.float64]) -> Path:
    """One column per signal, header of names (units and frames in them), full precision."""
    np.savetxt(path, table, delimiter=",", header=",".join(names), comments="", fmt="%.10g")
    return path
