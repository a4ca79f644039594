#!/usr/bin/env python3
"""Read a `hil run --record` log, decode the sensor samples, and plot them.

Needs the `cobs` package from PyPI (COBS decoding); the CRC is zlib's crc32. Plotting needs
matplotlib; without `--plot` the samples are printed as CSV and matplotlib is not imported.

    python3 -m venv /tmp/hil-py && /tmp/hil-py/bin/pip install cobs matplotlib
    /tmp/hil-py/bin/python examples/python/read_log.py run.log --plot sensors.png
    /tmp/hil-py/bin/python examples/python/read_log.py run.log --csv > sensors.csv

The log layout is in docs/PROTOCOL.md ("Log file"); the frame and postcard layout in the crate
docs of protocol/src/lib.rs; the field order of the messages in protocol/src/messages.rs. This
file decodes by hand from those documents, so it is also a check that they are complete.
"""

import argparse
import struct
import sys
import zlib

from cobs import cobs

MAGIC = b"DPHILLOG"
LOG_VERSION = 2
HEADER_LEN = 20
RECORD_HEAD_LEN = 11
RECORD_CRC_LEN = 4
MAX_FRAME_LEN = 263
KIND_TO_CONTROLLER, KIND_TO_PLANT, KIND_STEP, KIND_META, KIND_END = 0, 1, 2, 3, 4

# Variant indices of ToController, in declaration order (protocol/src/messages.rs).
TO_CONTROLLER = ["Hello", "Sensor", "Thrusters", "Setpoint", "Path", "Mode", "Heartbeat"]


class LogError(Exception):
    pass


def read_records(data, path):
    """Yields (index, tick_us, kind, frame bytes); raises LogError naming the byte offset."""
    if len(data) < HEADER_LEN:
        raise LogError(f"{path}: file too short for the {HEADER_LEN}-byte header")
    if data[:8] != MAGIC:
        raise LogError(f"{path}: byte 0: not a hil log (magic {data[:8]!r})")
    version, protocol_version, schema_hash = struct.unpack_from("<HHQ", data, 8)
    if version != LOG_VERSION:
        raise LogError(f"{path}: byte 8: log layout version {version}, this reads {LOG_VERSION}")
    at, index = HEADER_LEN, 0
    while True:
        if at == len(data):
            raise LogError(f"{path}: byte {at} (record {index}): cut short, no end record")
        if at + RECORD_HEAD_LEN > len(data):
            raise LogError(f"{path}: byte {at} (record {index}): truncated record head")
        tick_us, kind, length = struct.unpack_from("<QBH", data, at)
        if kind not in (KIND_TO_CONTROLLER, KIND_TO_PLANT, KIND_STEP, KIND_META, KIND_END):
            raise LogError(f"{path}: byte {at + 8} (record {index}): unknown kind {kind}")
        ok = {
            KIND_STEP: length == 0,
            KIND_META: length >= 1,
            KIND_END: length == 8,
        }.get(kind, 1 <= length <= MAX_FRAME_LEN)
        if not ok:
            raise LogError(f"{path}: byte {at + 9} (record {index}): bad length {length}")
        start = at + RECORD_HEAD_LEN
        end = start + length
        if end + RECORD_CRC_LEN > len(data):
            raise LogError(f"{path}: byte {start} (record {index}): truncated record")
        (crc,) = struct.unpack_from("<I", data, end)
        if zlib.crc32(data[at:end]) != crc:
            raise LogError(f"{path}: byte {at} (record {index}): damaged (checksum)")
        if kind == KIND_END:
            (count,) = struct.unpack_from("<Q", data, start)
            if count != index or end + RECORD_CRC_LEN != len(data):
                raise LogError(f"{path}: byte {at} (record {index}): bad end record")
            return
        if kind != KIND_META:
            yield index, tick_us, kind, data[start:end]
        at, index = end + RECORD_CRC_LEN, index + 1


def unframe(frame):
    """COBS-decodes a frame (trailing 0x00 delimiter) and checks its CRC-32; returns the payload."""
    if frame[-1:] == b"\x00":
        frame = frame[:-1]
    body = cobs.decode(frame)
    if len(body) < 5:
        raise ValueError("frame shorter than a payload byte and its CRC-32")
    payload, crc = body[:-4], struct.unpack("<I", body[-4:])[0]
    if zlib.crc32(payload) != crc:
        raise ValueError("CRC-32 mismatch")
    return payload


class Reader:
    """A cursor over a postcard payload."""

    def __init__(self, b):
        self.b, self.i = b, 0

    def varint(self):
        shift = value = 0
        while True:
            byte = self.b[self.i]
            self.i += 1
            value |= (byte & 0x7F) << shift
            if byte < 0x80:
                return value
            shift += 7

    def f32(self):
        (v,) = struct.unpack_from("<f", self.b, self.i)
        self.i += 4
        return v

    def option(self, read):
        flag = self.b[self.i]
        self.i += 1
        return read() if flag else None


def decode_sensor(r):
    """SensorSample, fields in declaration order."""
    s = {"seq": r.varint(), "tick_us": r.varint()}
    for name in ["north_m", "east_m", "down_m", "roll_rad", "pitch_rad", "heading_rad"]:
        s[name] = r.f32()
    s["body_velocity"] = r.option(lambda: (r.f32(), r.f32(), r.f32()))
    s["yaw_rate_radps"] = r.option(r.f32)
    s["wind_speed_mps"] = r.f32()
    s["wind_from_rad"] = r.f32()
    s["valid"] = r.varint()
    return s


def sensor_samples(path):
    """The sensor samples the controller took in, with the tick of their record."""
    with open(path, "rb") as f:
        data = f.read()
    out = []
    for index, tick_us, kind, frame in read_records(data, path):
        if kind != KIND_TO_CONTROLLER:
            continue
        try:
            r = Reader(unframe(frame))
            variant = r.varint()
            if variant != TO_CONTROLLER.index("Sensor"):
                continue
            s = decode_sensor(r)
        except Exception as e:  # a bad frame is reported, never skipped silently
            raise LogError(f"{path}: record {index}: frame does not decode: {e}") from e
        if r.i != len(r.b):
            raise LogError(f"{path}: record {index}: {len(r.b) - r.i} bytes after the sample")
        s["record_tick_us"] = tick_us
        out.append(s)
    return out


COLUMNS = ["record_tick_us", "seq", "tick_us", "north_m", "east_m", "down_m", "roll_rad",
           "pitch_rad", "heading_rad", "yaw_rate_radps", "wind_speed_mps", "wind_from_rad",
           "valid"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log")
    ap.add_argument("--csv", action="store_true", help="print the samples as CSV")
    ap.add_argument("--plot", metavar="PNG", help="plot north, east and heading to PNG")
    a = ap.parse_args()
    try:
        samples = sensor_samples(a.log)
    except (LogError, OSError) as e:
        print(f"read_log: error: {e}", file=sys.stderr)
        return 2
    if a.csv or not a.plot:
        print(",".join(COLUMNS))
        for s in samples:
            print(",".join("" if s[c] is None else repr(s[c]) for c in COLUMNS))
    if a.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        t = [s["record_tick_us"] * 1e-6 for s in samples]
        fig, ax = plt.subplots(3, 1, sharex=True, figsize=(8, 7))
        for axis, key, label in [(ax[0], "north_m", "north (m)"), (ax[1], "east_m", "east (m)"),
                                 (ax[2], "heading_rad", "heading (rad)")]:
            axis.plot(t, [s[key] for s in samples], ".", markersize=2)
            axis.set_ylabel(label)
            axis.grid(True)
        ax[2].set_xlabel("time the controller took the sample in (s)")
        fig.suptitle(f"sensor samples of {a.log}")
        fig.savefig(a.plot, dpi=120)
        print(f"wrote {a.plot} ({len(samples)} samples)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except BrokenPipeError:  # `read_log.py run.log | head` is fine
        sys.exit(0)
