"""Measurement chains of a gyroscope and an accelerometer, and the named parts (presets).

A chain is what a datasheet gives: the output scale (analog: volts per unit; digital: LSB
per unit, which also sets the quantisation step), the full-scale range (saturation), the
noise density, the digital low-pass filter's bandwidth and delay, and the output sampling
rate. Values are SI: rad/s for the gyroscope, m/s^2 for the accelerometer. A field that is
None is ideal (no filter, no noise, no saturation, sampled at the integration step).
This module is imported by the case schema, so it holds plain data only.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from fem.constants import RAD_TO_DEG, STANDARD_GRAVITY

DEG = 1.0 / RAD_TO_DEG  # rad per degree


@dataclass(frozen=True)
class InstrumentChain:
    """One sensor's measurement chain (SI; None = ideal)."""

    preset: str = "ideal"
    analog_scale: float | None = None  # V per SI unit (analog output)
    lsb_per_unit: float | None = None  # LSB per SI unit (digital output; quantises)
    full_scale: float | None = None  # saturation, +-, SI
    noise_density: float | None = None  # SI / sqrt(Hz)
    bandwidth_hz: float | None = None  # digital low-pass filter bandwidth
    delay_s: float | None = None  # the filter's group delay (datasheet)
    sampling_rate_hz: float | None = None  # output data rate

    def with_values(self, **values: float | None) -> InstrumentChain:
        """This chain with the given (not None) fields replaced."""
        return replace(self, **{k: v for k, v in values.items() if v is not None})

    def describe(self, unit: str, per_unit: float) -> str:
        """One line: the chain in datasheet units (``unit`` and its SI factor)."""
        parts = [self.preset]
        if self.lsb_per_unit is not None:
            parts.append(f"{self.lsb_per_unit * per_unit:g} LSB/({unit})")
        if self.analog_scale is not None:
            parts.append(f"{self.analog_scale * per_unit * 1e3:g} mV/({unit})")
        if self.full_scale is not None:
            parts.append(f"+-{self.full_scale / per_unit:g} {unit}")
        if self.noise_density is not None:
            parts.append(f"noise {self.noise_density / per_unit:g} ({unit})/sqrt(Hz)")
        if self.bandwidth_hz is not None:
            delay = "" if self.delay_s is None else f", {self.delay_s * 1e3:g} ms delay"
            parts.append(f"low-pass {self.bandwidth_hz:g} Hz{delay}")
        if self.sampling_rate_hz is not None:
            parts.append(f"{self.sampling_rate_hz:g} Hz sampling")
        return ", ".join(parts)


GYRO_PRESETS: dict[str, InstrumentChain] = {
    "ideal": InstrumentChain("ideal"),
    # the paper's analog gyroscope output: 5 mV/(deg/s), +-250 deg/s
    "paper-analog": InstrumentChain("paper-analog", analog_scale=5e-3 / DEG, full_scale=250 * DEG),
    # InvenSense MPU-9250 gyroscope at FS_SEL = 0 with DLPF_CFG = 2, 250 Hz output rate
    "mpu9250": InstrumentChain(
        "mpu9250",
        lsb_per_unit=131.0 / DEG,
        full_scale=250 * DEG,
        noise_density=0.01 * DEG,
        bandwidth_hz=92.0,
        delay_s=3.9e-3,
        sampling_rate_hz=250.0,
    ),  # fmt: skip
}
"""Named gyroscopes (``sensor.gyroscope.preset``)."""

ACCELEROMETER_PRESETS: dict[str, InstrumentChain] = {
    "ideal": InstrumentChain("ideal"),
    # InvenSense MPU-9250 accelerometer at +-2 g (16384 LSB/g), 92 Hz DLPF, 250 Hz
    "mpu9250": InstrumentChain(
        "mpu9250",
        lsb_per_unit=16384.0 / STANDARD_GRAVITY,
        full_scale=2 * STANDARD_GRAVITY,
        noise_density=300e-6 * STANDARD_GRAVITY,
        bandwidth_hz=92.0,
        delay_s=7.8e-3,
        sampling_rate_hz=250.0,
    ),  # fmt: skip
}
"""Named accelerometers (``sensor.accelerometer.preset``)."""
