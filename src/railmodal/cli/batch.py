"""``railmodal batch``: OMA over many recordings, the results store, trends and alarms."""

from __future__ import annotations

import csv
import io
import sys
from contextlib import AbstractContextManager
from pathlib import Path

import click

from railmodal._optional import require
from railmodal.cli._common import echo, print_table, progress_bar
from railmodal.errors import InputError

_STORE_HELP = (
    "Results store: an SQLite file path or a postgresql:// URL (env RAILMODAL_BATCH_STORE)."
)
_FILE = click.Path(dir_okay=False, path_type=Path)


def _store_option(func):
    return click.option(
        "--store",
        "store_location",
        default="railmodal_batch.db",
        envvar="RAILMODAL_BATCH_STORE",
        show_default=True,
        help=_STORE_HELP,
    )(func)


def _require_store() -> None:
    """Fail with the pip hint before importing the store (it needs SQLAlchemy)."""
    require("sqlalchemy", "batch", "the batch result store")


def _open_store(location: str, create: bool, shapes_dir: Path | None = None):
    _require_store()
    from railmodal.batch.store import ResultStore

    with store_errors(location):
        return ResultStore(location, shapes_dir=shapes_dir, create=create)


def store_errors(location: str) -> AbstractContextManager[None]:
    """Return a context that turns database errors into one line naming the store.

    Parameters
    ----------
    location : str
        The store (file or database URL), named in the message.

    Returns
    -------
    contextlib.AbstractContextManager
        :func:`railmodal.batch.store.store_errors` for ``location``.
    """
    _require_store()
    from railmodal.batch.store import store_errors as errors

    return errors(location)


@click.group()
def batch() -> None:
    """Fleet monitoring: batch OMA over many recordings, a results store and trends.

    \b
    railmodal batch run MANIFEST|GLOB --config oma.yaml [--store fleet.db]
    railmodal batch status
    railmodal batch trends --vehicle V1 --mode 1 --plot trend.png
    railmodal batch alarms
    """


@batch.command("run")
@click.argument("source")
@click.option(
    "--config",
    "config_path",
    type=_FILE,
    help="oma.yaml: OMA, window, tracking and alarm settings (default: the "
    "defaults of `railmodal batch` documented in docs/batch.md).",
)
@_store_option
@click.option(
    "--shapes-dir",
    type=click.Path(file_okay=False, path_type=Path),
    help="Folder of the Parquet shape files (needed for a new PostgreSQL store; "
    "SQLite default: <store>_shapes beside the file).",
)
@click.option(
    "--scheduler",
    metavar="ADDRESS",
    help="Dask scheduler tcp://host:port, or 'local' for a local Dask cluster "
    "(default: a local process pool).",
)
@click.option(
    "--workers",
    type=click.IntRange(min=1),
    help="Worker processes of the local pool/cluster (default: CPU count).",
)
@click.option(
    "--block-size",
    type=click.IntRange(min=1),
    help="Windows per task (default: automatic, at most 16).",
)
@click.option("--retry-failed", is_flag=True, help="Process failed windows again.")
def run_command(
    source: str,
    config_path: Path | None,
    store_location: str,
    shapes_dir: Path | None,
    scheduler: str | None,
    workers: int | None,
    block_size: int | None,
    retry_failed: bool,
) -> None:
    """Identify the modes of every window of the recordings in SOURCE.

    SOURCE is a manifest (.csv/.yaml listing path, vehicle, bogie, condition, speed_kmh,
    timestamp, wheel_state) or a glob of recordings ("data/**/*.npz", quoted). Windows
    already done with the same configuration are skipped: a killed run resumes.
    """
    from railmodal.batch.config import BatchConfig, load_batch_config
    from railmodal.batch.manifest import resolve_recordings

    _require_store()
    from railmodal.batch.runner import run_batch

    config = load_batch_config(config_path) if config_path else BatchConfig()
    entries = resolve_recordings(source)
    if not entries:
        raise InputError("no recording found", source=source)
    if scheduler is not None and scheduler != "local" and "://" not in scheduler:
        raise InputError("expected tcp://host:port or 'local'", field="--scheduler")
    with store_errors(store_location):
        store = _open_store(store_location, create=True, shapes_dir=shapes_dir)
        try:
            with progress_bar() as progress:
                summary = run_batch(
                    entries,
                    config,
                    store,
                    workers=workers,
                    scheduler=scheduler,
                    block_size=block_size,
                    retry_failed=retry_failed,
                    progress=progress,
                )
            store.remove_orphan_shapes()
            failures = store.failures(summary.config_hash, limit=200) if summary.n_failed else []
        finally:
            store.dispose()
    for path in summary.changed:
        click.echo(
            f"railmodal: warning: {path}: changed since its results were stored; processed again",
            err=True,
        )
    for finding in summary.findings[:20]:  # the quality gate's findings, each once
        click.echo(f"railmodal: warning: {finding}", err=True)
    if len(summary.findings) > 20:
        click.echo(
            f"railmodal: warning: … and {len(summary.findings) - 20} more finding(s)", err=True
        )
    processed = summary.n_done + summary.n_failed
    rate = f", {summary.throughput_per_s:.2f} windows/s" if processed else ""
    elsewhere = f", {summary.n_elsewhere} with another driver" if summary.n_elsewhere else ""
    line = (
        f"{len(entries)} recording(s), {summary.n_windows} window(s): "
        f"{summary.n_skipped} already stored, {summary.n_done} done, "
        f"{summary.n_failed} failed, {summary.n_left} left{elsewhere} "
        f"[{summary.engine}{rate}; config {summary.config_hash[:12]}]"
    )
    echo(line)
    for message in summary.errors[:10]:
        click.echo(f"railmodal: task error: {message}", err=True)
    if summary.n_windows == 0:
        click.echo(
            "railmodal: error: no analysis window in the recordings (each is shorter "
            "than one window?); nothing was identified",
            err=True,
        )
        sys.exit(1)
    if summary.n_left:
        click.echo(
            f"railmodal: {summary.n_left} window(s) not processed; run again to resume", err=True
        )
        sys.exit(1)
    reasons: dict[str, int] = {}
    for failure in failures:
        reasons[failure["error"] or "?"] = reasons.get(failure["error"] or "?", 0) + 1
    for reason, count in list(reasons.items())[:3]:
        click.echo(f"railmodal: warning: {count} window(s): {reason}", err=True)
    if summary.n_failed:
        click.echo(
            f"railmodal: error: {summary.n_failed} of {processed} window(s) failed "
            "(`railmodal batch status` lists them; --retry-failed runs them again)",
            err=True,
        )
        sys.exit(1)


@batch.command("status")
@_store_option
@click.option("--config-hash", help="Show one configuration (prefix of its hash).")
def status_command(store_location: str, config_hash: str | None) -> None:
    """Runs and window counts (done / failed / pending) per vehicle and condition."""
    store = _open_store(store_location, create=False)
    try:
        with store_errors(store_location):
            runs = store.runs()
            if config_hash:
                config_hash = store.resolve_config_hash(config_hash)
            counts = store.status_counts(config_hash)
            failures = store.failures(config_hash or store.latest_config_hash())
    finally:
        store.dispose()
    print_table(
        "runs",
        ["run", "config", "version", "started", "finished", "windows", "processed"],
        [
            [
                r["id"],
                r["config_hash"][:12],
                r["code_version"],
                r["started_at"],
                r["finished_at"] or "(killed or running)",
                r["n_windows"],
                r["n_processed"],
            ]
            for r in runs
        ],
    )
    table: dict[tuple[str, str, str], dict[str, int]] = {}
    for row in counts:
        key = (row["config_hash"][:12], row["vehicle"], row["condition"])
        table.setdefault(key, {})[row["status"]] = row["n"]
    print_table(
        "windows",
        ["config", "vehicle", "condition", "done", "failed", "pending"],
        [
            [*key, c.get("done", 0), c.get("failed", 0), c.get("pending", 0)]
            for key, c in sorted(table.items())
        ],
    )
    if failures:
        print_table(
            "failed windows (first 20)",
            ["recording", "window", "error"],
            [[Path(f["path"]).name, f["window_index"], f["error"]] for f in failures],
        )
    total = {s: sum(c.get(s, 0) for c in table.values()) for s in ("done", "failed", "pending")}
    echo(f"{total['done']} done, {total['failed']} failed, {total['pending']} pending")


def _analysis(
    store_location: str, config_path: Path | None, vehicle: str | None, config_hash: str | None
):
    from railmodal.batch.config import BatchConfig, load_alarm_plan, load_batch_config
    from railmodal.batch.tracking import track_modes

    config = load_batch_config(config_path) if config_path else BatchConfig()
    plan = load_alarm_plan(config)
    store = _open_store(store_location, create=False)
    try:
        with store_errors(store_location):
            full_hash = store.resolve_config_hash(config_hash)
            windows = store.window_modes(full_hash, vehicle)
    finally:
        store.dispose()
    if vehicle is not None and not windows:
        raise InputError(f"no processed window of vehicle {vehicle!r}", field="--vehicle")
    return config, plan, track_modes(windows, config.tracking)


@batch.command("trends")
@_store_option
@click.option("--vehicle", required=True, help="Vehicle name (as in the manifest).")
@click.option(
    "--mode",
    "mode_number",
    type=click.IntRange(min=1),
    default=1,
    show_default=True,
    help="Tracked mode number (1 = lowest tracked mode of each condition).",
)
@click.option(
    "--condition", "conditions", multiple=True, help="Load condition(s) to show (default: all)."
)
@click.option(
    "--config",
    "config_path",
    type=_FILE,
    help="oma.yaml whose tracking and alarm settings to use (default: defaults).",
)
@click.option("--config-hash", help="Configuration (hash prefix; default: the latest run's).")
@click.option("--plot", "plot_out", type=_FILE, help="Write the trend chart (PNG).")
@click.option("--csv", "csv_out", type=_FILE, help="Write the per-window trend table (CSV).")
def trends_command(
    store_location: str,
    vehicle: str,
    mode_number: int,
    conditions: tuple[str, ...],
    config_path: Path | None,
    config_hash: str | None,
    plot_out: Path | None,
    csv_out: Path | None,
) -> None:
    """Trend of one mode of one vehicle per load condition, with drift and band margins."""
    from railmodal.batch.tracking import drift_status, forbidden_bands, trend_rows
    from railmodal.io.atomic import atomic_write_text

    config, plan, groups = _analysis(store_location, config_path, vehicle, config_hash)
    selected = [
        tracks
        for (_, _, condition), tracks in groups.items()
        if not conditions or condition in conditions
    ]
    chosen = [
        next(t for t in tracks if t.number == mode_number)
        for tracks in selected
        if any(t.number == mode_number for t in tracks)
    ]
    if not chosen:
        raise InputError(f"vehicle {vehicle!r} has no tracked mode {mode_number}", field="--mode")
    rows = [row for track in chosen for row in trend_rows(track)]
    print_table(
        f"{vehicle} mode {mode_number}: median per recording",
        [
            "bogie",
            "condition",
            "recording",
            "time",
            "speed km/h",
            "windows",
            "f (Hz)",
            "std (Hz)",
            "ζ (%)",
        ],
        [
            [
                r.bogie,
                r.condition,
                Path(r.path).name,
                r.time.isoformat(timespec="minutes") if r.time else "",
                r.speed_kmh,
                r.n_windows,
                r.frequency_hz,
                r.frequency_std_hz,
                100 * r.damping_ratio,
            ]
            for r in rows
        ],
    )
    statuses = [drift_status(t, config.tracking, config.alarms, plan) for t in chosen]
    _print_statuses(f"{vehicle} mode {mode_number}: drift", statuses)
    if csv_out is not None:
        text = io.StringIO()
        writer = csv.writer(text, lineterminator="\n")
        writer.writerow(
            [
                "vehicle",
                "bogie",
                "condition",
                "mode",
                "recording",
                "window",
                "time",
                "speed_kmh",
                "frequency_hz",
                "damping_ratio",
                "mac",
            ]
        )
        for track in chosen:
            for p in track.points:
                w = p.window
                writer.writerow(
                    [
                        w.vehicle,
                        w.bogie,
                        w.condition,
                        track.number,
                        w.path,
                        w.window_index,
                        w.time.isoformat() if w.time else "",
                        "" if w.speed_kmh is None else w.speed_kmh,
                        repr(p.frequency_hz),
                        repr(p.damping_ratio),
                        repr(p.mac),
                    ]
                )
        atomic_write_text(csv_out, text.getvalue())
        echo(f"trend table written to {csv_out}")
    if plot_out is not None:
        from railmodal.plots.trends import save_trend_chart

        bands = {}
        for track in chosen:
            last = track.points[-1].window
            bands[track.group[2]] = forbidden_bands(
                config.alarms, plan, track.number, last.speed_kmh, last.wheel_diameter_m
            )
        save_trend_chart(chosen, plot_out, bands, title=f"{vehicle}: mode {mode_number}")
        echo(f"chart written to {plot_out}")


def _print_statuses(title: str, statuses) -> None:
    print_table(
        title,
        [
            "vehicle",
            "bogie",
            "cond.",
            "mode",
            "n",
            "base Hz",
            "latest Hz",
            "drift %",
            "Hz/day",
            "margin %",
            "level",
            "why",
        ],
        [
            [
                s.vehicle,
                s.bogie,
                s.condition,
                s.mode,
                s.n_windows,
                f"{s.baseline_hz:.2f}",
                f"{s.latest_hz:.2f}",
                f"{s.drift_percent:+.2f}",
                f"{s.slope_hz_per_day:+.3f}",
                "" if s.margin_percent == float("inf") else f"{s.margin_percent:.2f}",
                s.level,
                "; ".join(s.reasons),
            ]
            for s in statuses
        ],
    )


@batch.command("alarms")
@_store_option
@click.option(
    "--config",
    "config_path",
    type=_FILE,
    help="oma.yaml whose tracking and alarm settings to use (default: defaults).",
)
@click.option("--config-hash", help="Configuration (hash prefix; default: the latest run's).")
@click.option("--vehicle", help="Only this vehicle.")
@click.option("--all", "show_all", is_flag=True, help="List every track, not only alarms.")
@click.option("--fail-on-alarm", is_flag=True, help="Exit with code 1 if any track is in alarm.")
def alarms_command(
    store_location: str,
    config_path: Path | None,
    config_hash: str | None,
    vehicle: str | None,
    show_all: bool,
    fail_on_alarm: bool,
) -> None:
    """Drift alarms of every tracked mode (drift from baseline, margin to avoid bands)."""
    from railmodal.batch.tracking import drift_status

    config, plan, groups = _analysis(store_location, config_path, vehicle, config_hash)
    statuses = [
        drift_status(t, config.tracking, config.alarms, plan)
        for tracks in groups.values()
        for t in tracks
    ]
    shown = statuses if show_all else [s for s in statuses if s.level != "ok"]
    _print_statuses("tracked modes" if show_all else "warnings and alarms", shown)
    n_alarm = sum(s.level == "alarm" for s in statuses)
    n_warn = sum(s.level == "warning" for s in statuses)
    echo(f"{len(statuses)} tracked mode(s): {n_alarm} alarm(s), {n_warn} warning(s)")
    if fail_on_alarm and n_alarm:
        sys.exit(1)


@batch.command("synth")
@click.argument("folder", type=click.Path(file_okay=False))
@click.option("--vehicles", type=click.IntRange(1, 50), default=2, show_default=True)
@click.option("--days", type=click.IntRange(1, 1000), default=5, show_default=True)
@click.option(
    "--conditions", default="AW0,AW3", show_default=True, help="Load conditions recorded each day."
)
@click.option(
    "--windows",
    "windows_per_recording",
    type=click.IntRange(1, 10000),
    default=10,
    show_default=True,
    help="Windows per recording.",
)
@click.option(
    "--window-length",
    "window_length_s",
    type=click.FloatRange(0.5, 600),
    default=4.0,
    show_default=True,
    help="Window length in s.",
)
@click.option(
    "--drift",
    "drift_percent_per_day",
    type=float,
    default=-0.4,
    show_default=True,
    help="Drift of mode 1 of the last vehicle in % per day.",
)
def synth_command(
    folder: str,
    vehicles: int,
    days: int,
    conditions: str,
    windows_per_recording: int,
    window_length_s: float,
    drift_percent_per_day: float,
) -> None:
    """Write a synthetic fleet (NPZ recordings and manifest.csv) with known drifting modes.

    Modes at 43.8, 62.0 and 102.6 Hz (AW0, day 0), lowered by the load (8 % added mass per
    AW step); mode 1 of the last vehicle drifts by --drift % per day.
    """
    from railmodal.batch.manifest import CONDITIONS
    from railmodal.batch.synthetic import FleetSpec, write_fleet
    from railmodal.io.atomic import prepare_output_dir

    prepare_output_dir(folder)

    names = tuple(c.strip() for c in conditions.split(",") if c.strip())
    bad = [c for c in names if c not in CONDITIONS]
    if bad or not names:
        raise InputError(
            f"expected conditions among {', '.join(CONDITIONS)}, got {bad}", field="--conditions"
        )
    vehicle_names = tuple(f"V{i + 1}" for i in range(vehicles))
    spec = FleetSpec(
        vehicles=vehicle_names,
        conditions=names,
        days=days,
        windows_per_recording=windows_per_recording,
        window_length_s=window_length_s,
        drift_per_day={vehicle_names[-1]: (drift_percent_per_day / 100, 0.0, 0.0)},
    )
    manifest = write_fleet(spec, folder)
    echo(
        f"{spec.n_windows} windows in {len(vehicle_names) * len(names) * days} recordings; "
        f"manifest {manifest}"
    )
    last = vehicle_names[-1]
    print_table(
        "true frequencies (Hz) of the first and last day",
        ["vehicle", "condition", "day", "mode 1", "mode 2", "mode 3"],
        [
            [v, c, d, *spec.true_frequencies_hz(v, c, d)]
            for v in dict.fromkeys((vehicle_names[0], last))
            for c in names
            for d in (0, days - 1)
        ],
    )
