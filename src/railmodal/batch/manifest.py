"""The list of recordings of a batch: a MANIFEST file (CSV or YAML) or a GLOB pattern.

CSV manifest (header row; only ``path`` is required, relative paths are resolved against
the manifest's folder)::

    path,vehicle,bogie,condition,speed_kmh,timestamp,wheel_state,wheel_diameter_m
    day01_v1.npz,V1,B1,AW0,80,2026-01-01T08:00:00,new,0.84

YAML manifest: either a list of such mappings or ``{recordings: [...]}``.

With a GLOB (``data/**/*.npz``), the metadata come from each file (NPZ scalar keys, see
:data:`railmodal.batch.windows.METADATA_KEYS`). Conditions are the load conditions
``AW0`` … ``AW3`` (or empty when unknown); timestamps are ISO 8601.
"""

from __future__ import annotations

import csv
import glob
import os
from dataclasses import asdict, dataclass
from datetime import datetime
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from railmodal import bounds
from railmodal.errors import InputError
from railmodal.io.config import _field_path, load_yaml_text

CONDITIONS = ("AW0", "AW1", "AW2", "AW3")
"""Accepted load conditions (empty string: unknown)."""


@dataclass(frozen=True)
class ManifestEntry:
    """One recording of the batch with its context.

    Attributes
    ----------
    path : str
        Absolute path of the recording.
    vehicle, bogie : str
        Vehicle and bogie identifiers (``""`` when unknown).
    condition : str
        Load condition ``AW0`` … ``AW3`` or ``""``.
    speed_kmh : float or None
        Running speed in km/h.
    timestamp : str
        ISO 8601 start time of the recording (``""`` when unknown).
    wheel_state : str
        Wheel state, e.g. ``"new"``, ``"reprofiled"``, ``"worn"``.
    wheel_diameter_m : float or None
        Wheel rolling diameter in m (used for the plan's speed-dependent bands).
    """

    path: str
    vehicle: str = ""
    bogie: str = ""
    condition: str = ""
    speed_kmh: float | None = None
    timestamp: str = ""
    wheel_state: str = ""
    wheel_diameter_m: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """Return the fields as a plain mapping.

        Returns
        -------
        dict
            Field name → value (the path as a string).
        """
        return asdict(self)


class _EntrySpec(BaseModel):
    model_config = ConfigDict(extra="forbid")
    _no_bools = bounds.reject_bools()

    path: str = Field(min_length=1)
    vehicle: str = ""
    bogie: str = ""
    condition: Literal["", "AW0", "AW1", "AW2", "AW3"] = ""
    speed_kmh: bounds.Speed | None = None
    timestamp: str = ""
    wheel_state: str = ""
    wheel_diameter_m: bounds.WheelDiameter | None = None

    @field_validator("vehicle", "bogie", "wheel_state", "timestamp", "condition", mode="before")
    @classmethod
    def _text(cls, value: Any) -> Any:
        if value is None:
            return ""
        if isinstance(value, datetime):
            return value.isoformat()
        return str(value).strip() if not isinstance(value, str) else value.strip()

    @field_validator("speed_kmh", "wheel_diameter_m", mode="before")
    @classmethod
    def _blank_number(cls, value: Any) -> Any:
        return None if value is None or (isinstance(value, str) and not value.strip()) else value

    @field_validator("timestamp")
    @classmethod
    def _iso(cls, value: str) -> str:
        if value:
            try:
                datetime.fromisoformat(value)
            except ValueError:
                raise ValueError(f"not an ISO 8601 time: {value!r}") from None
        return value


def entry_from_mapping(data: dict[str, Any], base_dir: Path, where: str) -> ManifestEntry:
    """Validate one manifest row and resolve its path.

    Parameters
    ----------
    data : dict
        The row's columns.
    base_dir : pathlib.Path
        Folder a relative path is resolved against (the manifest's).
    where : str
        Names the row in error messages (file and row number).

    Returns
    -------
    ManifestEntry
        The validated row.

    Raises
    ------
    InputError
        An unknown column or a bad value.
    """
    try:
        spec = _EntrySpec.model_validate(data)
    except ValidationError as exc:
        error = exc.errors()[0]
        field, _ = _field_path(tuple(error["loc"]), data, error["type"])
        message = (
            "unknown column"
            if error["type"] == "extra_forbidden"
            else "required column is missing"
            if error["type"] == "missing"
            else str(error["msg"]).removeprefix("Value error, ")
        )
        if message.startswith("[") and "] " in message:
            field, message = message[1:].split("] ", 1)
        if error["type"] not in ("extra_forbidden", "missing") and ", got " not in message:
            message += f", got {error.get('input')!r}"
        raise InputError(message, source=where, field=field) from None
    path = Path(os.path.expanduser(spec.path))
    if not path.is_absolute():
        path = base_dir / path
    values = spec.model_dump()
    values["path"] = str(path.resolve())
    return ManifestEntry(**values)


def read_manifest(path: str | os.PathLike[str]) -> list[ManifestEntry]:
    """Read a CSV or YAML manifest.

    Parameters
    ----------
    path : str or os.PathLike
        The manifest file.

    Returns
    -------
    list of ManifestEntry
        One entry per row, paths resolved against the manifest's folder.

    Raises
    ------
    InputError
        Unreadable file, unknown column, a bad value (row named) or a duplicated path.
    """
    source = Path(path)
    suffix = source.suffix.lower()
    try:
        text = source.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("manifest does not exist", source=source) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read the manifest: {exc}", source=source) from None
    rows: list[dict[str, Any]]
    if suffix == ".csv":
        reader = csv.DictReader(line for line in text.splitlines() if line.strip())
        if reader.fieldnames is None or "path" not in reader.fieldnames:
            raise InputError("CSV manifest needs a header row with a 'path' column", source=source)
        rows = [dict(row) for row in reader]
    elif suffix in (".yaml", ".yml"):
        try:
            data = load_yaml_text(text, source)
        except yaml.YAMLError as exc:
            raise InputError(f"not valid YAML: {exc}", source=source) from None
        if isinstance(data, dict) and "recordings" in data:
            data = data["recordings"]
        if not isinstance(data, list) or not all(isinstance(r, dict) for r in data):
            raise InputError(
                "expected a list of recordings (mappings with a 'path')",
                source=source,
                field="recordings",
            )
        rows = data
    else:
        raise InputError(
            f"unknown manifest format '{suffix}' (expected .csv, .yaml or .yml)", source=source
        )
    if not rows:
        raise InputError("manifest lists no recordings", source=source)
    entries = [
        entry_from_mapping(row, source.resolve().parent, f"{source} row {i + 1}")
        for i, row in enumerate(rows)
    ]
    _no_duplicates(entries, str(source))
    return entries


def _no_duplicates(entries: list[ManifestEntry], source: str) -> None:
    seen: dict[str, int] = {}
    for row, entry in enumerate(entries, start=1):
        if entry.path in seen:
            raise InputError(
                f"recording listed twice (rows {seen[entry.path]} and {row}): {entry.path}",
                source=source,
                field="path",
            )
        seen[entry.path] = row


def expand_glob(pattern: str) -> list[ManifestEntry]:
    """Find the recordings matching a glob pattern (``**`` recurses).

    Parameters
    ----------
    pattern : str
        Glob pattern of recording files.

    Returns
    -------
    list of ManifestEntry
        One entry per file, sorted by path; metadata from the files.

    Raises
    ------
    InputError
        No file matches.
    """
    from railmodal.batch.windows import probe_recording

    paths = sorted(
        {
            str(Path(p).resolve())
            for p in glob.glob(os.path.expanduser(pattern), recursive=True)
            if Path(p).is_file()
        }
    )
    if not paths:
        raise InputError("no recording matches", source=pattern)
    entries = []
    for path in paths:
        metadata = probe_recording(path).metadata
        row = {key: metadata[key] for key in _EntrySpec.model_fields if key in metadata}
        row["path"] = path
        entries.append(entry_from_mapping(row, Path("/"), path))
    return entries


def resolve_recordings(source: str) -> list[ManifestEntry]:
    """Resolve a recording source: a manifest file, else a glob pattern.

    Parameters
    ----------
    source : str
        A manifest (``.csv``/``.yaml``/``.yml``) or a glob pattern of recordings.

    Returns
    -------
    list of ManifestEntry
        The recordings.
    """
    path = Path(source)
    if path.suffix.lower() in (".csv", ".yaml", ".yml") and not glob.has_magic(source):
        return read_manifest(path)
    return expand_glob(source)
