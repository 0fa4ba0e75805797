"""Fault injection: a user's files are never lost, whatever happens to a run.

Out-dir ownership (a file, a foreign non-empty directory, ``.``), a read-only destination,
a full file system (a small tmpfs), SIGINT/SIGTERM/SIGKILL at many moments (to the parent
alone and to the whole process group), concurrent runs into one directory, a read-only
HOME and TMPDIR. After each: the previous results byte-identical or the new ones
complete, and no stray files (in the out parent, TMPDIR, HOME) or processes.

Every run is a subprocess with its own HOME and TMPDIR and a tag in its environment, by
which the test finds any process the run left behind (``/proc/*/environ``).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "l35.yaml"
BEAM = ["--set", "mesh.element=beam"]
#: a quick run with a small, complete result set (no harmonic, no figures)
TINY = [*BEAM, "--set", "harmonic=null", "--set", "output.plots=false", "--set", "output.vtu=false"]
TAG = "JERKFEM_FAULT_TEST"


# --------------------------------------------------------------------------- helpers


class Sandbox:
    """A parent directory for results, and a private HOME and TMPDIR for the runs."""

    def __init__(self, root: Path, home: Path):
        self.root = root
        self.parent = root / "work"
        self.tmp = root / "tmp"
        self.home = home
        for d in (self.parent, self.tmp):
            d.mkdir(parents=True, exist_ok=True)
        self.case = self.parent / "l35.yaml"
        shutil.copy(CASE, self.case)
        self.tag = uuid.uuid4().hex

    def env(self, **extra: str) -> dict[str, str]:
        env = dict(os.environ)
        env.update(
            PYTHONPATH=os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep),
            HOME=str(self.home), TMPDIR=str(self.tmp), **{TAG: self.tag},
        )  # fmt: skip
        env.pop("MPLCONFIGDIR", None)
        env.pop("XDG_CONFIG_HOME", None)
        env.pop("XDG_CACHE_HOME", None)
        env.update(extra)
        return env

    def start(self, out: str | Path, *extra: str, env=None, **popen) -> subprocess.Popen:
        return subprocess.Popen(
            [sys.executable, "-m", "fem.cli", "run", str(self.case), "--out", str(out), *extra],
            cwd=self.parent, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
            env=env or self.env(), **popen,
        )  # fmt: skip

    def run(self, out, *extra, env=None, timeout=300) -> tuple[int, str]:
        p = self.start(out, *extra, env=env)
        _, err = p.communicate(timeout=timeout)
        return p.returncode, err

    def processes(self) -> list[int]:
        """Living processes carrying this sandbox's tag."""
        found = []
        needle = f"{TAG}={self.tag}".encode()
        for d in Path("/proc").iterdir():
            if not d.name.isdigit():
                continue
            with contextlib.suppress(OSError):
                if needle in (d / "environ").read_bytes().split(b"\0"):
                    status = (d / "stat").read_text().rsplit(")", 1)[1].split()[0]
                    if status != "Z":
                        found.append(int(d.name))
        return found

    def assert_no_processes(self, wait_s: float = 10.0) -> None:
        t0 = time.time()
        while self.processes() and time.time() - t0 < wait_s:
            time.sleep(0.05)
        assert not self.processes(), "a run left processes behind"

    def state(self) -> dict[str, set[str]]:
        """Everything in the out parent, TMPDIR and HOME (relative paths)."""
        return {name: _tree(d) for name, d in
                (("parent", self.parent), ("tmp", self.tmp), ("home", self.home))}  # fmt: skip


def _tree(d: Path) -> set[str]:
    return {str(p.relative_to(d)) for p in d.rglob("*")} if d.exists() else set()


def digest(d: Path) -> dict[str, str]:
    """Relative path -> SHA-256 of every file under ``d``."""
    return {
        str(p.relative_to(d)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(d.rglob("*"))
        if p.is_file()
    }


def assert_complete(out: Path) -> dict:
    """``out`` is one complete result set of one run: the manifest lists exactly the
    files there, and the tables belong to the summary."""
    manifest = json.loads((out / ".jerkfem-results.json").read_text())
    files = {str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()}
    assert files == {*manifest["files"], ".jerkfem-results.json"}
    summary = json.loads((out / "summary.json").read_text())
    modes = (out / "modes.csv").read_text().splitlines()
    assert len(modes) - 1 == len(summary["modal"]["frequencies_hz"])
    if "harmonic" in summary:
        rows = len((out / "frf.csv").read_text().splitlines()) - 1
        assert rows == summary["harmonic"]["n_frequencies"]
    return summary


def one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert "Traceback" not in err, err
    return lines[-1]


def mount_tmpfs(d: Path, options: str) -> bool:
    d.mkdir(parents=True, exist_ok=True)
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(d)],
                       capture_output=True)  # fmt: skip
    return r.returncode == 0


@contextlib.contextmanager
def tmpfs(d: Path, options: str):
    if not mount_tmpfs(d, options):
        pytest.skip("cannot mount a tmpfs here (needs root)")
    try:
        yield d
    finally:
        subprocess.run(["umount", "-l", str(d)], check=False)


@pytest.fixture(scope="module")
def home(tmp_path_factory) -> Path:
    """A HOME warmed by one run (pint's cache, matplotlib's font cache), shared."""
    root = tmp_path_factory.mktemp("faults-home")
    box = Sandbox(root, root / "home")
    (root / "home").mkdir()
    code, err = box.run(box.parent / "warm", *BEAM)
    assert code == 0, err
    return root / "home"


@pytest.fixture
def box(tmp_path, home) -> Sandbox:
    return Sandbox(tmp_path, home)


# --------------------------------------------------------------------------- ownership


def test_out_naming_a_file_is_refused_before_any_work(box):
    target = box.parent / "notes.txt"
    target.write_text("mine\n")
    before = box.state()
    t0 = time.perf_counter()
    code, err = box.run(target, *BEAM)
    assert code == 73
    line = one_line(err)
    assert line.startswith("error: --out") and "existing file" in line
    assert "assemble" not in err and time.perf_counter() - t0 < 30  # refused before meshing
    assert target.read_text() == "mine\n" and box.state() == before


def test_foreign_directory_and_dot_are_refused(box):
    sub = box.parent / "sub"
    sub.mkdir()
    (sub / "measured.csv").write_text("x\n")
    before, digests = box.state(), digest(box.parent)
    code, err = box.run("sub", *BEAM)
    assert code == 73 and "did not write" in one_line(err) and "measured.csv" in err
    code, err = box.run(".", *BEAM)  # the reproduction: the case file lives in .
    assert code == 73 and "current directory" in one_line(err)
    assert box.state() == before and digest(box.parent) == digests


def test_a_users_file_in_a_results_directory_keeps_it_from_being_replaced(box):
    out = box.parent / "res"
    assert box.run(out, *TINY)[0] == 0
    (out / "my-notes.md").write_text("keep me\n")
    before = digest(out)
    code, err = box.run(out, *TINY)
    assert code == 73 and "my-notes.md" in one_line(err)
    assert digest(out) == before


def test_rerun_replaces_only_its_own_files_and_empty_dirs_are_used(box):
    empty = box.parent / "empty"
    empty.mkdir()
    assert box.run(empty, *TINY)[0] == 0
    assert_complete(empty)
    assert box.run(empty, *TINY, "--set", "modal.modes=3")[0] == 0
    assert len(assert_complete(empty)["modal"]["frequencies_hz"]) == 3
    assert {p.name for p in box.parent.iterdir()} == {"l35.yaml", "empty"}


def test_read_only_destination_is_refused_before_solving(box):
    ro = box.parent / "ro"
    with tmpfs(ro, "size=1m,ro"):
        code, err = box.run(ro / "res", *BEAM)
        assert code == 73 and "read-only" in one_line(err) and "assemble" not in err
        assert not list(ro.iterdir())


def test_full_file_system_is_exit_74_and_keeps_the_previous_results(box):
    disk = box.parent / "disk"
    with tmpfs(disk, "size=200k"):
        out = disk / "res"
        assert box.run(out, *TINY)[0] == 0
        before = digest(out)
        code, err = box.run(out, *BEAM)  # figures, VTU files: far more than 200 kB
        assert code == 74, err
        assert "No space left" in one_line(err) and "unchanged" in one_line(err)
        assert digest(out) == before
        assert {p.name for p in disk.iterdir()} == {"res"}
    box.assert_no_processes()


# --------------------------------------------------------------------------- signals


def _wait_for(predicate, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    t0 = time.time()
    while not predicate() and proc.poll() is None and time.time() - t0 < timeout:
        time.sleep(0.01)


def _interrupt(box: Sandbox, out: Path, sig: int, moment, group: bool, extra=BEAM) -> tuple:
    """Start a run, send ``sig`` at ``moment`` (seconds, or a predicate name), wait."""
    p = box.start(out, *extra, start_new_session=group)
    if moment == "staging":
        _wait_for(
            lambda: any(n.name.startswith(".jerkfem-staging") for n in box.parent.iterdir()), p
        )
    elif moment == "worker":
        _wait_for(lambda: len(box.processes()) >= 2, p)
    elif moment == "writing":
        _wait_for(lambda: any(box.parent.glob(".jerkfem-staging-*/modes.csv")), p)
    else:
        time.sleep(moment)
    if group:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(p.pid, sig)
    else:
        p.send_signal(sig)
    _, err = p.communicate(timeout=120)
    if p.returncode == -sig and sig != signal.SIGKILL and not err.strip():
        return None, err  # SIGTERM's default action, before the handlers are installed
    if sig != signal.SIGKILL and "Traceback" in err and before_handlers(err):
        return None, err  # the interpreter's own start-up (site, runpy, ``import signal``),
        # before jerkfem can install a handler: Python reports it; nothing was written
    return p.returncode, err


_INSTALL_LINE = next(
    i
    for i, line in enumerate((ROOT / "fem" / "cli.py").read_text().splitlines(), 1)
    if line.startswith("if _is_the_program():")
)


def before_handlers(err: str) -> bool:
    """True for a traceback from before ``fem/cli.py`` installs its signal handlers."""
    frames = re.findall(r'File "[^"]*/fem/([^"]+)", line (\d+)', err)
    return all(f == "__init__.py" or (f == "cli.py" and int(n) < _INSTALL_LINE)
               for f, n in frames)  # fmt: skip


def _check_after(box: Sandbox, out: Path, before_digest: dict, before_state: dict) -> bool:
    """Previous results byte-identical or new ones complete; no strays. True if new."""
    box.assert_no_processes()
    after = digest(out)
    parent = box.state()["parent"]
    if after != before_digest:
        # the signal came after the exchange: the new results, complete (their file set
        # is the interrupted run's, not the earlier one's); nothing else may have changed
        assert_complete(out)
        inside = out.name + os.sep
        parent = {p for p in parent if not p.startswith(inside)}
        before_state = {**before_state, "parent": {
            p for p in before_state["parent"] if not p.startswith(inside)}}  # fmt: skip
    assert parent == before_state["parent"]
    assert box.state()["tmp"] == before_state["tmp"]
    assert box.state()["home"] == before_state["home"]
    return after != before_digest


EXIT = {signal.SIGINT: 130, signal.SIGTERM: 143}


@pytest.mark.parametrize("group", [False, True], ids=["parent", "group"])
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_sigint_and_sigterm_keep_previous_results_and_leave_nothing(box, sig, group):
    out = box.parent / "res"
    assert box.run(out, *TINY)[0] == 0
    before, state = digest(out), box.state()
    for moment in (0.05, 0.4, "staging", "worker", 2.5, "writing"):
        code, err = _interrupt(box, out, sig, moment, group)
        if code is None:
            assert digest(out) == before
            continue
        if code == 0:  # it finished first: the new results, complete
            before, state = digest(out), box.state()
            continue
        assert code == EXIT[sig], (moment, err)
        line = one_line(err)
        assert line in (
            "interrupted: no results were changed.",
            "terminated (SIGTERM): no results were changed.",
        ), (moment, err)
        assert not _check_after(box, out, before, state), moment


def test_ctrl_c_during_start_up_is_one_line(box):
    out = box.parent / "res"
    for delay in (0.01, 0.05, 0.1, 0.2, 0.3):
        code, err = _interrupt(box, out, signal.SIGINT, delay, False)
        if code in (0, None):
            continue
        assert code == 130, (delay, err)
        assert err.strip().splitlines()[-1] == "interrupted: no results were changed.", err
        assert "Traceback" not in err
    assert not (out.exists() and not (out / ".jerkfem-results.json").exists())


def test_sigkill_of_the_parent_takes_the_worker_and_its_staging(box):
    """Once the worker runs, it notices the parent's death, removes the staging
    directory and ends; killed during the worker's launch, the staging directory stays
    (recognisably jerkfem's) until the next run into that parent removes it."""
    out = box.parent / "res"
    assert box.run(out, *TINY)[0] == 0
    before, state = digest(out), box.state()
    for moment in ("writing", 3.0):
        code, _ = _interrupt(box, out, signal.SIGKILL, moment, False)
        if code == 0:
            before, state = digest(out), box.state()
            continue
        assert code == -signal.SIGKILL
        assert not _check_after(box, out, before, state), moment
    code, _ = _interrupt(box, out, signal.SIGKILL, "worker", False)
    box.assert_no_processes()
    assert digest(out) == before or code == 0
    left = {p.name for p in box.parent.iterdir()} - {"l35.yaml", "res"}
    assert all(n.startswith(".jerkfem-staging-res-") for n in left), left
    assert box.run(out, *TINY)[0] == 0
    assert {p.name for p in box.parent.iterdir()} == {"l35.yaml", "res"}


def test_sigkill_of_the_group_leaves_only_jerkfems_staging_which_the_next_run_removes(box):
    out = box.parent / "res"
    assert box.run(out, *TINY)[0] == 0
    before = digest(out)
    for moment in ("staging", "worker", 2.0):
        code, _ = _interrupt(box, out, signal.SIGKILL, moment, True)
        box.assert_no_processes()
        if code == 0:
            before = digest(out)
            continue
        assert digest(out) == before
        left = {p.name for p in box.parent.iterdir()} - {"l35.yaml", "res"}
        assert all(n.startswith(".jerkfem-staging-res-") for n in left), left
    assert box.run(out, *TINY)[0] == 0
    assert_complete(out)
    assert {p.name for p in box.parent.iterdir()} == {"l35.yaml", "res"}
    assert not _tree(box.tmp)


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL])
def test_signals_during_a_hex20_run(box, sig):
    out = box.parent / "res"
    assert box.run(out, *TINY)[0] == 0
    before, state = digest(out), box.state()
    for moment in (3.0, 8.0, "writing"):
        code, err = _interrupt(box, out, sig, moment, False, extra=[])
        if code == 0:
            before, state = digest(out), box.state()
            continue
        assert code in (EXIT.get(sig), -signal.SIGKILL), err
        assert not _check_after(box, out, before, state), moment


# --------------------------------------------------------------------------- concurrency


@pytest.mark.parametrize("exists", [False, True], ids=["new-dir", "existing-results"])
def test_concurrent_runs_into_one_directory_end_in_one_complete_set(box, exists):
    out = box.parent / "res"
    if exists:
        assert box.run(out, *TINY)[0] == 0
    modes = ("3", "4", "5")
    procs = [box.start(out, *TINY, "--set", f"modal.modes={n}") for n in modes]
    for p in procs:
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
    summary = assert_complete(out)
    assert str(len(summary["modal"]["frequencies_hz"])) in modes
    assert {p.name for p in box.parent.iterdir()} == {"l35.yaml", "res"}
    assert not _tree(box.tmp)
    box.assert_no_processes()


# --------------------------------------------------------------------------- environment


def test_read_only_home_and_tmpdir_leave_nothing_behind(box, tmp_path):
    ro_home, ro_tmp = tmp_path / "ro-home", tmp_path / "ro-tmp"
    with tmpfs(ro_home, "size=1m,ro"), tmpfs(ro_tmp, "size=1m,ro"):
        out = box.parent / "res"
        code, err = box.run(out, *BEAM, env=box.env(HOME=str(ro_home), TMPDIR=str(ro_tmp)))
        assert code == 0, err
        assert "Traceback" not in err
        assert_complete(out)
    # a read-only HOME with a writable TMPDIR: matplotlib makes no temporary directory
    writable_tmp = tmp_path / "tmp2"
    writable_tmp.mkdir()
    with tmpfs(ro_home, "size=1m,ro"):
        code, err = box.run(out, *BEAM, env=box.env(HOME=str(ro_home), TMPDIR=str(writable_tmp)))
        assert code == 0, err
    assert not list(writable_tmp.iterdir())
    assert {p.name for p in box.parent.iterdir()} == {"l35.yaml", "res"}
    box.assert_no_processes()
