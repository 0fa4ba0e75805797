"""``jerkfem render DIR``: re-render a mode shape or a harmonic response from saved results.

Reads ``DIR/modes.vtu`` (``--mode N``, the default is mode 1) or ``DIR/harmonic.vtu``
(``--probe FREQ`` or ``--probe mode_N``: the saved probe nearest FREQ, or the N-th
natural frequency) and writes a PNG, off-screen, in a
worker process (see :mod:`fem.io.render_pool`), so it works on machines without a display.
It never replaces a file it did not write: into DIR only when DIR is a results directory
(its manifest lists the new PNG), with ``--out`` only a new file or one jerkfem wrote.
"""

from __future__ import annotations

import re
from pathlib import Path

from fem.commands.common import echo


def register(sub) -> None:
    p = sub.add_parser(
        "render",
        help="render a mode shape or a probe response of a results directory to PNG",
        description="Render a mode shape (from modes.vtu) or the harmonic response at a probe "
        "frequency (from harmonic.vtu) of a results directory: deformed shape coloured by "
        "displacement, undeformed outline. Off-screen; needs no display.",
    )
    p.add_argument("results", type=Path, metavar="DIR", help="results directory of a run")
    which = p.add_mutually_exclusive_group()
    which.add_argument("--mode", type=int, default=None, metavar="N", help="mode number (1)")
    which.add_argument(
        "--probe", default=None, metavar="FREQ",
        help="probe frequency, such as 40 or '139.1 Hz', or mode_N as in case files "
        "(the nearest saved probe)",
    )  # fmt: skip
    p.add_argument(
        "--scale", type=float, default=None, metavar="S",
        help="deformation scale factor (default: largest displacement 12%% of the model size)",
    )  # fmt: skip
    p.add_argument(
        "--camera", choices=("iso", "xy", "xz", "yz"), default="iso",
        help="view: iso (default), or along an axis: xy (top), xz (side), yz (end)",
    )  # fmt: skip
    p.add_argument(
        "--out", type=Path, default=None, metavar="PNG",
        help="output file (default: DIR/mode_N.png or DIR/probe_<FREQ>Hz.png)",
    )  # fmt: skip
    p.set_defaults(func=run)


def _point_data_names(vtu: Path) -> list[str]:
    return list(_read_vtu(vtu).point_data)


def _read_vtu(vtu: Path):
    import meshio

    from fem.errors import JerkfemError

    try:
        return meshio.read(vtu)
    except Exception as exc:  # a damaged or foreign file
        raise JerkfemError(
            f"cannot read {str(vtu)!r} ({type(exc).__name__}); run the case again to rewrite it."
        ) from None


def _probe_frequency(text: str, directory: Path) -> float:
    """The frequency ``--probe`` asks for: a number (Hz), a quantity ('139.1 Hz') or
    ``mode_N`` (the N-th natural frequency of the run, from its modes.csv)."""
    from fem.errors import CaseError
    from fem.render import mode_frequencies
    from fem.units import parse_quantity

    value = text.strip()
    mode = re.fullmatch(r"mode_(\d+)", value)
    if mode:
        frequencies = mode_frequencies(directory / "modes.vtu")
        n = int(mode.group(1))
        if n not in frequencies:
            raise CaseError(
                "--probe",
                f"{text!r}: the run's modes.csv holds no mode {n}"
                + (f" (modes 1 to {max(frequencies)})" if frequencies else "")
                + "; give a mode it holds or a frequency such as '139.1 Hz'.",
            )
        return frequencies[n]
    if re.fullmatch(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?", value):
        value += " Hz"
    f = parse_quantity(value, "frequency", "--probe")
    if f < 0:
        raise CaseError("--probe", f"must be zero or more, got {text!r}.")
    return f


def nearest_probe(saved_hz, frequency_hz: float) -> float:
    """The saved probe frequency nearest ``frequency_hz``."""
    return min(saved_hz, key=lambda x: (abs(x - frequency_hz), x))


def run(args) -> int:
    from fem.errors import CaseError, JerkfemError
    from fem.io.render_pool import render_once
    from fem.io.renders import marker_from_field_data
    from fem.io.staging import add_to_manifest, staged_file, writing
    from fem.render import probe_fields

    d = args.results
    if not d.is_dir():
        raise CaseError(
            "DIR", f"{str(d)!r} is not a directory; give the results directory of a run."
        )
    if args.scale is not None and not args.scale > 0:
        raise CaseError("--scale", f"must be a positive number, got {args.scale:g}.")
    if args.probe is None:
        mode = 1 if args.mode is None else args.mode
        vtu = d / "modes.vtu"
        if not vtu.is_file():
            raise CaseError(
                "DIR",
                f"there is no modes.vtu in {str(d)!r}; run the case with output.vtu: true "
                "(the default).",
            )
        saved = _read_vtu(vtu)
        have = sorted(
            int(n.split("_")[1]) for n in saved.point_data if re.fullmatch(r"mode_\d+", n)
        )
        if mode not in have:
            raise CaseError(
                "--mode",
                f"{str(vtu)!r} holds modes {have[0]} to {have[-1]}, not {mode}; pick one of "
                "those (modal.modes sets how many a run computes)."
                if have
                else f"{str(vtu)!r} holds no mode shapes; run the case again.",
            )
        png = args.out or d / f"mode_{mode}.png"
        job = {"kind": "mode", "vtu": vtu, "mode": mode, "png": png,
               "marker": marker_from_field_data(saved.field_data)}  # fmt: skip
    else:
        f = _probe_frequency(args.probe, d)
        vtu = d / "harmonic.vtu"
        if not vtu.is_file():
            raise CaseError(
                "--probe",
                f"there is no harmonic.vtu in {str(d)!r}; probes need a harmonic section in "
                "the case (and output.vtu: true).",
            )
        fields = probe_fields(_point_data_names(vtu))
        if not fields:
            raise CaseError("--probe", f"{str(vtu)!r} holds no probe fields; run the case again.")
        nearest = nearest_probe(fields, f)
        if abs(nearest - f) > max(0.005 * nearest, 0.01):
            listed = ", ".join(f"{x:g}" for x in sorted(fields))
            echo(
                f"no probe at {f:g} Hz: the nearest saved probe is {nearest:g} Hz (saved: "
                f"{listed} Hz; harmonic.probes sets them)"
            )
        png = args.out or d / f"probe_{nearest:g}Hz.png"
        job = {"kind": "probe", "vtu": vtu, "frequency_hz": nearest, "png": png}
    job.update(scale=args.scale, camera=args.camera)
    png = Path(png)
    if not png.parent.is_dir():
        raise CaseError("--out", f"the folder {str(png.parent)!r} does not exist.")
    listed = check_png_destination(png, "--out" if args.out else "DIR")
    warnings: list[str] = []
    with writing(png, "--out" if args.out else "DIR"), staged_file(png) as tmp:
        results = render_once([dict(job, png=tmp)], warn=warnings.append, cleanup=tmp.parent)
        if not results or not results[0].get("ok"):
            raise JerkfemError(
                "cannot render: " + (warnings[0] if warnings else "the renderer failed.")
            )
    if listed:
        with writing(png.parent, "DIR"):
            add_to_manifest(png.parent, [png.name])
    echo(f"wrote {png} (deformation scale {results[0]['scale']:.4g})")
    print(png)
    return 0


def check_png_destination(png: Path, option: str) -> bool:
    """Refuse to overwrite a file jerkfem did not write, or to write where it cannot;
    True when ``png``'s folder is a results directory (its manifest gets the PNG)."""
    import os

    from fem.errors import OutputError
    from fem.io.staging import read_manifest

    manifest = read_manifest(png.parent)
    ours = manifest is not None and png.name in manifest["files"]
    if png.exists() and not (png.is_file() and ours):
        raise OutputError(
            f"{option}: {str(png)!r} exists and jerkfem did not write it; give another "
            "file name with --out (jerkfem never replaces a file it did not write)."
        )
    if manifest is None and option == "DIR":
        raise OutputError(
            f"DIR: {str(png.parent)!r} is not a results directory jerkfem wrote; give the "
            "PNG's name with --out."
        )
    if not os.access(png.parent, os.W_OK | os.X_OK):
        raise OutputError(
            f"{option}: cannot write into {str(png.parent)!r} (permission denied or a "
            "read-only file system); give a PNG name elsewhere with --out."
        )
    return manifest is not None
