"""Monte Carlo sweeps: one base scenario flown many times, each run with its own sampled
values of any ``--set`` key and its own seed (``tailsitter sweep FILE``).

One file, one job:

- :mod:`.spec`: the sweep file's schema, loading and validation (:func:`load_sweep`);
- :mod:`.sampling`: each run's values and seed from the master seed and its index;
- :mod:`.work`: the unit of work (a chunk of runs, flown as a batch when it can be) and the
  contract of a backend;
- :mod:`.local`: this process or a pool of processes; :mod:`.ray_backend`: a Ray cluster;
- :mod:`.results`: the table of runs (Parquet and CSV); :mod:`.stats`: the success rate's
  Wilson interval and the percentiles; :mod:`.plots`: the figures; :mod:`.replay`: a failed
  run's scenario file; :mod:`.progress`: the progress bar or lines;
- :mod:`.driver`: a sweep start to end (:func:`run_sweep`), resumable.
"""

from tailsitter.sweep.driver import SweepResult, run_sweep
from tailsitter.sweep.local import LocalBackend
from tailsitter.sweep.ray_backend import RayBackend
from tailsitter.sweep.spec import Sweep, builtin_sweeps, load_sweep, resolve_sweep

__all__ = [
    "LocalBackend",
    "RayBackend",
    "Sweep",
    "SweepResult",
    "builtin_sweeps",
    "load_sweep",
    "resolve_sweep",
    "run_sweep",
]
