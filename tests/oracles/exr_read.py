"""Second EXR reader for tools/tests/exr_readers.rs (issue 19 item 9): reads an EXR that imsynth
wrote without imsynth's code, two ways, and writes what it found for the test to compare.

1. OpenCV (Debian 12's python3-opencv, which decodes through its own OpenEXR): cv2.imread with
   IMREAD_UNCHANGED gives the colour channels (B, G, R, A order) as float32.
2. A decoder of the OpenEXR file layout written here from the specification ("OpenEXR File
   Layout": magic, header attributes, chunk offset table, scan-line chunks; compression NONE,
   ZIPS or ZIP: zlib, then the byte predictor and the two-half interleave undone), which gives
   every channel, the depth and the u32 ids included.

Usage: OPENCV_IO_ENABLE_OPENEXR=1 python3 exr_read.py FILE.exr OUT_DIR

Writes OUT_DIR/<channel>.bin (raw little-endian, row 0 first, f32 or u32 as the file says),
OUT_DIR/cv2_bgra.bin (float32, height x width x 4) and prints one JSON object: the width and
height, the channels with their types, the compression and the string attributes. Exits
non-zero on anything it does not understand: the test fails rather than skips.
"""
import json
import os
import struct
import sys
import zlib

import cv2
import numpy as np

PIXEL_TYPES = {0: ("u32", np.dtype("<u4")), 1: ("f16", np.dtype("<f2")), 2: ("f32", np.dtype("<f4"))}
# Compression code -> (name, scan lines per chunk); only the lossless ones this reader decodes.
COMPRESSIONS = {0: ("none", 1), 2: ("zips", 1), 3: ("zip", 16)}


def cstring(data, at):
    end = data.index(b"\0", at)
    return data[at:end].decode("ascii"), end + 1


def parse_header(data):
    if data[:4] != b"\x76\x2f\x31\x01":
        raise SystemExit("not an OpenEXR file (magic)")
    version = struct.unpack_from("<I", data, 4)[0]
    if version & 0xFF != 2 or version & 0x1200:
        raise SystemExit(f"unsupported version field {version:#x} (tiled or multi-part)")
    at, attrs = 8, {}
    while data[at] != 0:
        name, at = cstring(data, at)
        kind, at = cstring(data, at)
        size = struct.unpack_from("<i", data, at)[0]
        at += 4
        attrs[name] = (kind, data[at : at + size])
        at += size
    return attrs, at + 1


def channels(value):
    out, at = [], 0
    while value[at] != 0:
        name, at = cstring(value, at)
        ptype, _linear, xs, ys = struct.unpack_from("<iB3xii", value, at)
        at += 16
        if (xs, ys) != (1, 1):
            raise SystemExit(f"channel {name}: subsampled")
        out.append((name, ptype))
    return out


def undo_zip(raw, expected):
    t = np.frombuffer(zlib.decompress(raw), dtype=np.uint8).astype(np.int64)
    if t.size != expected:
        raise SystemExit(f"zip chunk: {t.size} bytes, expected {expected}")
    t = (np.cumsum(t - 128) + 128) & 0xFF  # t[i] = t[i-1] + t[i] - 128, with t[0] unchanged
    t = t.astype(np.uint8)
    half = (t.size + 1) // 2
    out = np.empty_like(t)
    out[0::2] = t[:half]
    out[1::2] = t[half:]
    return out.tobytes()


def main():
    path, out_dir = sys.argv[1], sys.argv[2]
    data = open(path, "rb").read()
    attrs, at = parse_header(data)
    chans = channels(attrs["channels"][1])
    compression = attrs["compression"][1][0]
    if compression not in COMPRESSIONS:
        raise SystemExit(f"compression {compression} not decoded by this reader")
    cname, lines = COMPRESSIONS[compression]
    x0, y0, x1, y1 = struct.unpack("<iiii", attrs["dataWindow"][1])
    width, height = x1 - x0 + 1, y1 - y0 + 1
    chunks = (height + lines - 1) // lines
    offsets = struct.unpack_from(f"<{chunks}Q", data, at)
    planes = {name: bytearray() for name, _ in chans}
    for offset in offsets:
        y, size = struct.unpack_from("<ii", data, offset)
        rows = min(lines, y1 + 1 - y)
        expected = rows * width * 4 * len(chans)
        if any(PIXEL_TYPES[p][1].itemsize != 4 for _, p in chans):
            raise SystemExit("half channels are not decoded by this reader")
        raw = data[offset + 8 : offset + 8 + size]
        block = raw if (compression == 0 or size == expected) else undo_zip(raw, expected)
        row_bytes = width * 4
        for r in range(rows):
            for k, (name, _) in enumerate(chans):
                start = (r * len(chans) + k) * row_bytes
                planes[name] += block[start : start + row_bytes]
    for name, ptype in chans:
        arr = np.frombuffer(bytes(planes[name]), dtype=PIXEL_TYPES[ptype][1])
        if arr.size != width * height:
            raise SystemExit(f"channel {name}: {arr.size} samples")
        arr.tofile(os.path.join(out_dir, f"{name}.bin"))
    bgra = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    if bgra is None:
        raise SystemExit("cv2.imread could not read the file (OPENCV_IO_ENABLE_OPENEXR unset?)")
    if bgra.shape != (height, width, 4) or bgra.dtype != np.float32:
        raise SystemExit(f"cv2.imread gave {bgra.shape} {bgra.dtype}")
    np.ascontiguousarray(bgra).tofile(os.path.join(out_dir, "cv2_bgra.bin"))
    strings = {k: v[1].decode("utf-8") for k, v in attrs.items() if v[0] == "string"}
    print(
        json.dumps(
            {
                "width": width,
                "height": height,
                "channels": [[n, PIXEL_TYPES[p][0]] for n, p in chans],
                "compression": cname,
                "strings": strings,
            }
        )
    )


if __name__ == "__main__":
    main()
