"""The batch configuration file ``oma.yaml``: OMA settings, windowing, tracking and alarms.

Layout (every section optional; units in the key names)::

    channels: [ch1, ch2, ch3, ch4]   # channels used (default: all)
    oma:                             # railmodal.oma.analysis.OmaSettings
      method: polymax
      fmin_hz: 30
      fmax_hz: 130
      max_order: 10
      stabilization: {frequency_tolerance: 0.01}   # StabilizationCriteria
      selection: {min_order_fraction: 0.4}          # SelectionSettings
    windows:
      length_s: 30
      overlap: 0.5                   # fraction of the length shared by neighbours
    tracking:
      frequency_tolerance: 0.05      # |Δf| / f allowed between a mode and its track
      min_mac: 0.8
    alarms:
      avoid_bands_hz: [[48, 52]]
      plan: plan.yaml                # excitations and criteria of a railmodal plan file
      warn_margin_percent: 5
      max_drift_percent: 3

The *configuration hash* (:meth:`BatchConfig.config_hash`) covers only what changes a
window's result (``channels``, ``windows`` and the resolved OMA settings, defaults
included): changing alarm thresholds or tracking tolerances does not re-run the
identification, a new default of the OMA does.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from railmodal import bounds
from railmodal.errors import InputError
from railmodal.io.config import load_config_file, validate_model


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")
    _no_bools = bounds.reject_bools()


class OmaConfig(_Strict):
    """OMA settings per window (see :class:`railmodal.oma.analysis.OmaSettings`).

    Every key is optional: a key left out takes the ``OmaSettings`` default of the installed
    railmodal (``null`` is passed on as ``None``, e.g. ``selection_max_order: null`` = all
    orders). ``stabilization`` and ``selection`` are keyword arguments of
    ``StabilizationCriteria`` and ``SelectionSettings``.

    Attributes
    ----------
    method : {"polymax", "ssi", "fdd"}, optional
        Identification method.
    fmin_hz, fmax_hz : float, optional
        Band of interest in Hz.
    max_order : int, optional
        Highest PolyMAX model order (2–150).
    references : list of int or str, optional
        Reference channels (rows or names).
    n_references : int, optional
        Number of references chosen automatically.
    n_lags : int, optional
        Correlation lags at the analysis rate (≥ 16).
    window_end : float, optional
        Exponential window value at the last lag, in (0, 1].
    band_extension : float, optional
        Fitting band = ``[fmin / band_extension, fmax · band_extension]`` (≥ 1).
    fit_band_hz : (float, float), optional
        Explicit fitting band in Hz.
    selection_max_order : int, optional
        Pick modes from orders up to this one only.
    ssi_block_rows : int, optional
        Block rows of the SSI Hankel matrix.
    ssi_max_states : int, optional
        Highest SSI model order (state dimension).
    fdd_segment_s : float, optional
        Welch segment length for FDD in s.
    frequencies_hz : list of float, optional
        Manual selection: approximate frequencies of the wanted modes (Hz).
    stabilization : dict
        Keyword arguments of ``StabilizationCriteria``.
    selection : dict
        Keyword arguments of ``SelectionSettings``.
    """

    method: Literal["polymax", "ssi", "fdd"] | None = None
    fmin_hz: float | None = Field(default=None, ge=0)
    fmax_hz: float | None = Field(default=None, gt=0)
    max_order: int | None = Field(default=None, ge=2, le=150)
    references: list[int | str] | None = None
    n_references: int | None = Field(default=None, ge=1)
    n_lags: int | None = Field(default=None, ge=16)
    window_end: float | None = Field(default=None, gt=0, le=1)
    band_extension: float | None = Field(default=None, ge=1)
    fit_band_hz: tuple[float, float] | None = None
    selection_max_order: int | None = Field(default=None, ge=1)
    ssi_block_rows: int | None = Field(default=None, ge=2)
    ssi_max_states: int | None = Field(default=None, ge=2)
    fdd_segment_s: float | None = Field(default=None, gt=0)
    frequencies_hz: list[float] | None = None
    stabilization: dict[str, Any] = Field(default_factory=dict)
    selection: dict[str, Any] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _band(self) -> OmaConfig:
        if self.fmin_hz is not None and self.fmax_hz is not None and self.fmin_hz >= self.fmax_hz:
            raise ValueError("fmin_hz must be below fmax_hz")
        return self

    def to_settings(self):
        """Build the :class:`~railmodal.oma.analysis.OmaSettings` (imports the OMA package).

        Returns
        -------
        railmodal.oma.analysis.OmaSettings
            The settings, with the installed defaults for every key left out.

        Raises
        ------
        InputError
            An unknown or invalid key in ``stabilization`` or ``selection``.
        """
        from railmodal.oma.analysis import OmaSettings
        from railmodal.oma.selection import SelectionSettings
        from railmodal.oma.stabilization import StabilizationCriteria

        values = self.model_dump(exclude_unset=True, exclude={"stabilization", "selection"})
        for key, cls, target in (
            ("stabilization", StabilizationCriteria, "criteria"),
            ("selection", SelectionSettings, "selection"),
        ):
            raw = getattr(self, key)
            if not raw:
                continue
            try:
                values[target] = cls(**raw)
            except TypeError as exc:
                raise InputError(f"invalid settings: {exc}", field=f"oma.{key}") from None
            except InputError as exc:
                raise InputError(exc.detail, field=f"oma.{key}") from None
        if values.get("fit_band_hz") is not None:
            values["fit_band_hz"] = tuple(values["fit_band_hz"])
        try:
            return OmaSettings(**values)
        except TypeError as exc:
            raise InputError(f"not accepted by this railmodal's OMA: {exc}", field="oma") from None


class WindowConfig(_Strict):
    """How recordings are cut into analysis windows.

    Attributes
    ----------
    length_s : float
        Window length in s.
    overlap : float
        Fraction of a window shared with the next one (0 ≤ overlap < 1); the hop is
        ``length_s · (1 − overlap)``.
    min_length_fraction : float
        A trailing partial window is kept when it is at least this fraction of
        ``length_s`` long (default 1: full windows only).
    """

    length_s: float = Field(default=30.0, gt=0)
    overlap: float = Field(default=0.0, ge=0, lt=1)
    min_length_fraction: float = Field(default=1.0, gt=0, le=1)


class TrackingConfig(_Strict):
    """Pairing of modes across windows (see :mod:`railmodal.batch.tracking`).

    Attributes
    ----------
    frequency_tolerance : float
        Largest relative frequency difference ``|f − f_track| / f_track`` of a pair.
    min_mac : float
        Smallest MAC between a mode's shape and its track's reference shape.
    reference_windows : int
        Number of the latest members whose median frequency and mean shape the track
        follows (so that slow drift is followed).
    min_track_fraction : float
        Tracks present in fewer than this fraction of a group's windows are dropped.
    reference_frequencies_hz : list of float, optional
        Seed tracks at these frequencies (Hz) instead of from the first window.
    baseline_windows : int
        Windows whose median is the baseline (first ones) and the latest value (last ones)
        of a drift.
    """

    frequency_tolerance: float = Field(default=0.05, gt=0, lt=1)
    min_mac: float = Field(default=0.8, ge=0, le=1)
    reference_windows: int = Field(default=5, ge=1)
    min_track_fraction: float = Field(default=0.3, ge=0, le=1)
    reference_frequencies_hz: list[float] | None = None
    baseline_windows: int = Field(default=10, ge=1)


class AlarmConfig(_Strict):
    """Drift alarms.

    Attributes
    ----------
    avoid_bands_hz : list of (float, float)
        Fixed excitation bands (Hz) a mode must stay out of.
    plan : str, optional
        A railmodal plan file (``railmodal plan template``): its excitations, wheel diameters
        and criteria give speed-dependent forbidden bands around each mode. Relative paths
        are resolved against the configuration file's folder.
    criteria : list of str, optional
        Names of the plan's criteria to use (default: every criterion of the plan).
    warn_margin_percent : float
        A mode closer than this (percent of its frequency) to a band raises a warning.
    max_drift_percent : float
        A drift of the latest from the baseline frequency beyond this raises an alarm.
    closing_percent : float
        A warning needs the margin to have shrunk by at least this many percentage points
        since the baseline (so that scatter around a steady frequency does not warn).
    """

    avoid_bands_hz: list[tuple[float, float]] = Field(default_factory=list)
    plan: str | None = None
    criteria: list[str] | None = None
    warn_margin_percent: float = Field(default=5.0, ge=0)
    max_drift_percent: float = Field(default=3.0, gt=0)
    closing_percent: float = Field(default=0.5, ge=0)

    @field_validator("avoid_bands_hz")
    @classmethod
    def _ordered(cls, bands: list[tuple[float, float]]) -> list[tuple[float, float]]:
        for lo, hi in bands:
            if not 0 <= lo < hi:
                raise ValueError(f"band ({lo}, {hi}) must satisfy 0 ≤ low < high")
        return bands


class BatchConfig(_Strict):
    """The whole ``oma.yaml``.

    Attributes
    ----------
    channels : list of str, optional
        Channels to analyse (default: all of each recording).
    oma : OmaConfig
        OMA settings per window.
    windows : WindowConfig
        How recordings are cut into windows (lengths in s).
    tracking : TrackingConfig
        Mode tracking across windows.
    alarms : AlarmConfig
        Drift and band-margin alarms.
    base_dir : str
        Folder relative paths are resolved against (the file's folder; not hashed).
    """

    channels: list[str] | None = None
    oma: OmaConfig = Field(default_factory=OmaConfig)
    windows: WindowConfig = Field(default_factory=WindowConfig)
    tracking: TrackingConfig = Field(default_factory=TrackingConfig)
    alarms: AlarmConfig = Field(default_factory=AlarmConfig)
    base_dir: str = Field(default=".", exclude=True)

    def analysis_document(self) -> dict[str, Any]:
        """Return the configuration's analysis part as given (what the workers get).

        Returns
        -------
        dict
            JSON-ready channels, OMA and window settings.
        """
        return {
            "channels": self.channels,
            "oma": self.oma.model_dump(mode="json", exclude_unset=True),
            "windows": self.windows.model_dump(mode="json"),
        }

    def hash_document(self) -> dict[str, Any]:
        """Return what determines a window's result, JSON-ready.

        Returns
        -------
        dict
            Channels, windows and the *resolved* ``OmaSettings`` (defaults of the
            installed OMA included).
        """
        from railmodal.modal import jsonable

        return {
            "channels": self.channels,
            "windows": self.windows.model_dump(mode="json"),
            "oma_settings": jsonable(self.oma.to_settings().to_dict()),
        }

    def config_hash(self) -> str:
        """Return the SHA-256 of the canonical JSON of :meth:`hash_document`.

        Returns
        -------
        str
            64 hexadecimal digits.
        """
        text = json.dumps(self.hash_document(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def plan_path(self) -> Path | None:
        """Return the absolute path of ``alarms.plan``.

        Returns
        -------
        pathlib.Path or None
            The plan file, resolved against ``base_dir``; None when not given.
        """
        if self.alarms.plan is None:
            return None
        path = Path(self.alarms.plan)
        return path if path.is_absolute() else Path(self.base_dir) / path


def load_batch_config(path: str | os.PathLike[str]) -> BatchConfig:
    """Read and validate an ``oma.yaml`` (or ``.toml``).

    Parameters
    ----------
    path : str or os.PathLike
        The configuration file.

    Returns
    -------
    BatchConfig
        The validated configuration, ``base_dir`` set to the file's folder.

    Raises
    ------
    InputError
        One line naming the file and the dotted field.
    """
    source = Path(path)
    data = load_config_file(source)
    config = validate_model(BatchConfig, data, source=source)
    config = config.model_copy(update={"base_dir": str(source.resolve().parent)})
    try:
        config.oma.to_settings()
    except InputError as exc:
        raise InputError(exc.detail, source=source, field=exc.field) from None
    return config


def load_alarm_plan(config: BatchConfig):
    """Load the :class:`~railmodal.planning.plan.FrequencyPlan` named by ``alarms.plan``.

    Parameters
    ----------
    config : BatchConfig
        The batch configuration.

    Returns
    -------
    railmodal.planning.plan.FrequencyPlan or None
        The plan; None when ``alarms.plan`` is not given.

    Raises
    ------
    InputError
        The plan file is invalid, or names a criterion the plan does not have.
    """
    path = config.plan_path()
    if path is None:
        return None
    from railmodal.io.plan import load_plan_file

    plan = load_plan_file(path)
    names = {c.name for case in plan.cases for c in case.criteria}
    unknown = sorted(set(config.alarms.criteria or ()) - names)
    if unknown:
        raise InputError(
            f"criteria {unknown} are not in the plan (have {sorted(names)})",
            source=path,
            field="alarms.criteria",
        )
    return plan
