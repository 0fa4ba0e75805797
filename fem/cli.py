"""The ``jerkfem`` command line: sub-commands live in ``fem.commands``.

Every user error ends as one sentence on stderr and its exit status (2 bad input, 3
numerical failure, 73 cannot create the output, 74 I/O error while writing), never a
traceback; ``--debug`` shows tracebacks for bug reports. Ctrl-C (130) and SIGTERM (143)
end a command with one line and the previous results unchanged, from the first moment:
while the program is still importing, a signal ends it at once (nothing is written yet).
"""

import os
import signal
import sys
import threading

EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143
EXIT_INTERNAL = 70
INTERRUPTED = "interrupted: no results were changed."
TERMINATED = "terminated (SIGTERM): no results were changed."


def _exit_during_startup(signum, frame):  # pragma: no cover - timing dependent
    """Before ``main`` runs (imports): nothing to clean up; one line and the status."""
    interrupted = signum == signal.SIGINT
    os.write(2, f"{INTERRUPTED if interrupted else TERMINATED}\n".encode())
    os._exit(EXIT_INTERRUPTED if interrupted else EXIT_TERMINATED)


def _is_the_program() -> bool:
    """True in the ``jerkfem`` process itself (not an importer such as pytest, nor a
    worker that ``multiprocessing``'s spawn start method made, which imports the
    program's main module too)."""
    if any("multiprocessing" in arg for arg in getattr(sys, "orig_argv", ())):
        return False
    return __name__ == "__main__" or os.path.basename(sys.argv[0] if sys.argv else "") == "jerkfem"


#: numpy's transparent-huge-page advice for its large arrays, off unless the user's
#: environment says otherwise (read by numpy at import; the spawned workers inherit it).
#: jerkfem's large arrays are written once and streamed; on a VM with free page
#: reporting (Firecracker, the CI machine) a fresh 2 MB page costs the host fault of
#: all of it: 1 GiB of new numpy memory took 4.7-11.7 s with the advice against
#: 0.38-0.55 s without, and the 0.5 mm L-35 run 18.2 s against 15.4 s (benchmarks/
#: README.md, "Fresh memory"). On bare metal the advice saves ~0.2 s per GB at most.
HUGEPAGE_ADVICE = ("NUMPY_MADVISE_HUGEPAGE", "0")

if _is_the_program():
    signal.signal(signal.SIGINT, _exit_during_startup)
    signal.signal(signal.SIGTERM, _exit_during_startup)
    os.environ.setdefault(*HUGEPAGE_ADVICE)

import argparse  # noqa: E402  (after the start-up signal handlers)
import importlib  # noqa: E402

from fem import __version__  # noqa: E402
from fem.commands.common import echo  # noqa: E402
from fem.errors import Interrupted, JerkfemError, Terminated  # noqa: E402


def build_parser() -> argparse.ArgumentParser:
    from fem.commands import COMMANDS

    parser = argparse.ArgumentParser(
        prog="jerkfem",
        description="Finite-element modal and harmonic analysis of cantilever jerk sensors.",
    )
    parser.add_argument("--version", action="version", version=f"jerkfem {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"fem.commands.{name}").register(sub)
    for command in sub.choices.values():  # `jerkfem run CASE --debug` as well
        command.add_argument(
            "--debug", action="store_true", default=argparse.SUPPRESS,
            help="show tracebacks on errors",
        )  # fmt: skip
    return parser


#: the signals received while a command ran (an extension module being imported may turn
#: the KeyboardInterrupt into an ImportError: the signal still decides the outcome)
_received: list[int] = []


def _raise_terminated(signum, frame):
    """SIGTERM: unwind like Ctrl-C (staging directories and the renderer are cleaned up
    on the way out); a second signal during the clean-up is ignored."""
    _received.append(signum)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    raise Terminated()


def _raise_interrupt(signum, frame):
    _received.append(signum)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    raise Interrupted()


_HANDLERS = {signal.SIGINT: _raise_interrupt, signal.SIGTERM: _raise_terminated}


def _raise_lost_signal(unraisable) -> None:
    """``sys.unraisablehook`` while a command runs: a handler's Interrupted or Terminated
    that Python could not propagate (raised in a gc callback or a ``__del__``, whose
    exceptions are "ignored": Dask's GC diagnosis, measured in a study that then ran to
    its end ignoring SIGTERM) is sent again 10 ms later by a timer thread, so that it
    arrives after this hook, where the main thread can raise it (one that lands in such
    a place again comes back here); any other is the previous hook's."""
    if isinstance(unraisable.exc_value, (Interrupted, Terminated)) and _received:
        signum = _received.pop()
        signal.signal(signum, _HANDLERS[signum])
        resend = threading.Timer(0.01, os.kill, (os.getpid(), signum))
        resend.daemon = True
        resend.start()
        return
    _previous_unraisablehook(unraisable)


_previous_unraisablehook = sys.unraisablehook


def _install_handlers() -> dict | None:
    global _previous_unraisablehook
    try:
        previous = {signum: signal.signal(signum, h) for signum, h in _HANDLERS.items()}
    except ValueError:  # not the main thread: leave the signals alone
        return None
    _previous_unraisablehook, sys.unraisablehook = sys.unraisablehook, _raise_lost_signal
    return previous


def _restore_handlers(previous: dict | None) -> None:
    if previous is None:
        return
    for signum, handler in previous.items():
        signal.signal(signum, handler if handler is not None else signal.SIG_DFL)
    sys.unraisablehook = _previous_unraisablehook


def main(argv: list[str] | None = None) -> int:
    """Run the command line ``argv`` (default: ``sys.argv[1:]``); returns the exit status.

    Called without ``argv`` (the ``jerkfem`` program), a command that asks for it with
    ``fast_exit=True`` (``run``, ``study``) and succeeds ends the process right here (see
    :func:`_exit_now`; not under a profiler or tracer, see :func:`_observed`). A command
    that fails or is interrupted ends through the interpreter's teardown, whose
    finalizers release what multiprocessing holds (a renderer pool still starting), so
    that the one line stays the last.
    """
    _received.clear()
    previous = _install_handlers()
    try:
        try:
            args = build_parser().parse_args(argv)
        except KeyboardInterrupt as exc:
            code = _interrupted(exc)
        except Exception:
            if not _received:
                raise
            code = _interrupted(None)
        else:
            code = _dispatch(args)
            if argv is None and code == 0 and getattr(args, "fast_exit", False):
                _exit_now(code)  # a failed or interrupted command tears down as usual
    except KeyboardInterrupt as exc:  # between the steps above
        code = _interrupted(exc)
    finally:
        _restore_handlers(previous)
    return code


def _observed() -> bool:
    """True under a profiler or tracer (cProfile, coverage, a debugger), whose results
    are written at the interpreter's exit."""
    return bool(sys.getprofile() or sys.gettrace())


def _exit_now(code: int) -> None:
    """End the program with ``code`` without the interpreter's teardown (measured by
    ``benchmarks/latency.py --optimisations``: 0.7 s once matplotlib is loaded), unless a
    profiler or tracer waits for it. Every file is closed and the renderer worker has
    ended by now; only the standard streams need flushing."""
    if _observed():
        return
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe: nothing more can reach it anyway
            pass
    os._exit(code)


def _interrupted(exc: KeyboardInterrupt | None) -> int:
    """One line and the status of the signal that ended the command."""
    terminated = isinstance(exc, Terminated) or (exc is None and signal.SIGTERM in _received)
    echo(TERMINATED if terminated else INTERRUPTED)
    return EXIT_TERMINATED if terminated else EXIT_INTERRUPTED


def _dispatch(args: argparse.Namespace) -> int:
    try:
        return int(args.func(args))
    except JerkfemError as exc:
        if args.debug:
            raise
        echo(f"error: {exc}")
        return exc.exit_code
    except KeyboardInterrupt as exc:
        return _interrupted(exc)
    except MemoryError:
        if args.debug:
            raise
        echo(
            "error: out of memory; use a coarser mesh (mesh.size), fewer thickness_layers, or "
            "hex8i instead of hex20."
        )
        return 3
    except Exception as exc:  # a bug: one line, the traceback only with --debug
        if _received:  # an interrupted import, say: the signal, not a bug
            return _interrupted(None)
        if args.debug:
            raise
        echo(
            f"internal error: {type(exc).__name__}: {exc} (this is a jerkfem bug; rerun with "
            "--debug for the traceback and report it)."
        )
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
