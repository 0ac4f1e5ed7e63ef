"""The ``tailsitter`` command.

    tailsitter run [SCENARIO] [--out DIR] [--overwrite] [--set key=value ...] [--seed N] [--no-plot]
    tailsitter list
    tailsitter check FILE
    tailsitter replay RUN [--web]
    tailsitter vehicle [NAME|FILE] [--export FILE.xml]
    tailsitter sections [--out FILE.png]
    tailsitter corridor [NAME|FILE] [--out FILE.png] [--flight-paths DEG,...] [--reynolds RE]
    tailsitter plan SCENARIO [--out DIR] [--overwrite] [--set key=value ...] [--no-cache]
    tailsitter sweep FILE [--out DIR] [--set key=value ...] [--runs N] [--workers N] [--threads T]
                          [--backend local|ray] [--address ADDR] [--resume] [--keep-failures]
                          [--no-plot]

Exit status: 0 ok, 1 the flight crashed or diverged, 2 bad input, 3 an output could not be
written (full disk, folder gone; the others are), 130 interrupted. Bad input is one line on
stderr naming the file, the key and what was expected; never a traceback.

A flight that ends ok is judged by its scenario's success criteria (the ``[success]`` table,
tailsitter/criteria.py): the line says ``ok, success criteria met`` or ``ok, criteria
failed: ...`` and summary.json's ``success`` says which; the exit status is 0 either way
(it says whether the flight flew, as it always has; how well is the criteria's to say).
A sweep's success rate counts the runs that ended ok and met the criteria.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import importlib
import os
import re
import shlex
import signal
import socket
import subprocess
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any, TextIO

from tailsitter.criteria import describe
from tailsitter.errors import InputError, fast_path_lines
from tailsitter.recording.run_folder import OutputError

if TYPE_CHECKING:
    from tailsitter.planning import TransitionWindow
    from tailsitter.scenario import Scenario

BAD_INPUT = 2
OUTPUT_WRITE_FAILED = 3  # as tailsitter.runner.OUTPUT_FAILED: an output could not be written
INTERRUPTED = 130
BROKEN_PIPE = 141  # 128 + SIGPIPE, what a shell reports for a writer whose reader left


class _ArgumentParser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(BAD_INPUT, f"{self.prog}: {message}\n")


class Progress:
    """Progress of a long computation on stderr: on a terminal a tqdm bar with an ETA (the bar
    ``tailsitter sweep`` draws too); elsewhere (CI, ``| tee``) a plain line at every tenth of
    the way."""

    def __init__(self, label: str, stream: TextIO, unit: str | None = "s"):
        self._label = label
        self._unit = unit  # of the progress's values: shown as "t = 2.0 / 5.0 s"; None: hidden
        self._stream = stream
        self._tty = stream.isatty()
        self._tenth = 0
        self._bar: Any = None

    def __call__(self, t: float, total: float) -> None:
        fraction = min(max(t / total, 0.0), 1.0) if total > 0 else 1.0
        if self._tty:
            if self._bar is None:
                self._bar = self._new_bar(total)
            self._bar.update(min(max(t, 0.0), total) - self._bar.n)
            return
        tenth = int(fraction * 10.0 + 1e-9)
        if tenth > self._tenth:
            self._tenth = tenth
            where = f"  t = {t:.1f} / {total:.1f} {self._unit}" if self._unit else ""
            self._stream.write(f"{self._label}: {fraction:4.0%}{where}\n")
            self._stream.flush()

    def _new_bar(self, total: float) -> Any:
        # Imported by name: tqdm ships no type hints (its bar is Any here either way).
        tqdm = importlib.import_module("tqdm").tqdm
        where = f"  t = {{n:.1f}} / {{total:.1f}} {self._unit}" if self._unit else ""
        return tqdm(
            total=total,
            desc=self._label,
            file=self._stream,
            dynamic_ncols=True,
            mininterval=0.1,
            bar_format="{desc} {percentage:3.0f}%|{bar}|" + where + "  ETA {remaining}",
        )

    def stage(self, what: str) -> None:
        """What follows the progress, on a line of its own (``writing the outputs ...``)."""
        self.done()
        self._stream.write(f"{self._label}: {what} ...\n")
        self._stream.flush()

    def done(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def _default_out(name: str) -> Path:
    """``runs/<name>-<time>``: a folder in runs/, whatever the name holds (any character but
    letters, digits, ``_ . -`` becomes ``_``, as does ``..``; leading dots are dropped). Sweep
    names are validated at load; scenario names are not."""
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    kept = "".join(c if c.isascii() and (c.isalnum() or c in "_.-") else "_" for c in name)
    safe = kept.replace("..", "__").lstrip(".") or "run"
    out = Path("runs") / f"{safe}-{stamp}"
    n = 1
    while out.exists():
        n += 1
        out = Path("runs") / f"{safe}-{stamp}-{n}"
    return out


def _window_label(name: str, window: TransitionWindow) -> str:
    """``NAME transition 87-103 s``: a planned transition as the commands name it."""
    return f"{name} {window.name} {window.segment_start_s:g}-{window.segment_end_s:g} s"


def _stage_printer(name: str) -> Callable[[TransitionWindow, str, int, float], None]:
    """The planner's progress as a line per stage of each window (``NAME transition 87-103 s:
    guide 2000 ...``) on stderr."""
    seen: dict[TransitionWindow, str] = {}

    def tick(window: TransitionWindow, stage: str, iteration: int, value: float) -> None:
        if seen.get(window) != stage:
            seen[window] = stage
            print(f"{_window_label(name, window)}: {stage} ...", file=sys.stderr, flush=True)

    return tick


def _plan_ahead(scenario: Scenario) -> None:
    """Plan (or read from the cache) the transitions a run of ``scenario`` flies, with the
    planner's stages on stderr, before the run builds its policy on the same plans. The plant
    is built first: a vehicle it refuses is named in one line, not planned on."""
    from tailsitter import policies, runner

    runner.build_simulator(scenario)
    with contextlib.suppress(ValueError, ArithmeticError):  # the run builds them again, and says why
        policies.transition_plans(scenario, scenario.vehicle_params(), progress=_stage_printer(scenario.name))


def _cmd_run(args: argparse.Namespace) -> int:
    from tailsitter.runner import EXIT_CODES, OUTPUT_FAILED, run
    from tailsitter.scenario import DEFAULT_SCENARIO, load_scenario

    scenario = load_scenario(args.scenario or DEFAULT_SCENARIO, args.set, args.seed)
    out = Path(args.out) if args.out else _default_out(scenario.name)
    if scenario.controller.plans_any:
        _plan_ahead(scenario)  # minutes the first time: said, not silent (then from the cache)
    progress = Progress(scenario.name, sys.stderr)
    result = run(  # it stops the flight on Ctrl-C or SIGTERM and still writes the outputs
        scenario,
        out,
        plot=False if args.no_plot else None,
        progress=progress,
        overwrite=args.overwrite,
        stage=progress.stage,
    )
    progress.done()
    s = result.summary
    metric = _headline(scenario.controller.kind, s["tracking"])
    print(
        f"{scenario.name}: {_outcome(result.status, result.message, s['success'])}; "
        f"{s['simulated_time_s']:.1f} s simulated in {s['wall_time_s']:.1f} s "
        f"({s['real_time_factor']:.0f}x real time){metric}; outputs in {out}"
    )
    if result.output_errors:
        more = len(result.output_errors) - 1
        print(
            f"tailsitter: {result.output_errors[0]}" + (f" (and {more} more)" if more else ""),
            file=sys.stderr,
        )
        return OUTPUT_FAILED
    return EXIT_CODES[result.status]


def _outcome(status: str, message: str, success: dict[str, Any]) -> str:
    """The status, and for a flight that ended ok its success criteria's verdict: ``ok,
    criteria failed: position error max 7.66 m > 1 m; completed 45 s`` or ``ok, completed 45
    s, success criteria met (2 of 2)`` (nothing more without criteria)."""
    verdict = describe(success) if status == "ok" else ""
    if verdict.startswith("criteria failed"):
        return f"{status}, {verdict}; {message}"
    return f"{status}, {message}" + (f", {verdict}" if verdict else "")


def _headline(kind: str, tracking: dict[str, Any]) -> str:
    """The metric that matters for the kind of run: the path errors of a transition, the
    recovery time of an attitude hold, the position error of a hover flight."""
    if kind == "trajectory" and "x_error_m" in tracking:
        x, z = tracking["x_error_m"], tracking["z_error_m"]
        return (
            f"; path error max |x| {x['max']:.3g} m, |z| {z['max']:.3g} m "
            f"(rms {x['rms']:.3g} m, {z['rms']:.3g} m)"
        )
    if kind == "attitude_hold" and "attitude_error_deg" in tracking:
        a = tracking["attitude_error_deg"]
        settled = a.get("settled_s")
        within = f"within 5 deg from t = {settled:.2f} s" if settled == settled else "not within 5 deg"
        return f"; attitude error {a['max']:.3g} deg at most, {within}, {a['final']:.2g} deg at the end"
    if "position_error_m" in tracking:
        p = tracking["position_error_m"]
        return f"; position error rms {p['rms']:.3g} m, max {p['max']:.3g} m"
    return ""


def _cmd_list(args: argparse.Namespace) -> int:
    from tailsitter.scenario import DEFAULT_SCENARIO, builtin_scenarios, load_scenario

    for path in builtin_scenarios():
        scenario = load_scenario(path)
        mark = " (default)" if path.stem == DEFAULT_SCENARIO else ""
        print(f"{path.stem:24s} {headline(scenario.description)}{mark}")
    return 0


# Abbreviations whose full stop ends no sentence ("Sec. II", "Knoebel et al. (2006)").
_ABBREVIATIONS = ("al", "Fig", "Figs", "Eq", "Eqs", "Sec", "e.g", "i.e", "cf", "vs", "approx")


def headline(description: str) -> str:
    """A description's first sentence (to the first full stop followed by a capital, other
    than an abbreviation's), or of that sentence its lead up to a ``": "`` (``Reproduces Fig.
    4 of ...: a 45 s hover ...``): never a cut inside a later sentence."""
    text = " ".join(description.split())
    end = len(text)
    for match in re.finditer(r"\.\s+(?=[A-Z])", text):
        word = text[: match.start()].rsplit(" ", 1)[-1].lstrip("(")
        if word not in _ABBREVIATIONS:
            end = match.start() + 1
            break
    sentence = text[:end]
    lead, colon, _ = sentence.partition(": ")
    return lead if colon else sentence


def _cmd_check(args: argparse.Namespace) -> int:
    from tailsitter.runner import check_flight
    from tailsitter.scenario import load_scenario

    scenario = load_scenario(args.file, args.set, args.seed)
    if scenario.controller.plans_any:
        _plan_ahead(scenario)  # building the flight plans it: said, not silent
    check_flight(scenario, Path(args.out) if args.out else None, overwrite=args.overwrite)
    sim, reference = scenario.simulation, scenario.reference
    plant = "the point-mass model" if sim.plant == "longitudinal" else f"{sim.aero} aerodynamics"
    legs = (
        f"{len(reference.segments)} path segments"
        if reference.segments
        else f"{len(reference.waypoints)} waypoints"
    )
    criteria = len(scenario.success.bounds())
    print(
        f"{args.file}: ok ({scenario.name}: {sim.duration_s:g} s, "
        f"{scenario.controller.kind} controller, {plant}, {legs}, {criteria} success criteria; "
        "built, not flown)"
    )
    return 0


def _cmd_replay(args: argparse.Namespace) -> int:
    run = Path(args.run)
    path = run / "recording.rrd" if run.is_dir() else run
    if not path.is_file():
        raise InputError(str(run), None, "no recording here (expected a run folder or an .rrd file)")
    viewer = [sys.executable, "-m", "rerun", "--bind", "127.0.0.1"]  # localhost, not 0.0.0.0
    env = dict(os.environ)
    if args.web:
        if not 1 <= args.port <= 65534:
            raise InputError(
                "--port", None, f"{args.port}: expected 1..65534 (the recording uses --port + 1)"
            )
        for port in (args.port, args.port + 1):
            _check_port_free(port)
        from urllib.parse import quote

        from tailsitter.recording.serve import RecordingServer

        # The viewer on --port reads the recording from our own server on --port + 1 (see
        # tailsitter.recording.serve for why not from rerun's).
        try:
            server = RecordingServer(path, args.port + 1, origin=f"http://127.0.0.1:{args.port}")
        except OSError:  # taken since it was checked
            raise InputError(
                "--port",
                None,
                f"port {args.port + 1} is in use: expected a free one (the recording uses port + 1)",
            ) from None
        with server:
            cmd = [*viewer, "--serve-web", server.url, "--web-viewer-port", str(args.port)]
            env.setdefault("RUST_LOG", "warn")  # one URL, ours, not the viewer's own beside it
            page = f"http://127.0.0.1:{args.port}?url={quote(server.url, safe='')}"
            print(f"serving {path} at {page} (Ctrl-C to stop)", flush=True)
            return _supervise(cmd, env)
    if sys.platform.startswith("linux") and not (env.get("DISPLAY") or env.get("WAYLAND_DISPLAY")):
        raise InputError(
            "replay", None, "no display here (DISPLAY is not set): use --web to view it in a browser"
        )
    return _supervise([*viewer, str(path)], env)


def _check_port_free(port: int) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        # As a server binds (a port in TIME_WAIT after the last replay is free to it).
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind(("127.0.0.1", port))
        except OSError:
            raise InputError(
                "--port", None, f"port {port} is in use: expected a free one (the recording uses port + 1)"
            ) from None


def _supervise(cmd: list[str], env: dict[str, str]) -> int:
    """Run the viewer until it exits; a Ctrl-C or SIGTERM stops it too (never left orphaned,
    holding its ports)."""

    def stop(signum: int, frame: FrameType | None) -> None:
        raise KeyboardInterrupt

    # Its own process group: `python -m rerun` starts the viewer binary as a further child,
    # which stopping the wrapper alone would orphan. The handler goes in first, and while the
    # group is stopped further signals are ignored, so that neither can leave it running.
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    signal.signal(signal.SIGTERM, stop)
    child: subprocess.Popen[bytes] | None = None
    try:
        child = subprocess.Popen(cmd, env=env, start_new_session=True)
        return child.wait()
    except KeyboardInterrupt:
        return INTERRUPTED
    finally:
        for s in previous:
            signal.signal(s, signal.SIG_IGN)
        if child is not None and child.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(child.pid, signal.SIGTERM)
            try:
                child.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(child.pid, signal.SIGKILL)
                child.wait()
        for s, handler in previous.items():
            signal.signal(s, handler)


def _cmd_vehicle(args: argparse.Namespace) -> int:
    from tailsitter import resources, schema
    from tailsitter.errors import VehicleError
    from tailsitter.params import load_vehicle
    from tailsitter.plant.model import build_model, build_spec
    from tailsitter.vehicle_report import describe

    export = _output_file(args.export, "--export", (".xml",)) if args.export else None
    params = load_vehicle(args.vehicle)
    path = resources.vehicle_path(args.vehicle)
    try:  # what a run would refuse when it builds the vehicle, said now (and before any line)
        build_model(params)
        text = describe(params)
    except VehicleError as error:
        line = schema.locate(path.read_text(encoding="utf-8"), error.key, exact=True)
        raise InputError(str(path), error.key, error.message, line) from None
    except ValueError as error:
        raise InputError(str(path), None, f"cannot build this vehicle: {error}") from None
    print(text)
    if export is not None:
        try:
            export.write_text(build_spec(params).to_xml(), encoding="utf-8")
        except OSError as error:
            raise InputError("--export", None, f"{args.export!r}: cannot write ({error.strerror})") from None
        print(f"compiled MJCF written to {export}")
    return 0


def _output_file(name: str, flag: str, suffixes: Sequence[str]) -> Path:
    """An output file's path, checked before any work: one of ``suffixes``, in a folder that
    exists, not a folder itself."""
    path = Path(name)
    if path.suffix.lower() not in suffixes:
        endings = ", ".join(sorted(suffixes))
        raise InputError(flag, None, f"{name!r}: expected a file ending in one of {endings}")
    if not path.parent.is_dir():
        raise InputError(flag, None, f"{name!r}: the folder {str(path.parent)!r} does not exist")
    if path.is_dir():
        raise InputError(flag, None, f"{name!r} is a folder: expected a file")
    return path


@contextlib.contextmanager
def _writing(name: str, flag: str) -> Iterator[None]:
    """An output file's write failing (permission, full disk): one line naming the flag, exit 3."""
    try:
        yield
    except OSError as error:
        raise OutputError(f"{flag}: {name!r}: not written ({error.strerror or error})") from None


def _figure_file(name: str, flag: str) -> Path:
    """A figure's output path: a format matplotlib writes (:func:`_output_file`)."""
    from matplotlib.figure import Figure

    kinds = Figure().canvas.get_supported_filetypes()
    return _output_file(name, flag, tuple(f".{kind}" for kind in kinds))


def _cmd_sections(args: argparse.Namespace) -> int:
    from tailsitter.figures.sections import plot_section_curves

    with _writing(args.out, "--out"):
        path = plot_section_curves(_figure_file(args.out, "--out"))
    print(f"section curves written to {path}")
    return 0


def _flight_paths(text: str) -> tuple[float, ...]:
    try:
        angles = tuple(float(a) for a in text.split(","))
    except ValueError:
        raise InputError("--flight-paths", None, f"{text!r}: expected degrees separated by commas") from None
    if not angles or any(not -60.0 <= a <= 60.0 for a in angles):
        raise InputError("--flight-paths", None, f"{text!r}: expected angles within -60..60 deg")
    return angles


def _cmd_corridor(args: argparse.Namespace) -> int:
    import math

    import numpy as np

    from tailsitter.aero.corridor import describe_corridor, transition_corridor
    from tailsitter.aero.sections import section_curves
    from tailsitter.aero.segments import SegmentModel
    from tailsitter.figures.corridor import plot_corridor
    from tailsitter.params import load_vehicle

    out = _figure_file(args.out, "--out")
    angles = _flight_paths(args.flight_paths)
    if not 1e4 <= args.reynolds <= 1e7:
        raise InputError("--reynolds", None, f"{args.reynolds:g}: expected 1e4..1e7 (the data's range)")
    params = load_vehicle(args.vehicle)
    model = SegmentModel.from_vehicle(params, section_curves("naca0012", reynolds=args.reynolds))
    progress = Progress("corridor", sys.stderr, unit=None)
    corridor = transition_corridor(
        params,
        model,
        np.arange(0.0, 15.0 + 1e-9, 0.5),
        tuple(math.radians(a) for a in angles),
        progress=lambda done, total: progress(done, total),
    )
    progress.done()
    print(describe_corridor(corridor))
    with _writing(args.out, "--out"):
        plot_corridor(
            out, corridor, title=f"{params.name}: transition corridor (NACA 0012, Re {args.reynolds:.2g})"
        )
    print(f"corridor figure written to {out}")
    return 0


def _cmd_plan(args: argparse.Namespace) -> int:
    """Plan every transition of a scenario (tailsitter.planning): the table, the figure, a
    summary, and the predicted worst errors on stdout."""
    import dataclasses
    import json
    import time

    from tailsitter import policies
    from tailsitter.figures.plan import plot_plans
    from tailsitter.planning import transition_windows
    from tailsitter.planning.cache import cache_dir
    from tailsitter.recording.run_folder import RunFolder
    from tailsitter.scenario import load_scenario

    scenario = load_scenario(args.scenario, args.set)
    c = scenario.controller
    if c.kind != "trajectory" or c.trajectory.generator != "strip_model":
        raise InputError(
            scenario.source or args.scenario,
            "controller.trajectory.generator",
            'tailsitter plan plans the strip model\'s transitions: expected kind = "trajectory" '
            'with generator = "strip_model"',
        )
    path = scenario.reference.path()
    windows = transition_windows(path, c.planner)
    if not windows:
        raise InputError(
            scenario.source or args.scenario,
            "reference.segments",
            'no transition to plan: expected a "transition" or "transition_back" segment',
        )
    scenario = dataclasses.replace(
        scenario, controller=dataclasses.replace(c, transition="planned", transition_back="planned")
    )
    out = Path(args.out) if args.out else _default_out(f"{scenario.name}-plan")
    folder = RunFolder.claim(out, overwrite=args.overwrite)
    try:
        params = scenario.vehicle_params()
        began = time.perf_counter()
        tick = _stage_printer(scenario.name)
        plans = policies.transition_plans(scenario, params, use_cache=not args.no_cache, progress=tick)
        print(f"{scenario.name}: saving the plans ...", file=sys.stderr, flush=True)
        rows: list[str] = []
        summary: dict[str, object] = {"scenario": scenario.name, "cache": str(cache_dir()), "transitions": []}
        for i, plan in enumerate(plans):
            table = plan.table().splitlines()
            if i == 0:
                rows.append("transition," + table[0])
            rows.extend(f"{i + 1}," + line for line in table[1:])
            ex, ez = plan.predicted_errors_m()
            sx, sz = plan.predicted_errors_m(plan.window.segment_start_s, plan.window.segment_end_s)
            cached = bool(plan.info.get("from_cache"))
            entry = {
                "window": dataclasses.asdict(plan.window),
                "predicted_worst_error_m": {"window": {"x": ex, "z": ez}, "segment": {"x": sx, "z": sz}},
                "stages": plan.info.get("stages"),
                "planning_s": plan.info.get("planning_s"),
                "fingerprint": plan.info.get("fingerprint"),
            }
            offset = plan.info.get("clock_offset_s")
            timing = ""
            if offset is not None:  # free timing: the errors are to the path at the plan's clock
                entry["clock_offset_s"] = offset
                timing = f", to the path at the plan's own clock (at most {offset:.2f} s off its time)"
            summary["transitions"].append(entry)  # type: ignore[attr-defined]
            print(
                f"{_window_label(scenario.name, plan.window)} (window {plan.start_s:g}-{plan.end_s:g} s): "
                "predicted worst "
                f"|x| {sx:.2f} m, |z| {sz:.2f} m in the segment, {ex:.2f} / {ez:.2f} m in the window"
                + timing
                + (" (from the cache)" if cached else f" (planned in {plan.info['planning_s']:.0f} s)")
            )
        summary["wall_time_s"] = time.perf_counter() - began
        folder.partial("plan.csv").write_text("\n".join(rows) + "\n")
        folder.commit("plan.csv")
        folder.partial("plan.json").write_text(json.dumps(summary, indent=2, default=float) + "\n")
        folder.commit("plan.json")
        gap = _level_gap(params, policies.segment_model(scenario, params))
        plot_plans(
            folder.partial("plan.png"), plans, gap_m_s=gap, title=f"{scenario.name}: planned transitions"
        )
        folder.commit("plan.png")
    finally:
        folder.release()
    print(f"{scenario.name}: plans in {out} (plan.csv, plan.json, plan.png)")
    return 0


def _level_gap(params: Any, model: Any) -> tuple[float, float] | None:
    """The corridor's level-flight gap (its two branches' speeds), for the plan's figure."""
    from tailsitter.aero.corridor import gap_ends

    ends = gap_ends(params, model, 0.0)
    return None if ends is None else (ends.thrust_borne.speed_m_s, ends.wing_borne.speed_m_s)


def _cmd_sweep(args: argparse.Namespace) -> int:
    """A Monte Carlo sweep (tailsitter.sweep): the runs missing from --out flown locally or on
    Ray, the table, summary and plots written as they finish; 0 when every run is in the
    table (whatever each run's status), 130 interrupted (resumable), 1 runs a backend could
    make no row of (the built-in ones make a row of every run)."""
    from tailsitter.sweep import LocalBackend, RayBackend, load_sweep, run_sweep
    from tailsitter.sweep.driver import summary_line
    from tailsitter.sweep.work import Backend

    if args.workers is not None and args.workers < 1:
        raise InputError("--workers", None, f"{args.workers}: expected 1 or more")
    if args.threads is not None and args.threads < 1:
        raise InputError("--threads", None, f"{args.threads}: expected 1 or more")
    if args.backend == "ray":
        for flag, value in (("--workers", args.workers), ("--threads", args.threads)):
            if value is not None:
                raise InputError(
                    flag,
                    None,
                    "a local backend's setting: expected without --backend ray (Ray uses every CPU)",
                )
    if args.address is not None and args.backend != "ray":
        raise InputError("--address", None, "a Ray cluster's address: expected with --backend ray")
    if args.resume and not args.out:
        raise InputError("--resume", None, "expected --out DIR: the folder of the sweep to continue")
    if args.runs is not None and args.runs < 1:
        raise InputError("--runs", None, f"{args.runs}: expected 1 or more")
    sweep = load_sweep(args.file, args.overrides, args.runs)
    out = Path(args.out) if args.out else _default_out(sweep.name)
    backend: Backend = (
        RayBackend(args.address)
        if args.backend == "ray"
        else LocalBackend(args.workers or os.cpu_count() or 1, args.threads or 1)
    )
    result = run_sweep(
        sweep, out, backend, resume=args.resume, keep_failures=args.keep_failures, plot=not args.no_plot
    )
    print(summary_line(sweep, result))
    flags = "".join(f" --set {shlex.quote(item)}" for item in args.overrides)
    flags += f" --runs {args.runs}" if args.runs is not None else ""
    again = f"tailsitter sweep {shlex.quote(str(args.file))}{flags} --out {shlex.quote(str(out))} --resume"
    if result.interrupted:
        print(f"tailsitter: interrupted; the runs flown are kept, continue with: {again}", file=sys.stderr)
        return INTERRUPTED
    if result.lost:
        print(f"tailsitter: {result.lost} runs have no row; fly them with: {again}", file=sys.stderr)
        return 1
    return 0


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("tailsitter")
    except PackageNotFoundError:  # a source tree that is not installed
        return "unknown"


def _parser() -> argparse.ArgumentParser:
    parser = _ArgumentParser(prog="tailsitter", description="MuJoCo sandbox for miniature tailsitter UAVs.")
    parser.add_argument("--version", action="version", version=f"tailsitter {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_ArgumentParser)

    run = sub.add_parser("run", help="fly a scenario and write its recording, CSV, summary and figure")
    run.add_argument(
        "scenario", nargs="?", help="a built-in scenario name or a .toml file (default: fig4_hover)"
    )
    run.add_argument("--out", help="output folder (default: runs/<scenario>-<timestamp>)")
    run.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario key, e.g. --set simulation.duration_s=10",
    )
    run.add_argument("--seed", type=int, help="override simulation.seed")
    run.add_argument("--no-plot", action="store_true", help="skip the PNG figure")
    run.add_argument(
        "--overwrite", action="store_true", help="replace an earlier run's outputs in --out (else refused)"
    )
    run.set_defaults(handler=_cmd_run)

    sub.add_parser("list", help="the built-in scenarios").set_defaults(handler=_cmd_list)

    check = sub.add_parser(
        "check", help="build everything a run builds (vehicle, model, policy, --out), without flying"
    )
    check.add_argument("file")
    check.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    check.add_argument("--seed", type=int, help="override simulation.seed")
    check.add_argument("--out", help="also check that this output folder is usable")
    check.add_argument("--overwrite", action="store_true", help="with --out: a used folder is fine")
    check.set_defaults(handler=_cmd_check)

    replay = sub.add_parser("replay", help="open a run's recording in the Rerun viewer")
    replay.add_argument("run", help="a run folder or an .rrd file")
    replay.add_argument("--web", action="store_true", help="serve the web viewer on localhost instead")
    replay.add_argument(
        "--port", type=int, default=9090, help="web viewer port (the recording is served on port + 1)"
    )
    replay.set_defaults(handler=_cmd_replay)

    vehicle = sub.add_parser("vehicle", help="a vehicle's parameters and what follows from them")
    vehicle.add_argument("vehicle", nargs="?", default="pogo", help="a built-in name or a .toml file")
    vehicle.add_argument("--export", metavar="FILE.xml", help="also write the compiled MJCF model")
    vehicle.set_defaults(handler=_cmd_vehicle)

    sections = sub.add_parser("sections", help="plot the section lift and drag curves against the data")
    sections.add_argument("--out", default="section_curves.png")
    sections.set_defaults(handler=_cmd_sections)

    corridor = sub.add_parser(
        "corridor", help="the steady flights from hover to cruise, their margins and the gaps"
    )
    corridor.add_argument("vehicle", nargs="?", default="pogo", help="a built-in name or a .toml file")
    corridor.add_argument("--out", default="corridor.png")
    corridor.add_argument(
        "--flight-paths", default="-10,0,10,20,45", help="flight-path angles, deg (default: -10,0,10,20,45)"
    )
    corridor.add_argument("--reynolds", type=float, default=3.6e5, help="the NACA 0012 table (default 3.6e5)")
    corridor.set_defaults(handler=_cmd_corridor)

    plan = sub.add_parser(
        "plan", help="optimise a scenario's transitions on the full model and write the plans and a figure"
    )
    plan.add_argument("scenario", help="a built-in scenario name or a .toml file")
    plan.add_argument("--out", help="output folder (default: runs/<scenario>-plan-<timestamp>)")
    plan.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="override a scenario key"
    )
    plan.add_argument(
        "--overwrite", action="store_true", help="replace earlier outputs in --out (else refused)"
    )
    plan.add_argument("--no-cache", action="store_true", help="plan again even where a cached plan exists")
    plan.set_defaults(handler=_cmd_plan)

    sweep = sub.add_parser(
        "sweep", help="a Monte Carlo sweep: one scenario flown many times with sampled values"
    )
    sweep.add_argument("file", help="a built-in sweep name (hover_robustness) or a sweep .toml file")
    sweep.add_argument("--out", help="output folder (default: runs/<sweep>-<timestamp>)")
    sweep.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="add to or replace the sweep file's [set] (every run's scenario key), e.g. "
        "--set controller.attitude.damping_ratio=[1.2,1.2,0.8]; repeatable",
    )
    sweep.add_argument("--runs", type=int, help="the number of runs (default: the file's)")
    sweep.add_argument(
        "--workers", type=int, help="local worker processes (default: the machine's cores; local backend)"
    )
    sweep.add_argument(
        "--threads", type=int, help="stepping threads of each worker's batch (default 1; local backend)"
    )
    sweep.add_argument("--backend", choices=("local", "ray"), default="local", help="where the runs fly")
    sweep.add_argument("--address", help="with --backend ray: the cluster (default: a local Ray)")
    sweep.add_argument("--resume", action="store_true", help="fly only the runs missing from --out")
    sweep.add_argument(
        "--keep-failures", action="store_true", help="each failed run's scenario in failures/, to replay"
    )
    sweep.add_argument("--no-plot", action="store_true", help="skip the plots")
    sweep.set_defaults(handler=_cmd_sweep)
    return parser


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM stops a command as Ctrl-C does (``KeyboardInterrupt``), so that whatever it
    holds is released on the way out: a run's or a sweep's folder lock (a SIGTERM during a
    sweep's set-up used to leave ``.tailsitter.lock`` behind). The runner and the sweep take
    both signals over while they fly. Main thread only, the previous handler restored."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum: int, frame: FrameType | None) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    if not (sys.argv[1:] if argv is None else argv):
        parser.print_help(sys.stderr)  # the commands, not just "the following arguments are required"
        return BAD_INPUT
    args = parser.parse_args(argv)
    handler: Callable[[argparse.Namespace], int] = args.handler
    try:
        with _sigterm_as_interrupt(), fast_path_lines(sys.stderr):  # a fast path not taken: one line
            code = handler(args)
        sys.stdout.flush()  # here, so that a reader gone away is caught below, not at exit
        return code
    except InputError as error:
        print(f"tailsitter: {error}", file=sys.stderr)
        return BAD_INPUT
    except OutputError as error:
        print(f"tailsitter: {error}", file=sys.stderr)
        return OUTPUT_WRITE_FAILED
    except KeyboardInterrupt:
        print("tailsitter: interrupted", file=sys.stderr)
        return INTERRUPTED
    except BrokenPipeError:
        # The reader went away (`tailsitter vehicle | head`): stop quietly, as a pipe's writer
        # killed by SIGPIPE would; stdout is pointed at devnull so its final flush is silent.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return BROKEN_PIPE


if __name__ == "__main__":
    sys.exit(main())
