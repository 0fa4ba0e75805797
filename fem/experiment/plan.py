"""The shaker test plan (the case file's ``shaker:`` section) as plain data.

The default is the paper's test (section 2.5.3): 24 frequencies, 5 Hz to 120 Hz in 5 Hz
steps, at 5 torque levels (20 % to 100 %), each recorded for 60 s at 250 Hz; the
calibration set is the recordings at 5, 10, ..., 40 Hz (40 input accelerations in
0.1-1.2 G). The paper gives the levels as torques and their accelerations only as the
range 0.1-1.2 G; the default levels are five equal steps over that range. The shaker's
limits are the paper's: 120 Hz and a 25.4 mm stroke (1.2 G at 5 Hz needs 23.9 mm peak to
peak). This module is imported by the case schema, so it holds plain data only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from fem.constants import STANDARD_GRAVITY

PAPER_FREQUENCIES_HZ = tuple(float(f) for f in range(5, 121, 5))
PAPER_LEVELS = tuple(g * STANDARD_GRAVITY for g in (0.1, 0.375, 0.65, 0.925, 1.2))
CALIBRATION_BAND_TOP_HZ = 40.0  # the paper's calibration set: the frequencies up to 40 Hz
PAPER_CALIBRATION_HZ = tuple(f for f in PAPER_FREQUENCIES_HZ if f <= CALIBRATION_BAND_TOP_HZ)


@dataclass(frozen=True)
class Imperfections:
    """Seeded departures of a real shaker from a pure sine (all off by default).

    - ``harmonics``: the base acceleration's k-th harmonic (k = 2, 3, ...) as a fraction
      of the fundamental (the structure responds to each at its own frequency);
    - ``spurious_hz`` / ``spurious_rad_s``: a low-frequency line the gyroscope sees directly
      (the stage's rocking, the "local frequencies of the shaker" of the paper's Fig. 15),
      rad/s amplitude;
    - ``level_scatter``: the relative standard deviation of the delivered acceleration
      about the nominal level (the torque-to-acceleration scatter of a real shaker).
    """

    harmonics: tuple[float, ...] = ()
    spurious_hz: float | None = None
    spurious_rad_s: float = 0.0
    level_scatter: float = 0.0


@dataclass(frozen=True)
class ShakerPlan:
    """Frequencies (Hz) x levels (m/s^2, amplitude of the base acceleration), each
    recorded for ``duration_s`` at ``sampling_hz`` after ``settling_s`` of shaking from
    rest; ``calibration_hz`` the frequencies of the calibration set (a subset)."""

    frequencies_hz: tuple[float, ...] = PAPER_FREQUENCIES_HZ
    levels: tuple[float, ...] = PAPER_LEVELS
    duration_s: float = 60.0
    sampling_hz: float = 250.0
    settling_s: float = 0.0
    calibration_hz: tuple[float, ...] = PAPER_CALIBRATION_HZ
    max_frequency_hz: float = 120.0
    stroke_m: float = 25.4e-3
    imperfections: Imperfections = field(default_factory=Imperfections)
    seed: int = 0

    @property
    def n_recordings(self) -> int:
        return len(self.frequencies_hz) * len(self.levels)

    @property
    def samples(self) -> int:
        """Samples of all recordings (per channel)."""
        return self.n_recordings * int(round(self.duration_s * self.sampling_hz))

    @property
    def csv_bytes(self) -> float:
        """The recordings' size on disk (about 45 bytes a row of three columns)."""
        return 45.0 * self.samples


MAX_CSV_BYTES = 2e9  # a plan writing more is refused unless forced (the paper's: 81 MB)
