"""Reading ground-motion records: ObsPy's real accelerograms with their calibration,
CSV and PEER .AT2, baseline correction, scaling, band-limited resampling, bad records."""

import numpy as np
import pytest

from fem.constants import STANDARD_GRAVITY
from fem.transient.examples import example_record
from fem.transient.records import (
    RecordError,
    baseline_corrected,
    prepared_record,
    read_record,
    resampled,
    scaled_to_pga,
)


def test_knet_record_is_in_m_s2_with_the_file_calibration():
    record = read_record(example_record("knet_akita"))
    assert record.time_step == pytest.approx(0.01)
    assert record.accel.size == 5900
    corrected = baseline_corrected(record)
    # the file header's maximum acceleration is 4.383 gal
    assert corrected.pga == pytest.approx(0.04383, rel=2e-3)
    assert "AKT013" in record.source
    assert any("baseline" in note for note in corrected.processing)


def test_evt_record_uses_the_header_sensitivity():
    path = example_record("evt_mema")
    with pytest.raises(RecordError, match="holds 3 traces .*transient.component"):
        read_record(path)
    record = read_record(path, "1")
    import obspy

    trace = obspy.read(str(path)).select(channel="1")[0]
    volts = trace.data * trace.stats.calib
    expected = volts / trace.stats.kinemetrics_evt.chan_sensitivity * STANDARD_GRAVITY
    np.testing.assert_allclose(record.accel, expected)
    assert record.time_step == pytest.approx(0.004)
    assert "V/g" in record.source
    with pytest.raises(RecordError, match="no trace 'EW'; its traces are 0, 1, 2"):
        read_record(path, "EW")


def test_csv_units_and_at2(tmp_path):
    t = np.arange(0, 1, 0.01)
    a_g = 0.1 * np.sin(2 * np.pi * 2 * t)
    for column, factor in (("accel_g", 1.0), ("accel_gal", STANDARD_GRAVITY * 100)):
        path = tmp_path / f"{column}.csv"
        rows = "\n".join(f"{ti:.4f},{ai * factor:.10g}" for ti, ai in zip(t, a_g, strict=True))
        path.write_text(f"# a comment\ntime_s,{column}\n{rows}\n")
        record = read_record(path)
        np.testing.assert_allclose(record.accel, a_g * STANDARD_GRAVITY, rtol=1e-8, atol=1e-12)
        assert record.time_step == pytest.approx(0.01)
    at2 = tmp_path / "r.AT2"
    values = "\n".join(" ".join(f"{x:.7E}" for x in a_g[i : i + 5]) for i in range(0, 100, 5))
    at2.write_text(f"PEER NGA\nsomething\nACCELERATION TIME SERIES IN UNITS OF G\n"
                   f"NPTS=  100, DT=   .0100 SEC\n{values}\n")  # fmt: skip
    record = read_record(at2)
    np.testing.assert_allclose(record.accel, a_g * STANDARD_GRAVITY, rtol=1e-6)


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        ("time_s,accel_g\n", "has 0 sample"),
        ("time_s,accel_furlong\n0,1\n0.01,2\n", "acceleration column named"),
        ("time,accel_g\n0,1\n0.01,2\n", "no time_s column"),
        ("time_s,accel_g\n0,1\n0.01,2\n0.03,1\n", "not uniform"),
        ("time_s,accel_g\n0,1\n0,2\n", "positive"),
        ("time_s,accel_g\n0,1\n0.01,nan\n0.02,1\n", "sample 1 is not a finite number"),
        ("time_s,accel_g\n0,1\n0.01,abc\n", "line 3 is not a row of numbers"),
    ],
)
def test_bad_csv_records_say_what_is_wrong(tmp_path, text, problem):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(RecordError, match=problem) as err:
        read_record(path)
    assert str(err.value).startswith(f"record {path}:")
    assert err.value.exit_code == 2


def test_unreadable_and_missing_files(tmp_path):
    junk = tmp_path / "junk.dat"
    junk.write_bytes(b"\x00\x01 not a seismogram")
    with pytest.raises(RecordError, match="is not a format jerkfem reads"):
        read_record(junk)
    with pytest.raises(RecordError, match="no such file"):
        read_record(tmp_path / "missing.csv")


def test_scaling_and_band_limited_resampling():
    record = baseline_corrected(read_record(example_record("knet_akita")))
    scaled = scaled_to_pga(record, 0.5 * STANDARD_GRAVITY)
    assert scaled.pga == pytest.approx(0.5 * STANDARD_GRAVITY)
    fine = resampled(scaled, 8)
    assert fine.time_step == pytest.approx(0.00125)
    assert fine.accel.size == (scaled.accel.size - 1) * 8 + 1
    np.testing.assert_allclose(fine.accel[::8][100:-100], scaled.accel[100:-100], atol=1e-2 * 4.9)
    # nothing above the record's own Nyquist (50 Hz): the spectrum there is negligible
    spectrum = np.abs(np.fft.rfft(fine.accel))
    f = np.fft.rfftfreq(fine.accel.size, fine.time_step)
    assert spectrum[f > 55].max() < 1e-3 * spectrum.max()
    auto = prepared_record(read_record(example_record("knet_akita")), 0.0004)
    assert auto.time_step == pytest.approx(0.01 / 25)
