"""The findings of the recording checks: :class:`CheckIssue` and :class:`CheckReport`.

Plain result types with no dependency on :class:`~railmodal.recording.Recording`, so that a
recording can carry its report (``Recording.checks``) while :mod:`railmodal.checks`, which
runs the checks on recordings, imports the recording module: the import graph has no cycle.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from railmodal.errors import InputError

Severity = Literal["fatal", "warning"]

FATAL_KINDS = ("non_finite", "length_mismatch", "rate_mismatch", "missing_rate", "empty")
WARNING_KINDS = ("zero_variance", "dropout", "clipping", "unknown_unit")


@dataclass(frozen=True)
class CheckIssue:
    """One finding of the checks.

    Parameters
    ----------
    kind : str
        One of :data:`FATAL_KINDS` or :data:`WARNING_KINDS`.
    severity : {"fatal", "warning"}
        Fatal issues stop the read.
    channel : str
        Channel name (``""`` for issues of the whole file).
    message : str
        Human-readable description with counts and times.
    n_samples : int
        Number of samples affected (0 if not applicable).
    first_time_s : float or None
        Time of the first affected sample in s (recording time base), if applicable.
    """

    kind: str
    severity: Severity
    channel: str
    message: str
    n_samples: int = 0
    first_time_s: float | None = None


@dataclass(frozen=True)
class CheckReport:
    """All findings of :func:`check_recording` for one source.

    Parameters
    ----------
    issues : tuple of CheckIssue
        Findings in channel order.
    source : str
        File (or other source) that was checked, ``""`` if none.
    settings : dict
        Thresholds used (``dropout_min_s`` in s, ``dropout_min_samples``, ``clip_min_run``).
    """

    issues: tuple[CheckIssue, ...] = ()
    source: str = ""
    settings: dict = field(default_factory=dict)

    @property
    def fatal(self) -> tuple[CheckIssue, ...]:
        """The fatal issues."""
        return tuple(i for i in self.issues if i.severity == "fatal")

    @property
    def warnings(self) -> tuple[CheckIssue, ...]:
        """The non-fatal issues."""
        return tuple(i for i in self.issues if i.severity == "warning")

    @property
    def ok(self) -> bool:
        """True when there is no issue at all."""
        return not self.issues

    def kinds(self) -> set[str]:
        """Return the set of issue kinds found.

        Returns
        -------
        set of str
            The distinct ``kind`` values of the issues (e.g. ``"dropout"``, ``"clipping"``).
        """
        return {i.kind for i in self.issues}

    def for_channel(self, name: str) -> tuple[CheckIssue, ...]:
        """Return the issues of the channel called ``name`` (``""``: issues of the whole file).

        Parameters
        ----------
        name : str
            Channel name; ``""`` selects the issues of the whole file.

        Returns
        -------
        tuple of CheckIssue
            Those issues, in report order.
        """
        return tuple(i for i in self.issues if i.channel == name)

    def raise_if_fatal(self) -> None:
        """Raise :class:`InputError` for the first fatal issue (naming the others' count)."""
        fatal = self.fatal
        if not fatal:
            return
        first = fatal[0]
        more = f" (and {len(fatal) - 1} more fatal issues)" if len(fatal) > 1 else ""
        raise InputError(
            first.message + more,
            source=self.source or None,
            field=f"channel {first.channel}" if first.channel else None,
        )

    def table_rows(self) -> list[tuple[str, str, str, str]]:
        """Return rows ``(severity, kind, channel, message)`` for a printed table.

        Returns
        -------
        list of (str, str, str, str)
            Per issue: severity, kind, channel (``""`` for the file) and message.
        """
        return [(i.severity, i.kind, i.channel, i.message) for i in self.issues]
