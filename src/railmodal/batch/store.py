"""The results store of a batch: a job catalogue and per-window modes (SQLAlchemy), plus the
per-window mode shapes in Parquet files beside it.

Where
-----
* A path (``fleet.db``) or ``sqlite:///…`` URL: one SQLite file in WAL mode
  (``synchronous=NORMAL``: a commit survives a killed process), shapes in ``fleet_shapes/``
  beside it.
* ``postgresql://…`` (driver psycopg 3): several writers; the shapes folder is given when
  the store is created (``shapes_dir``) and remembered in the store's ``settings`` table.

Tables
------
``recordings``  one row per file (unique path) with vehicle, bogie, condition (AW0…AW3),
                speed (km/h), timestamp, wheel state and diameter, sample rate, length.
``windows``     the job catalogue: one row per (recording, config hash, window index),
                unique; ``status`` is ``pending``, ``done`` or ``failed``, with the code
                version, wall and CPU time (s) and the Parquet file holding its shapes.
``modes``       identified modes per window, primary key (window, mode index), sorted by
                frequency: frequency (Hz), damping ratio, their standard deviations over
                the stable orders, MPC, MPD (deg), complexity, number of orders.
``runs``        one row per ``batch run`` (config hash, code version, start/end time).
``configs``     the analysis part of each configuration by hash.

Guarantees
----------
Windows are inserted as ``pending`` with ``INSERT … ON CONFLICT DO NOTHING``, so planning
twice creates nothing twice. A block of windows is committed by :meth:`ResultStore.commit_block`
in **one transaction**: its old mode rows are deleted, the new ones inserted and the
windows set to ``done``/``failed``. The block's shapes are written to their Parquet file
atomically (temporary file, fsync, rename) *before* that transaction: a kill in between
leaves the windows pending (the file is overwritten on the re-run with the same content) and
a kill before leaves no file. Parquet files that no ``done`` window references are removed
by :meth:`ResultStore.remove_orphan_shapes` at the end of a run.
"""

from __future__ import annotations

import contextlib
import json
import os
import time
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import sqlalchemy as sa
from sqlalchemy.engine import Engine

from railmodal.batch.manifest import ManifestEntry
from railmodal.errors import InputError

if TYPE_CHECKING:
    from railmodal.batch.tracking import WindowModes

STATUSES = ("pending", "done", "failed")
"""Window statuses of the job catalogue."""

MODE_COLUMNS = ("frequency_std_hz", "damping_std", "mpc", "mpd", "complexity", "n_orders")
"""Optional per-mode quality columns (taken from ``Mode.extra``)."""

metadata = sa.MetaData()

settings_table = sa.Table(
    "settings",
    metadata,
    sa.Column("key", sa.String(64), primary_key=True),
    sa.Column("value", sa.Text, nullable=False),
)

configs_table = sa.Table(
    "configs",
    metadata,
    sa.Column("config_hash", sa.String(64), primary_key=True),
    sa.Column("config_json", sa.Text, nullable=False),
    sa.Column("created_at", sa.String(40), nullable=False),
)

runs_table = sa.Table(
    "runs",
    metadata,
    sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
    sa.Column("config_hash", sa.String(64), nullable=False),
    sa.Column("code_version", sa.String(40), nullable=False),
    sa.Column("source", sa.Text, nullable=False),
    sa.Column("started_at", sa.String(40), nullable=False),
    sa.Column("finished_at", sa.String(40)),
    sa.Column("n_windows", sa.Integer, nullable=False, default=0),
    sa.Column("n_processed", sa.Integer),
)

recordings_table = sa.Table(
    "recordings",
    metadata,
    sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
    sa.Column("path", sa.Text, nullable=False, unique=True),
    sa.Column("vehicle", sa.String(100), nullable=False, default=""),
    sa.Column("bogie", sa.String(100), nullable=False, default=""),
    sa.Column("condition", sa.String(8), nullable=False, default=""),
    sa.Column("speed_kmh", sa.Float),
    sa.Column("timestamp", sa.String(40), nullable=False, default=""),
    sa.Column("wheel_state", sa.String(100), nullable=False, default=""),
    sa.Column("wheel_diameter_m", sa.Float),
    sa.Column("sample_rate_hz", sa.Float, nullable=False),
    sa.Column("n_samples", sa.BigInteger, nullable=False),
    sa.Column("channels_json", sa.Text, nullable=False),
    sa.Column("size_bytes", sa.BigInteger),
    sa.Column("mtime_ns", sa.BigInteger),
    sa.Column("content_hash", sa.String(64)),
)

windows_table = sa.Table(
    "windows",
    metadata,
    sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
    sa.Column("recording_id", sa.Integer, sa.ForeignKey("recordings.id"), nullable=False),
    sa.Column("config_hash", sa.String(64), nullable=False),
    sa.Column("window_index", sa.Integer, nullable=False),
    sa.Column("start_sample", sa.BigInteger, nullable=False),
    sa.Column("stop_sample", sa.BigInteger, nullable=False),
    sa.Column("status", sa.String(10), nullable=False, default="pending"),
    sa.Column("code_version", sa.String(40)),
    sa.Column("error", sa.Text),
    sa.Column("n_modes", sa.Integer),
    sa.Column("shapes_file", sa.Text),
    sa.Column("elapsed_s", sa.Float),
    sa.Column("cpu_s", sa.Float),
    sa.Column("updated_at", sa.String(40)),
    sa.Column("lease_owner", sa.String(200)),
    sa.Column("lease_expires", sa.Float),
    sa.UniqueConstraint("recording_id", "config_hash", "window_index", name="uq_window"),
    sa.CheckConstraint("status IN ('pending', 'done', 'failed')", name="ck_status"),
)
sa.Index("ix_windows_status", windows_table.c.config_hash, windows_table.c.status)

modes_table = sa.Table(
    "modes",
    metadata,
    sa.Column("window_id", sa.Integer, sa.ForeignKey("windows.id"), primary_key=True),
    sa.Column("mode_index", sa.Integer, primary_key=True),
    sa.Column("frequency_hz", sa.Float, nullable=False),
    sa.Column("damping_ratio", sa.Float, nullable=False),
    *(sa.Column(name, sa.Float) for name in MODE_COLUMNS),
)


_UPDATE_WINDOW = (
    windows_table.update()
    .where(windows_table.c.id == sa.bindparam("wid"))
    .values(
        status=sa.bindparam("new_status"),
        code_version=sa.bindparam("version"),
        error=sa.bindparam("message"),
        n_modes=sa.bindparam("count"),
        shapes_file=sa.bindparam("file"),
        elapsed_s=sa.bindparam("wall"),
        cpu_s=sa.bindparam("cpu"),
        updated_at=sa.bindparam("now"),
        lease_owner=None,
        lease_expires=None,
    )
)

#: Columns added after the first release: (table, column) added to older stores on open.
_ADDED_COLUMNS = (
    (recordings_table, "size_bytes"),
    (recordings_table, "mtime_ns"),
    (recordings_table, "content_hash"),
    (windows_table, "lease_owner"),
    (windows_table, "lease_expires"),
)

SQLITE_HEADER = b"SQLite format 3\x00"
"""First 16 bytes of every SQLite database file."""

LEASE_S = 900.0
"""Lease (s) of a driver on the windows it claimed; renewed after each stored block."""


def _first_line(exc: BaseException) -> str:
    text = str(getattr(exc, "orig", None) or exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


@contextlib.contextmanager
def store_errors(location: str) -> Iterator[None]:
    """Turn database errors into one :class:`InputError` line naming the store.

    Parameters
    ----------
    location : str
        The store's path or URL, named in the message.

    Yields
    ------
    None
        Control, inside which database errors are translated.
    """
    try:
        yield
    except sa.exc.SQLAlchemyError as exc:
        raise InputError(f"the store cannot be used: {_first_line(exc)}", source=location) from None


def _check_sqlite_file(db_path: Path, create: bool) -> None:
    """Refuse a folder, a non-SQLite file or a read-only store before SQLite touches it."""
    if db_path.is_dir():
        raise InputError("is a folder; expected a store file (fleet.db)", source=db_path)
    if db_path.exists():
        try:
            with open(db_path, "rb") as handle:
                header = handle.read(16)
        except OSError as exc:
            raise InputError(f"cannot read the store: {exc.strerror}", source=db_path) from None
        if header and header != SQLITE_HEADER:
            raise InputError("not a railmodal batch store (not an SQLite database)", source=db_path)
        if create and not os.access(db_path, os.W_OK):
            raise InputError("the store is read-only; cannot record results", source=db_path)
    if create:
        from railmodal.io.atomic import prepare_output_dir

        try:
            prepare_output_dir(db_path.parent)
        except InputError as exc:
            raise InputError(exc.detail, source=db_path) from None


def owner_token() -> str:
    """Return this driver's lease name.

    Returns
    -------
    str
        ``host:pid:random``.
    """
    import secrets
    import socket

    return f"{socket.gethostname()}:{os.getpid()}:{secrets.token_hex(4)}"


def _owner_gone(owner: str) -> bool:
    """True if ``owner`` is a driver on this host whose process no longer runs."""
    import socket

    parts = owner.rsplit(":", 2)
    if len(parts) != 3 or parts[0] != socket.gethostname() or not parts[1].isdigit():
        return False
    pid = int(parts[1])
    if pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except (PermissionError, OverflowError):
        return False
    return False


@dataclass(frozen=True)
class WindowJob:
    """A window to process: its catalogue id, recording, index and sample range.

    Attributes
    ----------
    window_id : int
        Catalogue id of the window.
    recording_id : int
        Catalogue id of its recording.
    path : str
        The recording's file.
    window_index : int
        Index of the window in its recording (0-based).
    start_sample, stop_sample : int
        Sample range ``[start, stop)`` of the window.
    """

    window_id: int
    recording_id: int
    path: str
    window_index: int
    start_sample: int
    stop_sample: int


@dataclass(frozen=True)
class WindowResult:
    """What a worker returns for one window.

    Attributes
    ----------
    window_id : int
        Catalogue id of the window.
    status : {"done", "failed"}
        ``failed`` when the identification raised (message in ``error``).
    frequencies_hz, damping_ratios : numpy.ndarray
        Identified modes sorted by frequency, ``(n_modes,)`` (Hz, dimensionless).
    quality : dict of str to numpy.ndarray
        Optional per-mode columns of :data:`MODE_COLUMNS`, each ``(n_modes,)``.
    shapes : numpy.ndarray
        Complex shapes ``(n_channels, n_modes)`` (unit-normalised as the OMA returns them).
    channels : tuple of str
        Channel names of the shape rows.
    elapsed_s : float
        Identification wall time in s on the worker.
    cpu_s : float
        CPU time of the worker process for the identification, in s (below ``elapsed_s``
        when the worker had to share its core).
    error : str
        Error message of a failed window.
    findings : tuple of str
        The quality gate's findings on the window's recording (``railmodal.quality``), one
        line each, prefixed by the recording's path; not stored.
    """

    window_id: int
    status: str
    frequencies_hz: np.ndarray
    damping_ratios: np.ndarray
    quality: dict[str, np.ndarray] = field(default_factory=dict)
    shapes: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), complex))
    channels: tuple[str, ...] = ()
    elapsed_s: float = 0.0
    cpu_s: float = 0.0
    error: str = ""
    findings: tuple[str, ...] = ()


@dataclass(frozen=True)
class Fingerprint:
    """What identifies a recording's content.

    Attributes
    ----------
    size_bytes : int
        File size in bytes.
    mtime_ns : int
        Modification time in ns since the epoch.
    content_hash : str
        BLAKE2b-160 of the whole file (hex).
    """

    size_bytes: int
    mtime_ns: int
    content_hash: str


def fingerprint(path: str | os.PathLike[str], known: dict[str, Any] | None = None) -> Fingerprint:
    """Size, modification time and content hash of a file.

    The hash (BLAKE2b-160 over the whole file) is computed again only when the size or the
    modification time differs from the stored row ``known``.

    Parameters
    ----------
    path : str or os.PathLike
        The recording's file.
    known : dict, optional
        The stored row (``size_bytes``, ``mtime_ns``, ``content_hash``), if any.

    Returns
    -------
    Fingerprint
        Size (bytes), modification time (ns) and content hash.

    Raises
    ------
    InputError
        The file cannot be read.
    """
    import hashlib

    try:
        info = os.stat(path)
        if (
            known
            and known.get("content_hash")
            and known.get("size_bytes") == info.st_size
            and known.get("mtime_ns") == info.st_mtime_ns
        ):
            return Fingerprint(info.st_size, info.st_mtime_ns, str(known["content_hash"]))
        digest = hashlib.blake2b(digest_size=20)
        with open(path, "rb") as handle:
            while chunk := handle.read(1 << 20):
                digest.update(chunk)
    except OSError as exc:
        raise InputError(
            f"cannot read the recording: {exc.strerror}", source=os.fspath(path)
        ) from None
    return Fingerprint(info.st_size, info.st_mtime_ns, digest.hexdigest())


def _fingerprint_values(fp: Fingerprint | None) -> dict[str, Any]:
    if fp is None:
        return {"size_bytes": None, "mtime_ns": None, "content_hash": None}
    return {"size_bytes": fp.size_bytes, "mtime_ns": fp.mtime_ns, "content_hash": fp.content_hash}


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def store_url(location: str | os.PathLike[str]) -> str:
    """Return the SQLAlchemy URL of a store given as a path or URL.

    Parameters
    ----------
    location : str or os.PathLike
        A SQLite file path or a database URL (``postgresql://`` is driven by psycopg 3).

    Returns
    -------
    str
        The URL.
    """
    text = str(location)
    if "://" not in text:
        return f"sqlite:///{Path(text).expanduser().resolve()}"
    if text.startswith(("postgresql://", "postgres://")):
        return "postgresql+psycopg://" + text.split("://", 1)[1]
    return text


def _on_sqlite_connect(dbapi_connection: Any, _record: Any) -> None:
    cursor = dbapi_connection.cursor()
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute("PRAGMA synchronous=NORMAL")
    cursor.execute("PRAGMA busy_timeout=60000")
    cursor.execute("PRAGMA foreign_keys=ON")
    cursor.close()


class ResultStore:
    """Job catalogue, modes and shapes of batch runs.

    Parameters
    ----------
    location : str or path-like
        SQLite file path, ``sqlite:///`` URL or ``postgresql://`` URL.
    shapes_dir : str or path-like, optional
        Folder of the Parquet shape files. SQLite: default ``<db stem>_shapes`` beside the
        file. Other databases: required when the store is new, then remembered.
    create : bool
        Create the tables when missing (False: the store must exist).
    """

    def __init__(
        self,
        location: str | os.PathLike[str],
        shapes_dir: str | os.PathLike[str] | None = None,
        create: bool = True,
    ) -> None:
        self.url = store_url(location)
        self.location = str(location)
        url = sa.engine.make_url(self.url)
        self.is_sqlite = url.get_backend_name() == "sqlite"
        db_path = None
        if self.is_sqlite:
            db_path = Path(url.database or "")
            if not create and not db_path.is_file():
                raise InputError(
                    "no store at this path (run `railmodal batch run` first)", source=db_path
                )
            _check_sqlite_file(db_path, create)
            self.engine: Engine = sa.create_engine(self.url)
            sa.event.listen(self.engine, "connect", _on_sqlite_connect)
        else:
            try:
                self.engine = sa.create_engine(self.url, pool_pre_ping=True)
            except (sa.exc.ArgumentError, ImportError) as exc:
                raise InputError(
                    f"cannot use this database URL: {exc}", source=self.location
                ) from None
        try:
            inspector = sa.inspect(self.engine)
            tables = set(inspector.get_table_names())
            if "windows" not in tables:
                if not create:
                    raise InputError("not a railmodal batch store", source=self.location)
                # Only tables of our own schema: another driver is creating this store right
                # now (create_all makes one table after the other); the rest is created below.
                foreign = tables - set(metadata.tables)
                if foreign:
                    raise InputError(
                        f"not a railmodal batch store (it holds other tables: "
                        f"{', '.join(sorted(foreign)[:5])})",
                        source=self.location,
                    )
            if create:  # (reading commands use no column added since, so they need no
                self._create_tables()  # write access to an older store)
                self._add_missing_columns()
            self.shapes_dir = self._resolve_shapes_dir(shapes_dir, db_path)
        except sa.exc.SQLAlchemyError as exc:
            self.engine.dispose()
            raise InputError(
                f"cannot open the store: {_first_line(exc)}", source=self.location
            ) from None
        except InputError:
            self.engine.dispose()
            raise
        if create:
            from railmodal.io.atomic import prepare_output_dir

            prepare_output_dir(self.shapes_dir)

    def _create_tables(self) -> None:
        """Create missing tables; another driver creating them at the same time is fine."""
        for attempt in range(5):
            try:
                metadata.create_all(self.engine)
                return
            except (sa.exc.OperationalError, sa.exc.IntegrityError, sa.exc.ProgrammingError) as exc:
                if "already exists" not in str(exc) or attempt == 4:
                    raise
                time.sleep(0.05 * (attempt + 1))

    def _add_missing_columns(self) -> None:
        """Add the columns of later versions to an older store (idempotent)."""
        inspector = sa.inspect(self.engine)
        for table, column in _ADDED_COLUMNS:
            if not inspector.has_table(table.name):
                continue
            present = {c["name"] for c in inspector.get_columns(table.name)}
            if column in present:
                continue
            kind = table.c[column].type.compile(dialect=self.engine.dialect)
            try:
                with self.engine.begin() as conn:
                    conn.exec_driver_sql(f"ALTER TABLE {table.name} ADD COLUMN {column} {kind}")
            except (sa.exc.OperationalError, sa.exc.ProgrammingError) as exc:
                if "duplicate column" not in str(exc).lower() and "already exists" not in str(exc):
                    raise  # another driver added it at the same time otherwise

    # -- set-up --------------------------------------------------------------------------
    def _resolve_shapes_dir(
        self, given: str | os.PathLike[str] | None, db_path: Path | None
    ) -> Path:
        with self.engine.begin() as conn:
            row = conn.execute(
                sa.select(settings_table.c.value).where(settings_table.c.key == "shapes_dir")
            ).first()
            if row is not None and given is None:
                stored = Path(row[0])
                if db_path is not None and not stored.is_absolute():
                    return db_path.parent / stored
                return stored
            if given is not None:
                folder = Path(given).expanduser().resolve()
            elif db_path is not None:
                folder = db_path.parent / f"{db_path.stem}_shapes"
            else:
                raise InputError(
                    "a PostgreSQL store needs --shapes-dir (a folder for the "
                    "Parquet shape files) when it is created",
                    field="shapes_dir",
                )
            value = os.path.relpath(folder, db_path.parent) if db_path is not None else str(folder)
            if row is None:
                conn.execute(
                    self._insert_ignore(settings_table, ["key"]),
                    [{"key": "shapes_dir", "value": value}],
                )
            elif given is not None and Path(row[0]) != Path(value):
                conn.execute(
                    settings_table.update()
                    .where(settings_table.c.key == "shapes_dir")
                    .values(value=value)
                )
        return folder

    def _insert_ignore(self, table: sa.Table, keys: Sequence[str]) -> Any:
        from sqlalchemy.dialects import postgresql, sqlite

        insert = sqlite.insert if self.is_sqlite else postgresql.insert
        return insert(table).on_conflict_do_nothing(index_elements=list(keys))

    def dispose(self) -> None:
        """Close the connections."""
        self.engine.dispose()

    # -- planning ------------------------------------------------------------------------
    def register_config(self, config_hash: str, document: dict[str, Any]) -> None:
        """Remember the analysis configuration of a hash (idempotent).

        Parameters
        ----------
        config_hash : str
            The configuration hash.
        document : dict
            The JSON-ready analysis configuration it stands for.
        """
        with self.engine.begin() as conn:
            conn.execute(
                self._insert_ignore(configs_table, ["config_hash"]),
                [
                    {
                        "config_hash": config_hash,
                        "config_json": json.dumps(document, sort_keys=True),
                        "created_at": _now(),
                    }
                ],
            )

    def known_recordings(self) -> dict[str, dict[str, Any]]:
        """Return the rows of ``recordings`` by path.

        Returns
        -------
        dict of str to dict
            Path → the recording's row.
        """
        with self.engine.connect() as conn:
            rows = conn.execute(sa.select(recordings_table)).mappings().all()
        return {row["path"]: dict(row) for row in rows}

    def add_recordings(
        self,
        rows: Iterable[tuple[ManifestEntry, float, int, Sequence[str]]],
        fingerprints: dict[str, Fingerprint] | None = None,
    ) -> dict[str, int]:
        """Insert recordings (entry, sample rate Hz, samples, channels) if new; ids by path.

        An existing row keeps its values (see :meth:`replace_recording` for a file whose
        content changed). ``fingerprints`` (by path) are stored with new rows.

        Parameters
        ----------
        rows : iterable of (ManifestEntry, float, int, sequence of str)
            Entry, sample rate (Hz), number of samples and channel names.
        fingerprints : dict of str to Fingerprint, optional
            Content fingerprints by path.

        Returns
        -------
        dict of str to int
            Path → catalogue id, for every row given.
        """
        fingerprints = fingerprints or {}
        values = [
            {
                **entry.to_dict(),
                "sample_rate_hz": float(fs),
                "n_samples": int(n),
                "channels_json": json.dumps(list(channels)),
                **_fingerprint_values(fingerprints.get(entry.path)),
            }
            for entry, fs, n, channels in rows
        ]
        with self.engine.begin() as conn:
            for chunk in _chunks(values, 500):
                conn.execute(self._insert_ignore(recordings_table, ["path"]), chunk)
            result = conn.execute(sa.select(recordings_table.c.path, recordings_table.c.id))
            return {path: rid for path, rid in result}

    def set_fingerprint(self, recording_id: int, fingerprint: Fingerprint) -> None:
        """Record the size, modification time and content hash of a recording.

        Parameters
        ----------
        recording_id : int
            Catalogue id of the recording.
        fingerprint : Fingerprint
            Its size (bytes), modification time (ns) and content hash.
        """
        with self.engine.begin() as conn:
            conn.execute(
                recordings_table.update()
                .where(recordings_table.c.id == recording_id)
                .values(**_fingerprint_values(fingerprint))
            )

    def replace_recording(
        self,
        recording_id: int,
        entry: ManifestEntry,
        sample_rate_hz: float,
        n_samples: int,
        channels: Sequence[str],
        fingerprint: Fingerprint,
    ) -> None:
        """Replace a recording whose file now holds other data.

        Its windows and modes are forgotten (all configurations) and its new properties
        stored; its windows are planned again.

        Parameters
        ----------
        recording_id : int
            Catalogue id of the recording.
        entry : ManifestEntry
            Its manifest entry.
        sample_rate_hz : float
            Sampling rate in Hz.
        n_samples : int
            Samples per channel.
        channels : sequence of str
            Channel names.
        fingerprint : Fingerprint
            Size (bytes), modification time (ns) and content hash of the new content.
        """
        w, m = windows_table, modes_table
        with self.engine.begin() as conn:
            ids = sa.select(w.c.id).where(w.c.recording_id == recording_id)
            conn.execute(m.delete().where(m.c.window_id.in_(ids)))
            conn.execute(w.delete().where(w.c.recording_id == recording_id))
            conn.execute(
                recordings_table.update()
                .where(recordings_table.c.id == recording_id)
                .values(
                    **entry.to_dict(),
                    sample_rate_hz=float(sample_rate_hz),
                    n_samples=int(n_samples),
                    channels_json=json.dumps(list(channels)),
                    **_fingerprint_values(fingerprint),
                )
            )

    # -- leases --------------------------------------------------------------------------
    def claim_jobs(
        self,
        config_hash: str,
        recording_ids: Sequence[int],
        owner: str,
        limit: int,
        retry_failed: bool = False,
        exclude: Iterable[int] = (),
        lease_s: float = LEASE_S,
    ) -> list[WindowJob]:
        """Lease up to ``limit`` windows to ``owner`` and return them.

        A window can be leased when it is pending (or failed with ``retry_failed``) and has
        no lease, an expired one, one of ``owner`` itself, or one of a driver on this host
        whose process no longer runs. The lease is taken by one ``UPDATE`` so that two
        drivers never get the same window.

        Parameters
        ----------
        config_hash : str
            The configuration hash.
        recording_ids : sequence of int
            Recordings whose windows may be leased.
        owner : str
            The leasing driver (:func:`owner_token`).
        limit : int
            Most windows to lease.
        retry_failed : bool
            Lease ``failed`` windows too.
        exclude : iterable of int
            Window ids not to lease (already in flight).
        lease_s : float
            Lease duration in s.

        Returns
        -------
        list of WindowJob
            The leased windows.
        """
        w, r = windows_table, recordings_table
        statuses = ["pending", "failed"] if retry_failed else ["pending"]
        now = time.time()
        ids = list(recording_ids)
        excluded = list(exclude)
        with self.engine.connect() as conn:
            owners = [
                row[0]
                for row in conn.execute(
                    sa.select(w.c.lease_owner)
                    .distinct()
                    .where(
                        w.c.config_hash == config_hash,
                        w.c.status.in_(statuses),
                        w.c.lease_owner.is_not(None),
                        w.c.lease_expires >= now,
                    )
                )
            ]
        gone = [o for o in owners if o != owner and _owner_gone(o)]
        free = sa.or_(
            w.c.lease_owner.is_(None),
            w.c.lease_expires < now,
            w.c.lease_owner == owner,
            w.c.lease_owner.in_(gone or [""]),
        )
        candidates = (
            sa.select(w.c.id)
            .where(
                w.c.config_hash == config_hash,
                w.c.status.in_(statuses),
                w.c.recording_id.in_(ids),
                free,
                w.c.id.not_in(excluded or [-1]),
            )
            .order_by(w.c.recording_id, w.c.window_index)
            .limit(int(limit))
        )
        with self.engine.begin() as conn:
            conn.execute(
                w.update()
                .where(w.c.id.in_(candidates.scalar_subquery()))
                .values(lease_owner=owner, lease_expires=now + lease_s)
            )
            query = (
                sa.select(
                    w.c.id,
                    w.c.recording_id,
                    r.c.path,
                    w.c.window_index,
                    w.c.start_sample,
                    w.c.stop_sample,
                )
                .join(r, r.c.id == w.c.recording_id)
                .where(
                    w.c.config_hash == config_hash,
                    w.c.status.in_(statuses),
                    w.c.lease_owner == owner,
                    w.c.id.not_in(excluded or [-1]),
                )
                .order_by(w.c.recording_id, w.c.window_index)
            )
            return [WindowJob(*row) for row in conn.execute(query)]

    def renew_leases(self, owner: str, lease_s: float = LEASE_S) -> None:
        """Extend every lease of ``owner``.

        Parameters
        ----------
        owner : str
            The leasing driver.
        lease_s : float
            New lease duration from now, in s.
        """
        w = windows_table
        with self.engine.begin() as conn:
            conn.execute(
                w.update()
                .where(w.c.lease_owner == owner)
                .values(lease_expires=time.time() + lease_s)
            )

    def release_leases(self, owner: str) -> None:
        """Give back the windows ``owner`` leased but did not finish.

        Parameters
        ----------
        owner : str
            The leasing driver.
        """
        w = windows_table
        with self.engine.begin() as conn:
            conn.execute(
                w.update()
                .where(w.c.lease_owner == owner)
                .values(lease_owner=None, lease_expires=None)
            )

    def count_pending(
        self, config_hash: str, recording_ids: Sequence[int], owner: str
    ) -> tuple[int, int]:
        """Count the pending windows of these recordings in one query.

        Parameters
        ----------
        config_hash : str
            The configuration hash.
        recording_ids : sequence of int
            The recordings.
        owner : str
            This driver (its own leases do not count as another's).

        Returns
        -------
        tuple of (int, int)
            Windows left to do, and those of them under a live lease of another driver.
        """
        w = windows_table
        now = time.time()
        with self.engine.connect() as conn:
            rows = conn.execute(
                sa.select(w.c.lease_owner, w.c.lease_expires, sa.func.count())
                .where(
                    w.c.config_hash == config_hash,
                    w.c.status == "pending",
                    w.c.recording_id.in_(list(recording_ids)),
                )
                .group_by(w.c.lease_owner, w.c.lease_expires)
            ).all()
        left = elsewhere = 0
        for who, expires, n in rows:
            if (
                who is not None
                and who != owner
                and expires is not None
                and expires >= now
                and not _owner_gone(who)
            ):
                elsewhere += int(n)
            else:
                left += int(n)
        return left, elsewhere

    def add_windows(self, config_hash: str, windows: Iterable[tuple[int, int, int, int]]) -> int:
        """Insert ``(recording id, index, start sample, stop sample)`` as pending if new.

        Parameters
        ----------
        config_hash : str
            The configuration hash.
        windows : iterable of (int, int, int, int)
            Recording id, window index, start and stop sample.

        Returns
        -------
        int
            Number of rows now in the catalogue for this hash.
        """
        values = [
            {
                "recording_id": rid,
                "config_hash": config_hash,
                "window_index": index,
                "start_sample": start,
                "stop_sample": stop,
                "status": "pending",
                "updated_at": _now(),
            }
            for rid, index, start, stop in windows
        ]
        keys = ["recording_id", "config_hash", "window_index"]
        with self.engine.begin() as conn:
            for chunk in _chunks(values, 500):
                conn.execute(self._insert_ignore(windows_table, keys), chunk)
            return int(
                conn.execute(
                    sa.select(sa.func.count())
                    .select_from(windows_table)
                    .where(windows_table.c.config_hash == config_hash)
                ).scalar_one()
            )

    def pending_jobs(
        self,
        config_hash: str,
        recording_ids: Iterable[int] | None = None,
        retry_failed: bool = False,
    ) -> list[WindowJob]:
        """Return the windows of this hash still to process, by recording and index.

        Parameters
        ----------
        config_hash : str
            The configuration hash.
        recording_ids : iterable of int, optional
            Only these recordings (default: all).
        retry_failed : bool
            Include ``failed`` windows.

        Returns
        -------
        list of WindowJob
            The windows.
        """
        w, r = windows_table, recordings_table
        statuses = ["pending", "failed"] if retry_failed else ["pending"]
        query = (
            sa.select(
                w.c.id,
                w.c.recording_id,
                r.c.path,
                w.c.window_index,
                w.c.start_sample,
                w.c.stop_sample,
            )
            .join(r, r.c.id == w.c.recording_id)
            .where(w.c.config_hash == config_hash, w.c.status.in_(statuses))
            .order_by(w.c.recording_id, w.c.window_index)
        )
        if recording_ids is not None:
            ids = list(recording_ids)
            query = query.where(w.c.recording_id.in_(ids))
        with self.engine.connect() as conn:
            return [WindowJob(*row) for row in conn.execute(query)]

    def count_windows(self, config_hash: str, recording_ids: Iterable[int]) -> int:
        """Count the catalogue rows of this hash for these recordings.

        Parameters
        ----------
        config_hash : str
            The configuration hash.
        recording_ids : iterable of int
            The recordings.

        Returns
        -------
        int
            Number of windows.
        """
        w = windows_table
        with self.engine.connect() as conn:
            return int(
                conn.execute(
                    sa.select(sa.func.count())
                    .select_from(w)
                    .where(
                        w.c.config_hash == config_hash, w.c.recording_id.in_(list(recording_ids))
                    )
                ).scalar_one()
            )

    # -- results -------------------------------------------------------------------------
    def shapes_path(
        self, config_hash: str, recording_id: int, window_indices: Sequence[int]
    ) -> str:
        """Return the relative Parquet path of a block.

        The windows it holds name it uniquely.

        Parameters
        ----------
        config_hash : str
            The configuration hash.
        recording_id : int
            The block's recording.
        window_indices : sequence of int
            Indices of the block's windows.

        Returns
        -------
        str
            Path relative to the store's shapes folder.
        """
        first, last = min(window_indices), max(window_indices)
        key = f"{first:06d}-{last:06d}-{len(window_indices)}"
        if len(window_indices) != last - first + 1:
            import hashlib

            digest = hashlib.sha1(",".join(map(str, sorted(window_indices))).encode())
            key += "-" + digest.hexdigest()[:10]
        return f"{config_hash[:16]}/rec{recording_id:06d}/{key}.parquet"

    def commit_block(
        self,
        config_hash: str,
        code_version: str,
        recording_id: int,
        window_indices: dict[int, int],
        results: Sequence[WindowResult],
    ) -> None:
        """Store the results of a block of windows of one recording.

        The shapes go to one Parquet file (atomic write); then, in one transaction, the
        windows' modes are replaced and their status set.

        Parameters
        ----------
        config_hash, code_version : str
            Configuration hash and railmodal version of the results.
        recording_id : int
            Recording of the block.
        window_indices : dict of int to int
            Window index of each window id in ``results``.
        results : sequence of WindowResult
            One per window.
        """
        if not results:
            return
        from railmodal.batch.shapes import write_shapes

        done = [r for r in results if r.status == "done"]
        relative = self.shapes_path(
            config_hash, recording_id, [window_indices[r.window_id] for r in results]
        )
        if done:
            write_shapes(
                self.shapes_dir / relative,
                [(window_indices[r.window_id], r.shapes, r.channels) for r in done],
            )
        mode_rows = []
        for result in done:
            for k in range(len(result.frequencies_hz)):
                row: dict[str, int | float | None] = {
                    "window_id": result.window_id,
                    "mode_index": k,
                    "frequency_hz": float(result.frequencies_hz[k]),
                    "damping_ratio": float(result.damping_ratios[k]),
                }
                for name in MODE_COLUMNS:
                    values = result.quality.get(name)
                    row[name] = None if values is None else _finite(values[k])
                mode_rows.append(row)
        now = _now()
        ids = [r.window_id for r in results]
        updates = [
            {
                "wid": r.window_id,
                "new_status": r.status,
                "version": code_version,
                "message": r.error or None,
                "count": len(r.frequencies_hz) if r.status == "done" else None,
                "file": relative if r.status == "done" else None,
                "wall": float(r.elapsed_s),
                "cpu": float(r.cpu_s),
                "now": now,
            }
            for r in results
        ]
        with self.engine.begin() as conn:
            conn.execute(modes_table.delete().where(modes_table.c.window_id.in_(ids)))
            if mode_rows:
                conn.execute(modes_table.insert(), mode_rows)
            conn.execute(_UPDATE_WINDOW, updates)

    def start_run(self, config_hash: str, code_version: str, source: str, n_windows: int) -> int:
        """Record the start of a run.

        Parameters
        ----------
        config_hash : str
            The configuration hash.
        code_version : str
            The version of railmodal that ran.
        source : str
            The recordings' source (manifest or glob).
        n_windows : int
            Windows in the catalogue for the run.

        Returns
        -------
        int
            The run's id.
        """
        with self.engine.begin() as conn:
            result = conn.execute(
                runs_table.insert().values(
                    config_hash=config_hash,
                    code_version=code_version,
                    source=source,
                    started_at=_now(),
                    n_windows=n_windows,
                )
            )
            key = result.inserted_primary_key
            if key is None:  # a table with an integer primary key always returns one
                raise RuntimeError("the database returned no id for the new run")
            return int(key[0])

    def finish_run(self, run_id: int, n_processed: int) -> None:
        """Record the end of a run.

        Parameters
        ----------
        run_id : int
            The run's id (:meth:`start_run`).
        n_processed : int
            Windows processed by the run.
        """
        with self.engine.begin() as conn:
            conn.execute(
                runs_table.update()
                .where(runs_table.c.id == run_id)
                .values(finished_at=_now(), n_processed=n_processed)
            )

    def remove_orphan_shapes(self, min_age_s: float = 600.0) -> int:
        """Delete Parquet files (and stray temporary files) no stored window refers to.

        Parameters
        ----------
        min_age_s : float
            Only files older than this (s) are removed, so that a block another writer has
            just written but not yet committed survives.

        Returns
        -------
        int
            Number of files removed.
        """
        import time

        cutoff = time.time() - min_age_s
        with self.engine.connect() as conn:
            used = {
                row[0]
                for row in conn.execute(
                    sa.select(windows_table.c.shapes_file)
                    .distinct()
                    .where(windows_table.c.shapes_file.is_not(None))
                )
            }
        removed = 0
        if not self.shapes_dir.is_dir():
            return 0
        for path in self.shapes_dir.rglob("*"):
            if not path.is_file():
                continue
            relative = path.relative_to(self.shapes_dir).as_posix()
            if relative not in used and path.stat().st_mtime <= cutoff:
                path.unlink(missing_ok=True)
                removed += 1
        return removed

    # -- queries -------------------------------------------------------------------------
    def config_hashes(self) -> list[str]:
        """Return the configuration hashes with windows, most recently run first.

        Returns
        -------
        list of str
            The hashes.
        """
        with self.engine.connect() as conn:
            rows = conn.execute(
                sa.select(runs_table.c.config_hash, sa.func.max(runs_table.c.id))
                .group_by(runs_table.c.config_hash)
                .order_by(sa.func.max(runs_table.c.id).desc())
            ).all()
        return [row[0] for row in rows]

    def status_counts(self, config_hash: str | None = None) -> list[dict[str, Any]]:
        """Count the windows per config hash, vehicle, condition and status.

        Parameters
        ----------
        config_hash : str, optional
            Only this hash (default: all).

        Returns
        -------
        list of dict
            One row per group with its count.
        """
        w, r = windows_table, recordings_table
        query = (
            sa.select(
                w.c.config_hash, r.c.vehicle, r.c.condition, w.c.status, sa.func.count().label("n")
            )
            .join(r, r.c.id == w.c.recording_id)
            .group_by(w.c.config_hash, r.c.vehicle, r.c.condition, w.c.status)
            .order_by(w.c.config_hash, r.c.vehicle, r.c.condition, w.c.status)
        )
        if config_hash:
            query = query.where(w.c.config_hash == config_hash)
        with self.engine.connect() as conn:
            return [dict(row) for row in conn.execute(query).mappings()]

    def runs(self) -> list[dict[str, Any]]:
        """Return all runs, oldest first.

        Returns
        -------
        list of dict
            One row per run: id, config hash, code version, source, start and finish
            times, windows planned and processed.
        """
        with self.engine.connect() as conn:
            return [
                dict(row)
                for row in conn.execute(sa.select(runs_table).order_by(runs_table.c.id)).mappings()
            ]

    def failures(self, config_hash: str, limit: int = 20) -> list[dict[str, Any]]:
        """Return the failed windows with their error message.

        Parameters
        ----------
        config_hash : str
            The configuration hash.
        limit : int
            Most rows returned.

        Returns
        -------
        list of dict
            One row per failed window (recording, index, message).
        """
        w, r = windows_table, recordings_table
        query = (
            sa.select(r.c.path, w.c.window_index, w.c.error)
            .join(r, r.c.id == w.c.recording_id)
            .where(w.c.config_hash == config_hash, w.c.status == "failed")
            .order_by(r.c.path, w.c.window_index)
            .limit(limit)
        )
        with self.engine.connect() as conn:
            return [dict(row) for row in conn.execute(query).mappings()]

    def window_table(self, config_hash: str) -> list[dict[str, Any]]:
        """Return every window of a hash with its recording's context, ordered by time.

        Parameters
        ----------
        config_hash : str
            The configuration hash.

        Returns
        -------
        list of dict
            One row per window.
        """
        w, r = windows_table, recordings_table
        query = (
            sa.select(
                w.c.id.label("window_id"),
                w.c.window_index,
                w.c.start_sample,
                w.c.stop_sample,
                w.c.status,
                w.c.n_modes,
                w.c.shapes_file,
                w.c.code_version,
                w.c.error,
                r.c.id.label("recording_id"),
                r.c.path,
                r.c.vehicle,
                r.c.bogie,
                r.c.condition,
                r.c.speed_kmh,
                r.c.timestamp,
                r.c.wheel_state,
                r.c.wheel_diameter_m,
                r.c.sample_rate_hz,
            )
            .join(r, r.c.id == w.c.recording_id)
            .where(w.c.config_hash == config_hash)
            .order_by(r.c.timestamp, r.c.path, w.c.window_index)
        )
        with self.engine.connect() as conn:
            return [dict(row) for row in conn.execute(query).mappings()]

    def mode_rows(self, config_hash: str) -> list[dict[str, Any]]:
        """Return every stored mode of a hash.

        Parameters
        ----------
        config_hash : str
            The configuration hash.

        Returns
        -------
        list of dict
            Window id, mode index, frequency (Hz), damping ratio and quality columns.
        """
        m, w = modes_table, windows_table
        query = (
            sa.select(m)
            .join(w, w.c.id == m.c.window_id)
            .where(w.c.config_hash == config_hash)
            .order_by(m.c.window_id, m.c.mode_index)
        )
        with self.engine.connect() as conn:
            return [dict(row) for row in conn.execute(query).mappings()]

    def window_modes(self, config_hash: str, vehicle: str | None = None) -> list[WindowModes]:
        """The done windows of a hash with their modes and shapes (optionally one vehicle).

        The window time is the recording's timestamp plus the window's offset; shapes are
        read from the Parquet files.

        Parameters
        ----------
        config_hash : str
            The configuration hash.
        vehicle : str, optional
            Only this vehicle's windows.

        Returns
        -------
        list of WindowModes
            The windows with their modes (Hz, damping ratios) and shapes.
        """
        from railmodal.batch.shapes import read_shapes
        from railmodal.batch.tracking import WindowModes

        windows = [
            w
            for w in self.window_table(config_hash)
            if w["status"] == "done" and (vehicle is None or w["vehicle"] == vehicle)
        ]
        wanted = {w["window_id"] for w in windows}
        modes: dict[int, list[dict[str, Any]]] = {}
        for row in self.mode_rows(config_hash):
            if row["window_id"] in wanted:
                modes.setdefault(row["window_id"], []).append(row)
        files: dict[str, dict[int, tuple[np.ndarray, tuple[str, ...]]]] = {}
        out = []
        for w in windows:
            rows = sorted(modes.get(w["window_id"], []), key=lambda r: r["mode_index"])
            shapes = np.zeros((0, len(rows)), complex)
            names: tuple[str, ...] = ()
            if rows and w["shapes_file"]:
                if w["shapes_file"] not in files:
                    path = self.shapes_dir / w["shapes_file"]
                    files[w["shapes_file"]] = read_shapes(path) if path.is_file() else {}
                shapes, names = files[w["shapes_file"]].get(w["window_index"], (shapes, ()))
            time = None
            if w["timestamp"]:
                time = datetime.fromisoformat(w["timestamp"]) + timedelta(
                    seconds=w["start_sample"] / w["sample_rate_hz"]
                )
            out.append(
                WindowModes(
                    w["window_id"],
                    w["path"],
                    w["window_index"],
                    w["vehicle"],
                    w["bogie"],
                    w["condition"],
                    w["wheel_state"],
                    w["speed_kmh"],
                    w["wheel_diameter_m"],
                    time,
                    np.array([r["frequency_hz"] for r in rows]),
                    np.array([r["damping_ratio"] for r in rows]),
                    shapes,
                    tuple(names),
                )
            )
        return out

    def latest_config_hash(self) -> str:
        """Return the hash of the most recent run.

        Returns
        -------
        str
            The configuration hash.

        Raises
        ------
        InputError
            The store has no run.
        """
        hashes = self.config_hashes()
        if not hashes:
            raise InputError("the store holds no run yet", source=self.location)
        return hashes[0]

    def resolve_config_hash(self, prefix: str | None) -> str:
        """Return the full hash starting with ``prefix``.

        Parameters
        ----------
        prefix : str or None
            Leading digits of a hash; None for the latest run's.

        Returns
        -------
        str
            The configuration hash.

        Raises
        ------
        InputError
            No hash, or more than one, starts with ``prefix``.
        """
        if prefix is None:
            return self.latest_config_hash()
        matches = [h for h in self.config_hashes() if h.startswith(prefix)]
        if len(matches) != 1:
            raise InputError(f"{len(matches)} configurations match {prefix!r}", field="config_hash")
        return matches[0]


def _finite(value: Any) -> float | None:
    number = float(value)
    return number if np.isfinite(number) else None


def _chunks(values: list[dict[str, Any]], size: int) -> Iterable[list[dict[str, Any]]]:
    for start in range(0, len(values), size):
        yield values[start : start + size]
