"""Where the built-in vehicle files, scenarios and reference data live (package data)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from tailsitter.errors import InputError


def _folder(package: str) -> Path:
    return Path(str(resources.files(package)))


def _data_folder(name: str) -> Path:
    """``models/`` or ``scenarios/``: installed as ``tailsitter.<name>``; in a source tree that
    is imported without being installed (``python -m`` from the clone), the folder beside
    the package."""
    try:
        return _folder(f"tailsitter.{name}")
    except ModuleNotFoundError:
        return Path(__file__).resolve().parents[1] / name


def models_dir() -> Path:
    """The built-in vehicle files and the MJCF template (the top-level ``models/``)."""
    return _data_folder("models")


def scenarios_dir() -> Path:
    """The built-in scenarios (the top-level ``scenarios/``)."""
    return _data_folder("scenarios")


def data_path(filename: str) -> Path:
    """A reference data file shipped in ``tailsitter/data`` (copied from the shared data set)."""
    return _folder("tailsitter") / "data" / filename


def builtin_file(name_or_path: str | Path, folder: Path, message: str, source: str | None = None) -> Path:
    """A file given by path (a :class:`Path`, or text ending in ``.toml`` or holding a ``/``)
    or by the name of a built-in one in ``folder`` (its stem). An unknown name is an
    :class:`InputError` from ``source`` (default: the name): ``message`` (``{name}`` the name),
    then the names there are."""
    text = str(name_or_path)
    if isinstance(name_or_path, Path) or text.endswith(".toml") or "/" in text:
        return Path(name_or_path)
    path = folder / f"{text}.toml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in folder.glob("*.toml"))) or "none"
        said = message.format(name=repr(text))
        raise InputError(source or text, None, f"{said}; expected one of: {known}, or a .toml path")
    return path


def builtin_vehicles() -> list[str]:
    return sorted(p.stem for p in models_dir().glob("*.toml"))


def vehicle_path(name_or_path: str | Path) -> Path:
    """Resolve a built-in vehicle name or a file path to the vehicle's TOML file."""
    return builtin_file(name_or_path, models_dir(), "unknown built-in vehicle {name}", "vehicle")


def model_template_path() -> Path:
    """The MJCF template (structure, names, modelling choices) that parameters are applied to."""
    return models_dir() / "pogo.xml"
