"""Real accelerograms shipped in ObsPy's own test data, located through the installed
package (never copied into jerkfem):

- ``knet_akita``: the K-NET record of the 1996-08-10 M5.9 earthquake in Akita (station
  AKT013, EW component, 100 Hz, 59 s; PGA 4.38 gal), ``obspy/io/nied/tests/data/test.knet``;
- ``evt_mema``: a Kinemetrics New Etna functional-test recording (station MEMA, 3 traces
  at 250 Hz, 23 s, 2.5 V/g sensors), ``obspy/io/kinemetrics/tests/data/BI008_MEMA-04823.evt``;
- ``evt_mola``: a Kinemetrics K2 functional-test recording (station MOLA, 6 traces at
  250 Hz, 39 s, 2.4972 V/g sensors), ``obspy/io/kinemetrics/tests/data/BX456_MOLA-02351.evt``.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

EXAMPLES = {
    "knet_akita": ("obspy.io.nied.tests", "test.knet"),
    "evt_mema": ("obspy.io.kinemetrics.tests", "BI008_MEMA-04823.evt"),
    "evt_mola": ("obspy.io.kinemetrics.tests", "BX456_MOLA-02351.evt"),
}


def example_record(name: str) -> Path:
    """The path of one of ObsPy's shipped records (see the module docstring)."""
    package, filename = EXAMPLES[name]
    return Path(str(importlib.resources.files(package) / "data" / filename))


EXAMPLE_PREFIX = "obspy-example:"
"""``transient.record: obspy-example:knet_akita`` names a shipped record."""


def record_path(value: str, case_folder: Path) -> Path:
    """The file a ``transient.record`` value names: an example, or a path (relative to
    the case file's folder)."""
    if value.startswith(EXAMPLE_PREFIX):
        return example_record(value[len(EXAMPLE_PREFIX) :])
    path = Path(value).expanduser()
    return path if path.is_absolute() else case_folder / path
