"""A C3D file opened safely through ezc3d: the header checks, the crash-proof probe, parameter
access by ``GROUP:NAME`` and the point and analog samples on their clocks.

Split from `c3d` (the semantic reader) so that the defensive file access, which is about ezc3d
and the binary format, stands apart from what the gait lab's outputs mean.

Robustness. ezc3d is compiled code: some malformed files crash it (an ANALOG:OFFSET shorter
than ANALOG:USED, ezc3d 1.7.2) or make it loop (a file cut inside its parameter section).
So the header's two key fields are checked first, the file is opened once in a child
process (a crash or hang there becomes a ReferenceDataError naming the file, not the death
of the caller), and a data section shorter than the header's frame range is refused rather
than read short. MIPS (big-endian) files are refused (ezc3d does not read them).
"""

import pathlib
import subprocess
import sys

import numpy as np

from fes_gait.reference.errors import ReferenceDataError
from fes_gait.reference.points import Samples

BLOCK = 512
PARAMETER_KEY = 0x50
MIPS = 86  # processor code in the parameter section's 4th byte
PROBE_TIMEOUT_S = 120.0
_PROBE = "import sys, ezc3d\ntry:\n    ezc3d.c3d(sys.argv[1])\nexcept Exception:\n    pass\n"


def _check_header(path):
    """The header fields ezc3d trusts blindly: the C3D key, the processor, and a file long enough
    to hold the parameter section up to where the header says the data start."""
    try:
        raw = pathlib.Path(path).read_bytes()
    except OSError as error:
        raise ReferenceDataError(path, f"cannot read: {error.strerror or error}") from None
    if len(raw) < BLOCK:
        raise ReferenceDataError(
            path, f"truncated: the 512-byte header, the file has {len(raw)} bytes: not a C3D file"
        )
    if raw[1] != PARAMETER_KEY:
        raise ReferenceDataError(
            path,
            f"byte 2 is {raw[1]:#04x}, not the C3D key 0x50: not a C3D file",
            label="header word 1",
        )
    parameters = (raw[0] - 1) * BLOCK
    if raw[0] < 2 or len(raw) < parameters + 4:
        raise ReferenceDataError(
            path,
            f"truncated or not a C3D file: no parameter section at block {raw[0]}",
            label="header word 1",
        )
    processor = raw[parameters + 3]
    if processor == MIPS:
        raise ReferenceDataError(
            path,
            "a MIPS (big-endian) C3D file: ezc3d does not read these; export it "
            "again as Intel (PC) or DEC",
            label="parameter section byte 4",
        )
    data_start = (int.from_bytes(raw[16:18], "little") - 1) * BLOCK
    if data_start <= parameters:
        raise ReferenceDataError(
            path,
            f"data section at block {data_start // BLOCK + 1}, not after the "
            f"parameters at block {raw[0]}: not a C3D file",
            label="header word 9",
        )
    if len(raw) < data_start:
        raise ReferenceDataError(
            path,
            f"truncated: the parameter section needs bytes {parameters}..{data_start}, "
            f"the file has {len(raw)}",
        )
    return int.from_bytes(raw[6:8], "little"), int.from_bytes(
        raw[8:10], "little"
    )  # first, last frame


def _probe(path):
    """Open the file with ezc3d in a child process first: a crash or hang there is named here."""
    try:
        result = subprocess.run(
            [sys.executable, "-c", _PROBE, str(path)], capture_output=True, timeout=PROBE_TIMEOUT_S
        )
    except subprocess.TimeoutExpired:
        raise ReferenceDataError(
            path, f"ezc3d did not finish reading it in {PROBE_TIMEOUT_S:g} s: a malformed C3D file"
        ) from None
    if result.returncode != 0:
        raise ReferenceDataError(
            path,
            f"ezc3d crashed reading it (exit status {result.returncode}): a malformed "
            "C3D file (e.g. ANALOG:OFFSET or ANALOG:SCALE shorter than ANALOG:USED)",
        )


class C3DFile:
    """One C3D file read by ezc3d, with parameter access by ``GROUP:NAME`` (case-blind)."""

    def __init__(self, path):
        import ezc3d  # compiled; imported on first use so that the other readers do not need it

        self.path = path
        self.header_frames = _check_header(path)
        _probe(path)
        try:
            self.c3d = ezc3d.c3d(str(path))
        except (
            Exception
        ) as error:  # ezc3d raises RuntimeError, OSError, ValueError... for bad files
            message = str(error).replace(": iostream error", "")
            raise ReferenceDataError(path, f"not a readable C3D file (ezc3d: {message})") from None
        self.parameters = {
            group.upper(): {
                name.upper(): entry for name, entry in content.items() if name != "__METADATA__"
            }
            for group, content in self.c3d["parameters"].items()
        }

    def get(self, name):
        group, _, parameter = name.upper().partition(":")
        return self.parameters.get(group, {}).get(parameter)

    def error(self, name, reason):
        return ReferenceDataError(self.path, reason, label=f"parameter {name}")

    def _parts(self, name):
        parts = [self.get(name)] if self.get(name) is not None else []
        index = 2
        while parts and self.get(f"{name}{index}") is not None:
            parts.append(self.get(f"{name}{index}"))
            index += 1
        return parts

    def numbers(self, name):
        """All values of a numeric parameter, flat in the file's order (first index fastest),
        with its NAME2, NAME3... continuations; None when absent."""
        parts = self._parts(name)
        if not parts:
            return None
        values = []
        for part in parts:
            value = part["value"]
            if isinstance(value, list):
                raise self.error(name, "holds characters, not numbers")
            values.append(np.asarray(value, dtype=float).flatten(order="F"))
        return np.concatenate(values)

    def shape(self, name):
        return np.shape(self.get(name)["value"])

    def strings(self, name):
        """All strings of a character parameter, with its NAME2, NAME3... continuations."""
        values = []
        for part in self._parts(name):
            if not isinstance(part["value"], list):
                raise self.error(name, "holds numbers, not characters")
            values += [str(text).strip() for text in part["value"]]
        return values

    def scalar(self, name, default):
        values = self.numbers(name)
        return default if values is None or not values.size else float(values[0])


def parameter_unit(c3d, name, table, default):
    """A unit parameter, lower case without spaces and dots (``N.mm/kg`` -> ``nmm/kg``), and its
    factor in ``table``."""
    values = c3d.strings(name)
    unit = (
        (values[0] if values else default)
        .lower()
        .replace(" ", "")
        .replace(".", "")
        .replace("·", "")
    )
    if unit not in table:
        raise c3d.error(name, f"unknown unit {unit!r} (expected one of {sorted(table)})")
    return unit, table[unit]


def read_samples(c3d):
    header, data = c3d.c3d["header"], c3d.c3d["data"]
    rate = float(header["points"]["frame_rate"])
    if not (np.isfinite(rate) and rate > 0.0):
        raise c3d.error("POINT:RATE", f"frame rate {rate} is not positive")
    points = np.asarray(data["points"], dtype=float)[:3].transpose(2, 1, 0)
    analog = np.asarray(data["analogs"], dtype=float)[0].T
    if len(points) < _frame_count(c3d):
        raise ReferenceDataError(
            c3d.path,
            f"truncated: the data section holds {len(points)} of the header's "
            f"{_frame_count(c3d)} frames",
        )
    channels = analog.shape[1]
    analog_rate = float(header["analogs"]["frame_rate"]) if channels else rate
    per_frame = int(round(analog_rate / rate)) if channels else 0
    if channels and (per_frame < 1 or not np.isclose(per_frame * rate, analog_rate)):
        raise c3d.error(
            "ANALOG:RATE", f"{analog_rate} Hz is not a whole multiple of POINT:RATE {rate} Hz"
        )
    time0 = header["points"]["first_frame"] / rate  # ezc3d counts frames from 0: frame 1 is t = 0
    return Samples(
        point_labels=_point_labels(c3d, points.shape[1]),
        points=points,
        point_time=time0 + np.arange(len(points)) / rate,
        analog=analog,
        analog_time=time0 + np.arange(len(analog)) / analog_rate if channels else np.zeros(0),
    )


def _frame_count(c3d):
    """Frames the file says it holds: TRIAL:ACTUAL_START/END_FIELD (two 16-bit words each, for more
    than 65535 frames), else header words 4-5 (ezc3d shrinks its own copies to what it read)."""
    first, last = c3d.numbers("TRIAL:ACTUAL_START_FIELD"), c3d.numbers("TRIAL:ACTUAL_END_FIELD")
    if first is not None and last is not None and len(first) >= 2 and len(last) >= 2:

        def words(values):
            return int(values[0]) % 65536 + (int(values[1]) % 65536 << 16)

        return words(last) - words(first) + 1
    return c3d.header_frames[1] - c3d.header_frames[0] + 1


def _point_labels(c3d, count):
    """POINT:LABELS without subject prefixes (``Subject1:LHipAngles`` -> ``LHipAngles``)."""
    labels = c3d.strings("POINT:LABELS")
    if len(labels) < count:
        raise c3d.error("POINT:LABELS", f"{len(labels)} labels for POINT:USED = {count}")
    return [label.rsplit(":", 1)[-1] for label in labels[:count]]
