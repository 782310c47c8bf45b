"""A robot's calibration file: its odometric geometry and error rates as measured (§4.6-4.7,
docs/design.md §3.1), which the vehicle's translator and filter then use instead of the
nominal ones.

The file is YAML, version 1:

    version: 1
    metres_per_count:     # m of ground travel per encoder count, each wheel
      left: 6.2645e-05
      right: 6.2891e-05
    wheel_base: 0.60912   # m: the effective one, rotation = (right - left travel) / wheel_base
    noise:                # the filter's error rates, covering what calibration leaves
      k_s: 7.3e-06        # m^2 per m travelled
      k_pivot: 2.2e-06    # m^2 per rad turned
      k_drift: 8.1e-05    # rad^2 per m travelled
      k_rot: 2.4e-05      # rad^2 per rad turned
    measured:             # how it was found (optional; the vehicle does not read it)
      robot: sim --seed 0
      distance: 600.0     # m driven straight
      rotation: 125.66    # rad turned on the spot
      horizon: 30.0       # m between two position fixes that `noise` covers
      horizon_rotation: 6.2832  # rad, likewise

`load_calibration` is the one way to read it; it refuses a wrong file with every diagnostic
at once (file:line:column, field), by the checks that read place networks (ronde.yamlcheck).
"""

from __future__ import annotations

from pathlib import Path

import msgspec
from ruamel.yaml.comments import CommentedMap

from ronde.diagnostics import InvalidInput, read_input
from ronde.robot import OdometryNoise
from ronde.yamlcheck import MAX_BYTES, FieldPath, Source, document

VERSION = 1


class WheelPair(msgspec.Struct, frozen=True, kw_only=True):
    """One value for each power wheel."""

    left: float
    right: float


class CalibrationRun(msgspec.Struct, frozen=True, kw_only=True):
    """How a calibration was measured."""

    robot: str  # which robot, e.g. "sim --seed 0"
    distance: float  # m driven straight
    rotation: float  # rad turned on the spot
    horizon: float  # m between two position fixes that the noise rates cover
    horizon_rotation: float  # rad between two fixes, likewise


class Calibration(msgspec.Struct, frozen=True, kw_only=True):
    """What the vehicle needs of a calibrated robot."""

    version: int
    metres_per_count: WheelPair  # m per encoder count
    wheel_base: float  # m
    noise: OdometryNoise
    measured: CalibrationRun | None = None

    @property
    def imbalance(self) -> float:
        """e = (K_right - K_left) / K, K the two wheels' mean."""
        k = self.metres_per_count
        return 2 * (k.right - k.left) / (k.right + k.left)


RATES = ("k_s", "k_pivot", "k_drift", "k_rot")
NOT_NEGATIVE: tuple[FieldPath, ...] = (
    *(("noise", rate) for rate in RATES),
    ("measured", "distance"),
    ("measured", "rotation"),
    ("measured", "horizon"),
    ("measured", "horizon_rotation"),
)


def load_calibration(path: Path) -> Calibration:
    """Read and validate the calibration file at `path`."""
    return parse_calibration(read_input(path, MAX_BYTES), str(path))


def parse_calibration(text: str, file: str) -> Calibration:
    """Validate the calibration written in `text`; `file` names it in diagnostics."""
    expected = "a calibration (a mapping with version, metres_per_count, wheel_base, noise)"
    root = document(text, file, CommentedMap, expected)
    source = Source(
        file, positive={(WheelPair, "left"), (WheelPair, "right"), (Calibration, "wheel_base")}
    )
    data = source.plain(root, ())
    assert isinstance(data, dict)
    fields = {key: value for key, value in data.items() if key != "measured"}
    fits = source.check(fields, Calibration, ())
    if "measured" in data:  # optional: checked field by field when given
        fits = source.check(data["measured"], CalibrationRun, ("measured",)) and fits
    if fits:
        _sound(source, data)
    if source.diagnostics:
        raise InvalidInput(source.diagnostics)
    return msgspec.convert(data, Calibration, strict=True)


def _sound(source: Source, data: dict) -> None:
    """The rules beyond types: this version, every rate given (the filter's defaults are an
    uncalibrated robot's), rates and extents of 0 or more."""
    for rate in RATES:
        if rate not in data["noise"]:
            source.report(("noise", rate), f"missing required field {rate!r} of the noise rates")
    if data["version"] != VERSION:
        message = f"version {data['version']!r} is not one this ronde reads (it reads {VERSION})"
        source.report(("version",), message)
    for path in NOT_NEGATIVE:
        value = _at(data, path)
        if value is not None and not value >= 0:
            source.report(path, f"must be 0 or more, got {value!r}")


def _at(data: dict, path: FieldPath) -> float | None:
    """The value at `path` in the plain data, None where a key is missing."""
    for key in path:
        if not isinstance(data, dict) or key not in data:
            return None
        data = data[key]
    return data


def dump_calibration(calibration: Calibration) -> str:
    """The calibration as the YAML file `load_calibration` reads, commented with units."""
    k, noise = calibration.metres_per_count, calibration.noise
    lines = [
        "# ronde calibration: a differential-drive robot's odometry as measured (docs/files.md §6)",
        f"version: {calibration.version}",
        "metres_per_count:  # m of ground travel per encoder count, each wheel",
        f"  left: {k.left!r}",
        f"  right: {k.right!r}",
        f"wheel_base: {calibration.wheel_base!r}  # m, effective",
        "noise:  # the odometric filter's error rates, covering what calibration leaves",
        f"  k_s: {noise.k_s!r}  # m^2 per m travelled",
        f"  k_pivot: {noise.k_pivot!r}  # m^2 per rad turned",
        f"  k_drift: {noise.k_drift!r}  # rad^2 per m travelled",
        f"  k_rot: {noise.k_rot!r}  # rad^2 per rad turned",
    ]
    measured = calibration.measured
    if measured is not None:
        lines += [
            "measured:  # how it was found (the vehicle does not read this)",
            f"  robot: {msgspec.json.encode(measured.robot).decode()}",
            f"  distance: {measured.distance!r}  # m driven straight",
            f"  rotation: {measured.rotation!r}  # rad turned on the spot",
            f"  horizon: {measured.horizon!r}  # m between two position fixes that noise covers",
            f"  horizon_rotation: {measured.horizon_rotation!r}  # rad, likewise",
        ]
    return "\n".join(lines) + "\n"
