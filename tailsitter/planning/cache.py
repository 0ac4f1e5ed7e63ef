"""Plans on disk, under a fingerprint of everything that shapes them.

The fingerprint is a SHA-256 over: the vehicle as designed (every parameter), the section
curves and their Reynolds number, the path (its segments and start), the window, the planner's
settings, the tracker's weights and control period, what shaped the starting guess (the
policy that flew it, for a transition back), and the source of the code that computes
a plan (this package and the compiled strips), so that changing any of them plans again and
changing nothing reuses the file. The cache folder is ``$TAILSITTER_CACHE_DIR`` or
``$XDG_CACHE_HOME/tailsitter`` (``~/.cache/tailsitter``), then ``plans/``; files are written
under a temporary name and renamed, so a reader never sees half a plan.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from tailsitter import schema
from tailsitter.aero import native_strips
from tailsitter.paths import LongitudinalPath, segment_as_table
from tailsitter.planning.plan import Plan

_SOURCES = (
    "pitch_plane.py",
    "ilqr.py",
    "problem.py",
    "planner.py",
    "plan.py",
    "settings.py",
    "cache.py",
    "warm_start.py",
)


def cache_dir() -> Path:
    """Where plans are kept (see the module notes)."""
    root = os.environ.get("TAILSITTER_CACHE_DIR")
    if root:
        return Path(root) / "plans"
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "tailsitter" / "plans"


def source_digest(files: Iterable[Path]) -> str:
    """A SHA-256 over the files' names and bytes, in the order given."""
    h = hashlib.sha256()
    for source in files:
        h.update(source.name.encode())
        h.update(source.read_bytes())
    return h.hexdigest()


def _code_digest() -> str:
    here = Path(__file__).parent
    return source_digest([*(here / name for name in _SOURCES), Path(native_strips.__file__)])


def fingerprint(
    vehicle: Any,
    section: dict[str, Any],
    path: LongitudinalPath,
    window: Any,
    settings: Any,
    tracker: Any,
    control_s: float,
    guess: Mapping[str, Any] | None = None,
) -> str:
    """The hex digest naming a plan (see the module notes); ``guess``: what else shaped its
    starting guess (the policy that flew it)."""
    content = {
        "guess": dict(guess or {}),
        "vehicle": schema.as_table(vehicle, omit_none=True),
        "section": section,
        "path": {
            "segments": [segment_as_table(s) for s in path.segments],
            "start_m": list(path.start_m),
            "start_velocity_m_s": list(path.start_velocity_m_s),
        },
        "window": dataclasses.asdict(window),
        "settings": schema.as_table(settings),
        "tracker": {
            k: v for k, v in schema.as_table(tracker).items() if k not in getattr(tracker, "TICK_ONLY", ())
        },
        "control_s": control_s,
        "code": _code_digest(),
    }
    text = json.dumps(content, sort_keys=True, default=list)
    return hashlib.sha256(text.encode()).hexdigest()


def load(key: str, folder: Path | None = None) -> Plan | None:
    """The cached plan of ``key``, or None (absent, or unreadable: then it is planned again)."""
    path = (cache_dir() if folder is None else folder) / f"{key}.npz"
    if not path.exists():
        return None
    try:
        return Plan.load(path)
    except ValueError:
        return None


def store(key: str, plan: Plan, folder: Path | None = None) -> Path | None:
    """Keep ``plan`` under ``key``; None if the cache cannot be written (the plan still flies)."""
    target = (cache_dir() if folder is None else folder) / f"{key}.npz"
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        partial = target.with_name(f".{target.name}.{os.getpid()}.partial")
        plan.save(partial)
        os.replace(partial, target)
    except OSError:
        return None
    return target
