"""The one output writer (railmodal.io.atomic) and every CLI output option that uses it.

Targets: a symbolic link stays a link, a FIFO and a device are written, ``-`` is standard
output, a folder / an empty name / an unwritable folder give one line and exit 2, and no
temporary file survives an exception, SIGINT or SIGTERM (stale ones are pruned).
"""

from __future__ import annotations

import json
import math
import os
import signal
import stat
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from railmodal.cli import cli
from railmodal.errors import InputError
from railmodal.io.atomic import (
    TEMP_TAG,
    _host_tag,
    atomic_path,
    atomic_write,
    atomic_write_text,
    check_output_target,
    prepare_output_dir,
    prune_stale_temporaries,
)
from tests._helpers import run_cli, subprocess_env

IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


def one_line_error(code, err):
    lines = [line for line in err.splitlines() if line.strip()]
    return code == 2 and len(lines) == 1 and lines[0].startswith("railmodal: error:")


def _write_decay(path, rate=200.0, duration=6.0):
    t = np.arange(round(rate * duration)) / rate
    rng = np.random.default_rng(1)
    data = np.zeros((3, t.size))
    for f, zeta in ((2.0, 0.03), (7.0, 0.02)):
        wd = 2 * math.pi * f
        data += np.outer(rng.standard_normal(3), np.exp(-zeta * wd * t) * np.cos(wd * t + 0.2))
    np.savez(path, data=data, fs=rate, channels=np.array(["a1", "a2", "a3"]))
    return path


# --- the writer itself --------------------------------------------------------------------


def test_symlink_stays_a_link_and_its_target_gets_the_content(tmp_path):
    real = tmp_path / "real.json"
    real.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(real.name)
    atomic_write_text(link, "new")
    assert link.is_symlink() and os.readlink(link) == "real.json"
    assert real.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.json", "real.json"]


def test_dangling_symlink_creates_its_target(tmp_path):
    link = tmp_path / "link.json"
    link.symlink_to("sub/target.json")
    atomic_write_text(link, "x")
    assert link.is_symlink() and (tmp_path / "sub" / "target.json").read_text() == "x"


def test_fifo_is_written_not_replaced(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    received = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_bytes()))
    reader.start()
    atomic_write_text(fifo, "through the pipe")
    reader.join(10)
    assert received == [b"through the pipe"]
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_device_is_written_directly():
    with atomic_write("/dev/null") as handle:
        handle.write("discarded")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    with atomic_path("/dev/null", suffix=".png") as tmp:
        tmp.write_bytes(b"png")


def test_full_device_gives_one_input_error():
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full")
    with pytest.raises(InputError, match="No space left"):
        atomic_write_text("/dev/full", "x" * 10000)


def test_dash_writes_to_stdout(capsys):
    atomic_write_text("-", '{"a": 1}\n')
    with atomic_path("-", suffix=".csv") as tmp:
        tmp.write_text("b,c\n")
    assert capsys.readouterr().out == '{"a": 1}\nb,c\n'
    assert not Path("-").exists()


@pytest.mark.parametrize("bad", ["", "   "])
def test_empty_name_is_refused(bad):
    with pytest.raises(InputError, match="empty output file name"):
        check_output_target(bad)


def test_folder_and_folder_like_names_are_refused(tmp_path):
    with pytest.raises(InputError, match="is a folder"):
        atomic_write_text(tmp_path, "x")
    with pytest.raises(InputError, match="names a folder"):
        atomic_write_text(f"{tmp_path}/new/", "x")
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match=r"Not a directory|a file of that name"):
        atomic_write_text(tmp_path / "file" / "out.json", "x")
    with pytest.raises(InputError, match="is a file"):
        prepare_output_dir(tmp_path / "file")


def test_folder_that_cannot_be_created_or_written():
    with pytest.raises(InputError, match="cannot create the output folder"):
        atomic_write_text("/proc/railmodal-no-such/out.json", "x")
    with pytest.raises(InputError, match="cannot write"):
        atomic_write_text("/proc/railmodal-out.json", "x")
    with pytest.raises(InputError, match="cannot write"), atomic_path("/proc/rm.png") as tmp:
        tmp.write_bytes(b"never")


@pytest.mark.skipif(IS_ROOT, reason="root writes into read-only folders")
def test_read_only_folder(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        with pytest.raises(InputError, match="permission denied"):
            atomic_write_text(folder / "x.json", "x")
        with pytest.raises(InputError, match="permission denied"):
            prepare_output_dir(folder / "plots")
    finally:
        folder.chmod(0o755)


def test_exception_leaves_target_and_no_temporary(tmp_path):
    target = tmp_path / "a.csv"
    target.write_text("old")
    with pytest.raises(KeyboardInterrupt), atomic_write(target) as handle:
        handle.write("partial")
        raise KeyboardInterrupt
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("partial")
        raise RuntimeError
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.csv"]


def test_existing_file_keeps_its_permissions(tmp_path):
    target = tmp_path / "a.txt"
    target.write_text("old")
    target.chmod(0o640)
    atomic_write_text(target, "new")
    assert stat.S_IMODE(target.stat().st_mode) == 0o640


def test_stale_temporaries_are_pruned_live_ones_kept(tmp_path):
    target = tmp_path / "big.csv"
    host = _host_tag()
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    stale = tmp_path / f".big.csv.{TEMP_TAG}-{host}-{dead}-0123abcd.tmp"
    live = tmp_path / f".big.csv.{TEMP_TAG}-{host}-{os.getpid()}-0123abce.tmp"
    other_host = tmp_path / f".big.csv.{TEMP_TAG}-ffffff-{dead}-0123abcf.tmp"
    old_other_host = tmp_path / f".big.csv.{TEMP_TAG}-fffffe-{dead}-0123abd0.tmp"
    legacy = tmp_path / ".big.csv.ab12_xyz.tmp"
    unrelated = tmp_path / ".big.csv.notes"
    for path in (stale, live, other_host, old_other_host, legacy, unrelated):
        path.write_text("x")
    week = time.time() - 8 * 24 * 3600
    os.utime(old_other_host, (week, week))
    os.utime(legacy, (week, week))
    atomic_write_text(target, "new")
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == sorted([target.name, live.name, other_host.name, unrelated.name])
    assert prune_stale_temporaries(target) == []


_KILL_SCRIPT = textwrap.dedent(
    """
    import signal, sys, time
    from railmodal.io.atomic import atomic_write, atomic_path
    # As in a terminal (a background job of a script starts with SIGINT ignored).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    target, kind = sys.argv[1], sys.argv[2]
    if kind == "file":
        with atomic_write(target) as handle:
            handle.write("x" * 100000)
            handle.flush()
            print("writing", flush=True)
            for _ in range(600):  # short sleeps: a signal that a BLAS thread received
                time.sleep(0.1)   # is acted on at the next return to the interpreter
    else:
        with atomic_path(target) as tmp:
            tmp.write_bytes(b"p" * 1000)
            print("writing", flush=True)
            for _ in range(600):
                time.sleep(0.1)
    """
)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT, signal.SIGHUP])
@pytest.mark.parametrize("kind", ["file", "path"])
def test_signal_during_write_removes_the_temporary(tmp_path, signum, kind):
    target = tmp_path / "out.csv"
    target.write_text("old")
    proc = subprocess.Popen(
        [sys.executable, "-c", _KILL_SCRIPT, str(target), kind],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=subprocess_env(),
        text=True,
    )
    assert proc.stdout.readline().strip() == "writing"
    assert len(list(tmp_path.iterdir())) == 2  # the target and its temporary
    proc.send_signal(signum)
    proc.wait(20)
    assert proc.returncode != 0
    assert [p.name for p in tmp_path.iterdir()] == ["out.csv"]
    assert target.read_text() == "old"


# --- every CLI output option -----------------------------------------------------------------


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("inputs")
    _write_decay(folder / "drop.npz")
    modes = {
        "modes": [
            {
                "frequency_hz": f,
                "damping_ratio": 0.02,
                "shape": {"n1:z": 1.0, "n2:z": s, "n3:z": 0.5},
            }
            for f, s in ((5.0, 1.0), (9.0, -1.0))
        ]
    }
    (folder / "a.json").write_text(json.dumps(modes))
    (folder / "b.json").write_text(json.dumps(modes))
    (folder / "adir").mkdir()
    (folder / "afile").write_text("x")
    return folder


def _commands(d: Path) -> dict[str, list[str]]:
    return {
        "vehicle modes --json": ["vehicle", "modes", "--preset", "metro", "--json"],
        "vehicle modes --csv": ["vehicle", "modes", "--preset", "metro", "--csv"],
        "vehicle modes --report": ["vehicle", "modes", "--preset", "metro", "--report"],
        "identify --json": ["identify", "decay", str(d / "drop.npz"), "--fmax", "10", "--json"],
        "identify --report": ["identify", "decay", str(d / "drop.npz"), "--fmax", "10", "--report"],
        "identify --plots": ["identify", "decay", str(d / "drop.npz"), "--fmax", "10", "--plots"],
        "plan --json": ["plan", "--mode", "10", "--speed", "100", "--json"],
        "plan --csv": ["plan", "--mode", "10", "--speed", "100", "--csv"],
        "plan --chart": ["plan", "--mode", "10", "--speed", "100", "--chart"],
        "correlate --json": ["correlate", str(d / "a.json"), str(d / "b.json"), "--json"],
        "correlate --csv": ["correlate", str(d / "a.json"), str(d / "b.json"), "--csv"],
        "data convert": ["data", "convert", str(d / "drop.npz")],
        "oma compare --json": ["oma", "compare", str(d / "a.json"), str(d / "b.json"), "--json"],
        "batch synth": ["batch", "synth", "--vehicles", "1", "--days", "1", "--windows", "1"],
        "demo --out": ["demo", "--quick", "--no-report", "--out"],
    }


_BAD_TARGETS = {
    "empty": lambda d: "",
    "folder": lambda d: str(d / "adir"),
    "under a file": lambda d: str(d / "afile" / "out.csv"),
    "uncreatable folder": lambda d: "/proc/railmodal-none/out.csv",
    "unwritable folder": lambda d: "/proc/out.csv",
    "NUL in the name": lambda d: str(d / "a\x00b.csv"),
}


@pytest.mark.parametrize("bad", list(_BAD_TARGETS))
@pytest.mark.parametrize("command", list(_commands(Path("."))))
def test_bad_output_target_gives_one_line(inputs, command, bad):
    args = [*_commands(inputs)[command], _BAD_TARGETS[bad](inputs)]
    if command in ("identify --plots", "batch synth", "demo --out") and bad == "folder":
        pytest.skip("a folder is what this option wants")
    code, _out, err = run_cli(args)
    assert one_line_error(code, err), (code, err)
    assert "Traceback" not in err


def test_json_dash_writes_the_document_to_stdout(inputs):
    result = CliRunner().invoke(
        cli, ["identify", "decay", str(inputs / "drop.npz"), "--fmax", "10", "--json", "-"]
    )
    assert result.exit_code == 0, result.output
    document = json.loads(result.stdout)
    assert document["channels"] == ["a1", "a2", "a3"]
    assert not (Path.cwd() / "-").exists()
    assert "Free decay" in result.stderr  # the table went to stderr


def test_json_to_a_symlink_keeps_the_link(inputs, tmp_path):
    real = tmp_path / "store" / "modes.json"
    real.parent.mkdir()
    real.write_text("{}")
    link = tmp_path / "link.json"
    link.symlink_to(real)
    result = CliRunner().invoke(cli, ["vehicle", "modes", "--preset", "metro", "--json", str(link)])
    assert result.exit_code == 0, result.output
    assert link.is_symlink()
    assert json.loads(real.read_text())["modes"]
