"""The tailsitter command: outputs, one-line errors with exit status 2, Ctrl-C, the other commands."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import mujoco
import pytest

from tailsitter import cli, load_vehicle, resources
from tailsitter.aero.hover import HoverGeometry
from tailsitter.cli import main
from tailsitter.recording.run_folder import LOCK_NAME
from tailsitter.scenario import builtin_scenarios, load_scenario

FIG4 = next(p for p in builtin_scenarios() if p.stem == "fig4_hover")


def test_run_writes_every_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["run", "fig4_hover", "--out", str(tmp_path), "--set", "simulation.duration_s=3"])
    assert code == 0
    for name in ("recording.rrd", "timeseries.csv", "summary.json", "figure.png"):
        assert (tmp_path / name).is_file(), name
    captured = capsys.readouterr()
    assert captured.out.startswith("fig4_hover: ok, completed 3 s")
    assert json.loads((tmp_path / "summary.json").read_text())["simulated_time_s"] == pytest.approx(3.0)
    # The seconds after the progress's 100 % are said: the outputs being written, every one.
    lines = captured.err.splitlines()
    assert lines[-2].startswith("fig4_hover: 100%")
    written = "recording.rrd, timeseries.csv, figure.png, summary.json"
    assert lines[-1] == f"fig4_hover: writing the outputs ({written}) ..."
    assert sorted(written.split(", ")) == sorted(p.name for p in tmp_path.iterdir())


def test_no_plot_and_seed(tmp_path: Path) -> None:
    assert (
        main(
            [
                "run",
                "attitude_recovery",
                "--out",
                str(tmp_path),
                "--seed",
                "5",
                "--no-plot",
                "--set",
                "simulation.duration_s=1",
            ]
        )
        == 0
    )
    assert not (tmp_path / "figure.png").exists()
    assert json.loads((tmp_path / "summary.json").read_text())["seed"] == 5


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (
            ["run", "fig4_hover", "--set", "simulation.durration_s=3"],
            "--set: simulation.durration_s: unknown key",
        ),
        (["run", "fig4_hover", "--set", "simulation.duration_s=-3"], "expected a number > 0"),
        (["run", "no_such_scenario"], "no such built-in scenario"),
        (["run", "missing/file.toml"], "missing/file.toml: no such file"),
        (["check", "missing.toml"], "missing.toml: no such file"),
        (["vehicle", "gogo"], "unknown built-in vehicle 'gogo'"),
        (["replay", "nowhere"], "nowhere: no recording here"),
        (["run", "--seed", "abc"], "invalid int value"),
        (["fly"], "invalid choice"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    args: list[str], fragment: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = ["--out", str(tmp_path)] if args[0] == "run" and "--seed" not in args else []
    try:
        code = main([*args, *out])
    except SystemExit as stop:  # argparse's own errors exit from inside main
        code = int(stop.code or 0)
    assert code == 2
    err = capsys.readouterr().err
    assert fragment in err
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_malformed_file_and_bad_key_name_the_file_and_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(FIG4.read_text().replace("tilt_limit_deg = 20.0", "tilt_limit_deg = 120.0"))
    assert main(["check", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    line = next(i for i, t in enumerate(bad.read_text().splitlines(), 1) if "tilt_limit_deg = 120.0" in t)
    key = "controller.position.tilt_limit_deg"
    assert err == f"tailsitter: {bad}:{line}: {key}: expected a number > 0 and < 90, got 120.0"
    broken = tmp_path / "broken.toml"
    broken.write_text("[simulation\nduration_s = 3\n")
    assert main(["run", str(broken), "--out", str(tmp_path / "o")]) == 2
    assert "TOML syntax error" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()  # nothing half-run


def test_crash_exits_1(tmp_path: Path) -> None:
    code = main(
        [
            "run",
            "attitude_recovery",
            "--out",
            str(tmp_path),
            "--set",
            "initial.altitude_m=2",
            "--set",
            "initial.throttle=0",
            "--set",
            "initial.random_tilt_max_deg=0",
            "--set",
            "initial.tilt_deg=60",
            "--set",
            "controller.attitude.k1=[0.0, 0.0, 0.0]",
            "--set",
            "controller.attitude.k2=[0.0, 0.0, 0.0]",
        ]
    )
    assert code == 1
    assert json.loads((tmp_path / "summary.json").read_text())["status"] == "crashed"


def test_ctrl_c_exits_130_with_the_files_written(tmp_path: Path) -> None:
    """A real SIGINT to a real process, part way through a long run."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "tailsitter.cli",
            "run",
            "fig4_hover",
            "--out",
            str(tmp_path),
            "--set",
            "simulation.duration_s=600",
            "--no-plot",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
        cwd=tmp_path,  # the installed package, not a source tree on the path
    )
    deadline = time.monotonic() + 60
    while not (tmp_path / ".recording.partial.rrd").exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    time.sleep(1.5)  # well into the flight
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err.decode()
    assert b"interrupted at t =" in out
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    assert 0 < summary["simulated_time_s"] < 600
    assert summary["rows"] > 1


SHORT_RUN = ("--set", "simulation.duration_s=30", "--no-plot")


def test_run_says_it_plans_and_then_reads_the_plan_from_the_cache(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A run that reaches a planned transition plans it first with the planner's stages on
    stderr (minutes on fig7's settings: not silent), and a second run reads it from the
    cache without a word. A one-iteration plan (to 86 s: the tip-over's window starts at 84 s,
    the transition back's at 160 s is not reached, so it is not planned) keeps it quick."""
    monkeypatch.setenv("TAILSITTER_CACHE_DIR", str(tmp_path / "cache"))
    quick = [
        "--set", "simulation.duration_s=86",
        "--set", "controller.planner.iterations=1",
        "--set", "controller.planner.minimax_rounds=0",
        "--set", "controller.planner.guide_weights=[0.0]",
        "--no-plot",
    ]  # fmt: skip
    assert main(["run", "fig7_transition_6dof", "--out", str(tmp_path / "a"), *quick]) == 0
    first = capsys.readouterr().err
    assert "fig7_transition_6dof transition 87-103 s: guide 0 ..." in first
    assert "transition_back" not in first
    assert main(["run", "fig7_transition_6dof", "--out", str(tmp_path / "b"), *quick]) == 0
    assert "guide 0" not in capsys.readouterr().err
    assert len(list((tmp_path / "cache" / "plans").glob("*.npz"))) == 1  # the tip-over's only


def test_ctrl_c_while_a_run_is_built_exits_130_quietly(tmp_path: Path) -> None:
    """A real SIGINT as soon as the run's folder is claimed, while the flight is built (its
    kernels compiled or loaded from numba's cache, where llvmlite's ctypes callbacks used to
    swallow the KeyboardInterrupt and the flight flew on, exit 0): exit 130, no traceback nor
    ctypes' "Exception ignored", the lock released; what the folder holds, if anything, is a
    complete interrupted run."""
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "tailsitter.cli",
            "run",
            "fig7_transition_6dof",
            "--out",
            str(out),
            *SHORT_RUN,
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
        cwd=tmp_path,
    )
    deadline = time.monotonic() + 60
    while not (out / LOCK_NAME).exists() and time.monotonic() < deadline:
        time.sleep(0.005)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    text = err.decode()
    assert proc.returncode == 130, text
    assert "Traceback" not in text
    assert "Exception ignored" not in text
    assert not (out / LOCK_NAME).exists()
    if (out / "summary.json").exists():  # stopped at its first look: a run of one row
        assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"
    else:  # stopped while built: nothing flown, nothing left
        assert text.strip().splitlines()[-1] == "tailsitter: interrupted"
        assert not out.exists() or not any(out.iterdir())


def test_list_check_and_vehicle(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["list"]) == 0
    listed = capsys.readouterr().out
    for path in builtin_scenarios():
        assert path.stem in listed
    assert "(default)" in listed
    assert main(["check", str(FIG4)]) == 0
    assert ": ok (fig4_hover" in capsys.readouterr().out
    xml = tmp_path / "pogo.xml"
    assert main(["vehicle", "pogo", "--export", str(xml)]) == 0
    text = capsys.readouterr().out
    geometry = HoverGeometry.from_vehicle(load_vehicle("pogo"))  # its numbers are tested in test_aero_hover
    assert f"Len {geometry.len_m:.4f} m" in text
    assert f"Lr {geometry.lr_m:.4f} m" in text
    model = mujoco.MjModel.from_xml_path(str(xml))  # the export compiles on its own
    assert model.nu == 4


def test_list_shows_each_description_up_to_its_first_sentence_or_colon(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """Each built-in's line is its description's start, ending at a sentence's end or at the
    first sentence's ": ", never at a colon of a later sentence (hover_turbulence's used to be
    cut at "moderate: --set")."""
    assert main(["list"]) == 0
    lines = {line[:24].strip(): line[25:] for line in capsys.readouterr().out.splitlines()}
    for path in builtin_scenarios():
        text = " ".join(load_scenario(path).description.split())
        shown = lines[path.stem].removesuffix(" (default)")
        assert text.startswith(shown), path.stem
        rest = text[len(shown) :]
        assert rest == "" or rest.startswith((": ", " ")), (path.stem, rest[:20])
        assert rest == "" or shown.endswith(".") or rest.startswith(": "), path.stem
        assert ": " not in shown
    # Abbreviations end no sentence; a colon after the first sentence is not a lead.
    assert cli.headline("Hover (Sec. II, Eqs. 1-20) by Knoebel et al. (2006). Light: more.") == (
        "Hover (Sec. II, Eqs. 1-20) by Knoebel et al. (2006)."
    )
    assert cli.headline("Gust rejection in hover: the Pogo. More: this.") == "Gust rejection in hover"


def test_vehicle_refuses_a_vehicle_a_run_could_not_build(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`tailsitter vehicle` builds what a run builds: elevons or a rudder outside the
    slipstream (ds/2 = 0.2032 / sqrt(2) / 2 = 0.0718 m), or an inertia that leaves the airframe
    without its surfaces a negative moment (MuJoCo would refuse it), are one line naming the
    vehicle file, its line and key, exit 2; nothing printed on stdout."""
    pogo = resources.vehicle_path("pogo").read_text()
    cases = {
        "elevons.inner_m": ("inner_m = 0.02 ", "inner_m = 0.20 ", "the elevons lie outside the slipstream"),
        "rudder.inner_m": ("inner_m = 0.003 ", "inner_m = 0.2 ", "expected the rudder to span"),
        "mass.inertia_kg_m2": (
            "inertia_kg_m2 = [0.0018,",
            "inertia_kg_m2 = [0.0001,",
            "leaves the airframe without its surfaces principal moments (-0.000241,",
        ),
    }
    for key, (old, new, expected) in cases.items():
        assert pogo.count(old) == 1, old
        path = tmp_path / f"{key}.toml"
        path.write_text(pogo.replace(old, new))
        line = next(i for i, t in enumerate(path.read_text().splitlines(), start=1) if t.startswith(new))
        assert main(["vehicle", str(path)]) == 2, key
        captured = capsys.readouterr()
        assert captured.out == ""
        assert captured.err.startswith(f"tailsitter: {path}:{line}: {key}: "), captured.err
        assert expected in captured.err
        assert captured.err.count("\n") == 1


def test_replay_opens_the_recording(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """The viewer itself needs a display; check what would be launched, natively and on the
    web, both listening on localhost only. On the web the viewer reads the file, byte for
    byte, from our own server on --port + 1 (and nothing else from it)."""
    (tmp_path / "recording.rrd").write_bytes(bytes(range(256)) * 1000)
    launched: list[list[str]] = []
    fetched: list[tuple[bytes, str | None]] = []

    def supervise(cmd: list[str], env: dict[str, str]) -> int:
        launched.append(cmd)
        if "--serve-web" in cmd:
            url = cmd[cmd.index("--serve-web") + 1]
            with urllib.request.urlopen(url, timeout=10) as response:
                fetched.append((response.read(), response.headers["Access-Control-Allow-Origin"]))
            with pytest.raises(urllib.error.HTTPError, match="404"):
                urllib.request.urlopen(url.rsplit("/", 1)[0] + "/other.rrd", timeout=10)
        return 0

    monkeypatch.setattr(cli, "_supervise", supervise)
    monkeypatch.setenv("DISPLAY", ":0")
    assert main(["replay", str(tmp_path)]) == 0
    assert launched[-1][-1] == str(tmp_path / "recording.rrd")
    assert launched[-1][:3] == [sys.executable, "-m", "rerun"]
    assert launched[-1][launched[-1].index("--bind") + 1] == "127.0.0.1"
    assert main(["replay", str(tmp_path / "recording.rrd"), "--web", "--port", "9200"]) == 0
    web = launched[-1]
    assert web[web.index("--serve-web") + 1] == "http://127.0.0.1:9201/recording.rrd"
    assert web[web.index("--bind") + 1] == "127.0.0.1"
    assert web[web.index("--web-viewer-port") + 1] == "9200"
    assert fetched == [((tmp_path / "recording.rrd").read_bytes(), "http://127.0.0.1:9200")]
    assert not _listening(9201)  # the file server stopped with the viewer
    out = capsys.readouterr().out
    assert "http://127.0.0.1:9200?url=http%3A%2F%2F127.0.0.1%3A9201%2Frecording.rrd" in out


def test_replay_says_what_is_wrong_in_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """No display: use --web. A busy port: refused before any URL is printed."""
    (tmp_path / "recording.rrd").write_bytes(b"")
    monkeypatch.setattr(cli, "_supervise", lambda cmd, env: pytest.fail("launched"))
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    if sys.platform.startswith("linux"):
        assert main(["replay", str(tmp_path)]) == 2
        assert "use --web" in capsys.readouterr().err
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        assert main(["replay", str(tmp_path), "--web", "--port", str(port)]) == 2
        captured = capsys.readouterr()
        expected = f"port {port} is in use: expected a free one (the recording uses port + 1)"
        assert captured.err == f"tailsitter: --port: {expected}\n"
        assert captured.out == ""


def _listening(port: int) -> bool:
    with socket.socket() as probe:
        return probe.connect_ex(("127.0.0.1", port)) == 0


def test_sigterm_stops_the_web_viewer_too(tmp_path: Path) -> None:
    """`replay --web` then SIGTERM: the viewer (a grandchild, the rerun binary) goes with it,
    both of its ports free again."""
    assert main(["run", "attitude_recovery", "--out", str(tmp_path / "r"), "--no-plot"]) == 0
    with socket.socket() as free:
        free.bind(("127.0.0.1", 0))
        port = free.getsockname()[1]
    if port == 65535 or _listening(port + 1):
        pytest.skip("no free pair of ports")
    proc = subprocess.Popen(
        [sys.executable, "-m", "tailsitter.cli", "replay", str(tmp_path / "r"), "--web", "--port", str(port)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 60
    while not _listening(port) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _listening(port)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == 130
    deadline = time.monotonic() + 10  # 5 s for a SIGTERM to take, then SIGKILL
    while (_listening(port) or _listening(port + 1)) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _listening(port)
    assert not _listening(port + 1)


@pytest.mark.parametrize(
    "content",
    [
        bytes(range(256)),  # random bytes
        b"\x1f\x8b\x08\x00\x00\x00\x00\x00",  # a gzip header
        'name = "café"\n'.encode("latin-1"),
        'name = "x"\n'.encode("utf-16"),
    ],
    ids=["bytes", "gzip", "latin-1", "utf-16"],
)
def test_a_file_that_is_not_utf8_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: bytes
) -> None:
    path = tmp_path / "bad.toml"
    path.write_bytes(content)
    for command in (["check", str(path)], ["vehicle", str(path)]):
        assert main(command) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"tailsitter: {path}: not UTF-8 text (byte ")
        assert err.endswith("): expected a TOML file\n")
        assert err.count("\n") == 1


def test_flags_are_blamed_not_the_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "fig4_hover", "--seed", "-5", "--out", str(tmp_path / "r")]) == 2
    assert capsys.readouterr().err == "tailsitter: --seed: expected a number >= 0, got -5.0\n"
    assert not (tmp_path / "r").exists()  # refused before the folder was claimed
    for export, expected in (
        (tmp_path / "missing" / "pogo.xml", "does not exist"),
        (tmp_path / "pogo.txt", "expected a file ending in one of .xml"),
        (tmp_path, "expected a file ending in one of .xml"),
    ):
        assert main(["vehicle", "--export", str(export)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("tailsitter: --export: ")
        assert expected in err
        assert err.count("\n") == 1


def test_bare_command_prints_the_commands_and_version(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 2
    err = capsys.readouterr().err
    for command in ("run", "list", "check", "replay", "vehicle", "sections", "corridor", "sweep"):
        assert command in err
    with pytest.raises(SystemExit) as stopped:
        main(["--version"])
    assert stopped.value.code == 0
    assert capsys.readouterr().out.startswith("tailsitter ")


def test_a_reader_that_goes_away_ends_quietly() -> None:
    """`tailsitter vehicle | head -0`: the pipe closes before anything is written; no
    traceback, the shell's status for a writer stopped by SIGPIPE."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "tailsitter.cli", "vehicle"], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    assert proc.stdout is not None
    proc.stdout.close()
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 141
    assert err == b""


@pytest.mark.parametrize(
    ("scenario", "sets", "expected"),
    [
        (
            "fig4_hover",
            ["vehicle.overrides.elevons.inner_m=0.2"],
            "vehicle.overrides.elevons.inner_m: 0.2 m: the elevons lie outside the slipstream",
        ),
        (
            "fig7_transition_6dof",
            ["vehicle.overrides.rudder.inner_m=0.2"],
            "vehicle.overrides.rudder.inner_m: 0.2 m: expected the rudder to span the slipstream",
        ),
        (
            "fig4_hover",
            ["controller.attitude.k1=[-5, -5, -5]", "controller.attitude.k2=[1, 1, 1]"],
            "controller.attitude.k2[0]: the aileron gain must be negative",
        ),
        (
            "fig4_hover",
            ["model_error.overrides.mass.inertia_kg_m2=[0.0001, 0.017, 0.017]"],
            "model_error.overrides.mass.inertia_kg_m2: (0.0001, 0.017, 0.017) kg m^2 leaves the airframe",
        ),
        ("fig4_hover", ["vehicle.overrides.mass.inertia_kg_m2=[0.001, 0.001, 0.1]"], "Ixx + Iyy >= Izz"),
    ],
    ids=["elevons", "rudder", "gain-signs", "airframe-inertia", "inertia"],
)
def test_check_rejects_what_run_rejects(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], scenario: str, sets: list[str], expected: str
) -> None:
    """Values that each validate but make a flight that cannot be built: `check` builds it
    and says so in one line, as `run` does before it creates its folder."""
    flags = [arg for s in sets for arg in ("--set", s)]
    out = tmp_path / "run"
    for command in (["check", scenario, *flags], ["run", scenario, *flags, "--out", str(out)]):
        assert main(command) == 2, command
        err = capsys.readouterr().err
        assert expected in err
        assert err.count("\n") == 1
        assert "Traceback" not in err
    assert not out.exists()  # bad input leaves no folder behind


def test_check_checks_the_output_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "used").mkdir()
    (tmp_path / "used" / "summary.json").write_text("{}")
    (tmp_path / "file").write_text("x")
    assert main(["check", "fig4_hover", "--out", str(tmp_path / "used")]) == 2
    assert "is not empty" in capsys.readouterr().err
    assert main(["check", "fig4_hover", "--out", str(tmp_path / "used"), "--overwrite"]) == 0
    assert main(["check", "fig4_hover", "--out", str(tmp_path / "file" / "run")]) == 2
    assert "cannot write there" in capsys.readouterr().err
    assert main(["check", "fig4_hover", "--out", str(tmp_path / "new" / "run")]) == 0
    assert not (tmp_path / "new").exists()  # check creates nothing


def test_each_kind_of_run_prints_its_headline(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The one-line result names the metric that matters: the recovery of an attitude hold
    (the attitude loop at 10 rad/s recovers in well under a second), the path errors of a
    transition, and plain progress lines when stderr is not a terminal (pytest's is not)."""
    assert main(["run", "attitude_recovery", "--out", str(tmp_path / "a"), "--no-plot"]) == 0
    captured = capsys.readouterr()
    line = captured.out
    assert "within 5 deg from t = 0." in line
    assert "at the end" in line
    *progress, writing = captured.err.splitlines()
    assert progress[0] == "attitude_recovery:  10%  t = 0.5 / 5.0 s"
    assert progress[-1] == "attitude_recovery: 100%  t = 5.0 / 5.0 s"
    assert len(progress) == 10
    assert writing.startswith("attitude_recovery: writing the outputs (")
    sets = ["--set", "simulation.duration_s=20", "--no-plot"]
    assert main(["run", "fig7_longitudinal", "--out", str(tmp_path / "b"), *sets]) == 0
    assert "path error max |x| " in capsys.readouterr().out
