#!/usr/bin/env python3
"""Writes the binary seeds of tests/fuzz/corpus (LAS, binary PLY / PCD,
KMZ) from scratch, so that they are ours and small. Run from the repo root:
python3 tests/fuzz/make_seeds.py. The text seeds are handwritten files.

LAS layout: ASPRS LAS 1.2 / 1.4 specifications, "Public Header Block",
"Variable Length Records" and "Point Data Record Format 1 / 6"."""
import io
import os
import re
import struct
import subprocess
import zipfile

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")


def vlr(user, record_id, payload):
    return (struct.pack("<H16sHH32s", 0, user.encode(), record_id,
                        len(payload), b"seed") + payload)


def las(minor, fmt, points, vlrs):
    rec_len = {1: 28, 6: 30}[fmt]
    header_size = {2: 227, 4: 375}[minor]
    vlr_bytes = b"".join(vlrs)
    offset = header_size + len(vlr_bytes)
    scale, off = (0.01, 0.01, 0.01), (85000.0, 447000.0, 0.0)
    xs = [p[0] for p in points]
    ys = [p[1] for p in points]
    zs = [p[2] for p in points]
    h = bytearray()
    h += b"LASF" + struct.pack("<HH", 0, 0) + bytes(16)
    h += struct.pack("<BB", 1, minor) + b"vantage".ljust(32, b"\0")
    h += b"make_seeds.py".ljust(32, b"\0") + struct.pack("<HH", 1, 2026)
    h += struct.pack("<HIIBH", header_size, offset, len(vlrs), fmt, rec_len)
    legacy = len(points) if fmt < 6 else 0
    h += struct.pack("<I", legacy) + struct.pack("<5I", legacy, 0, 0, 0, 0)
    h += struct.pack("<3d", *scale) + struct.pack("<3d", *off)
    h += struct.pack("<6d", max(xs), min(xs), max(ys), min(ys), max(zs),
                     min(zs))
    if minor >= 3:
        h += struct.pack("<Q", 0)
    if minor >= 4:
        h += struct.pack("<QIQ", 0, 0, len(points)) + struct.pack(
            "<15Q", len(points), *([0] * 14))
    assert len(h) == header_size, len(h)
    body = bytearray()
    for i, (x, y, z, cls) in enumerate(points):
        ix = round((x - off[0]) / scale[0])
        iy = round((y - off[1]) / scale[1])
        iz = round((z - off[2]) / scale[2])
        if fmt == 1:
            body += struct.pack("<iiiHBBbBHd", ix, iy, iz, 100 + i, 0x09, cls,
                                0, 0, 1, float(i))
        else:
            body += struct.pack("<iiiHBBBBhHd", ix, iy, iz, 100 + i, 0x11,
                                0, cls, 0, 0, 1, float(i))
    return bytes(h) + vlr_bytes + bytes(body)


def geokeys(epsg):
    return struct.pack("<8H", 1, 1, 0, 1, 3072, 0, 1, epsg)


def write(path, data):
    full = os.path.join(HERE, path)
    os.makedirs(os.path.dirname(full), exist_ok=True)
    with open(full, "wb") as f:
        f.write(data)


pts = [(85000.0 + i, 447000.0 + 2 * i, 1.5 * i, [1, 2, 6][i % 3])
       for i in range(12)]
write("las/v12_f1_geokeys.las",
      las(2, 1, pts, [vlr("LASF_Projection", 34735, geokeys(28992))]))
wkt = (b'PROJCS["Amersfoort / RD New",GEOGCS["Amersfoort"],'
       b'AUTHORITY["EPSG","28992"]]\0')
write("las/v14_f6_wkt.las",
      las(4, 6, pts[:5], [vlr("LASF_Projection", 2112, wkt)]))
write("las/v12_empty.las", las(2, 1, [(0, 0, 0, 0)], [])[:227])

# Binary PLY mesh (little and big endian) and a binary PCD.
def ply_mesh(endian):
    e = "<" if endian == "little" else ">"
    head = ("ply\nformat binary_%s_endian 1.0\nelement vertex 4\n"
            "property float x\nproperty float y\nproperty float z\n"
            "element face 2\nproperty list uchar int vertex_indices\n"
            "end_header\n" % endian).encode()
    body = b"".join(struct.pack(e + "3f", *v)
                    for v in [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 1)])
    body += struct.pack(e + "B3i", 3, 0, 1, 2)
    body += struct.pack(e + "B4i", 4, 0, 1, 2, 3)
    return head + body


write("ply_mesh/binary_le.ply", ply_mesh("little"))
write("ply_mesh/binary_be.ply", ply_mesh("big"))
write("ply_cloud/binary_le.ply",
      b"ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
      b"property double x\nproperty double y\nproperty double z\n"
      b"end_header\n" +
      b"".join(struct.pack("<3d", i, 2.0 * i, 3.0 * i) for i in range(3)))
write("pcd/binary.pcd",
      b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
      b"WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA binary\n" +
      struct.pack("<6f", 0, 0, 0, 1, 2, 3))

# KMZ: the WPML seed zipped as DJI Pilot 2 lays it out (wpmz/...).
with open(os.path.join(HERE, "wpml_xml", "waylines.wpml"), "rb") as f:
    wpml = f.read()
buf = io.BytesIO()
with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
    z.writestr("wpmz/template.kml", b"<kml/>")
    z.writestr("wpmz/waylines.wpml", wpml)
write("dji_wpml/waypoint.kmz", buf.getvalue())
buf = io.BytesIO()
with zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as z:
    z.writestr("wpmz/waylines.wpml", wpml)
write("dji_wpml/stored.kmz", buf.getvalue())

# Protobuf wire format (protobuf.dev/programming-guides/encoding) for the
# request validators' seeds: vantage.v1.SubmitJobRequest and
# UploadSceneRequest, field numbers from proto/vantage/v1/*.proto.
def varint(n):
    out = bytearray()
    n &= (1 << 64) - 1
    while True:
        b = n & 0x7F
        n >>= 7
        out.append(b | (0x80 if n else 0))
        if not n:
            return bytes(out)


def key(num, wire):
    return varint(num << 3 | wire)


def f_varint(num, n):
    return key(num, 0) + varint(n)


def f_bytes(num, b):
    if isinstance(b, str):
        b = b.encode()
    return key(num, 2) + varint(len(b)) + b


def f_double(num, d):
    return key(num, 1) + struct.pack("<d", d)


def vec3(x, y, z):
    return f_double(1, x) + f_double(2, y) + f_double(3, z)


def label(k, v):
    return f_bytes(4, f_bytes(1, k) + f_bytes(2, v))


route = (f_bytes(1, vec3(85000, 447000, 0)) + f_bytes(1, vec3(1, 2, 3)) +
         f_varint(2, 1) + f_double(3, 2.5) + f_varint(4, 7) +
         f_varint(5, 100) + f_varint(6, 1) + f_varint(7, 2) +
         f_bytes(9, struct.pack("<2d", 5000, 6000)) + f_varint(12, 4) +
         f_double(14, 10))
write("submit_job/route.pb",
      f_varint(1, 1) + f_bytes(2, "scn-1") + f_bytes(10, route) +
      f_bytes(3, "retry-1") + label("work_order", "WO-17") +
      label("site", "delft"))
repair = f_double(1, 0.25) + f_double(2, 0.4) + f_double(7, 0.03)
write("submit_job/repair.pb",
      f_varint(1, 2) + f_bytes(2, "city") + f_bytes(2, "cloud") +
      f_bytes(11, repair))
write("submit_job/reconstruct.pb",
      f_varint(1, 3) + f_bytes(2, "mesh") +
      f_bytes(12, f_double(1, 0.01) + f_varint(5, 4000)))
write("submit_job/wrong_params.pb", f_varint(1, 1) + f_bytes(11, b""))
write("submit_job/unknown_type.pb", f_varint(1, 99))

meta = (f_bytes(1, "delft") + f_varint(2, 1) + f_bytes(3, "cityjson") +
        f_bytes(4, "EPSG:7415") + f_bytes(5, "delft.city.json") +
        f_bytes(6, "up-1"))
write("upload_scene/metadata.pb", f_bytes(1, meta))
write("upload_scene/local.pb",
      f_bytes(1, f_varint(2, 4) + f_bytes(4, "LOCAL") + f_bytes(5, "w.csv")))
write("upload_scene/wkt.pb",
      f_bytes(1, f_varint(2, 2) + f_bytes(4, "EPSG:28992+5709")))
write("upload_scene/chunk.pb", f_bytes(2, f_varint(1, 0) + f_bytes(2, b"LASF")))


# One SubmitJobRequest per job type with every param of its params message
# set to its documented default (the `// [default]` comment that
# tests/server/registry_test.cc keeps equal to the core initialiser), so
# the fuzzer starts from params the kind's validate accepts, with every
# field present. Written as text format from proto/vantage/v1/job.proto and
# encoded by protoc (protobuf-compiler, scripts/deps.txt); the list params
# documented [none] get one entry.
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))))
PROTO = os.path.join(ROOT, "proto")


def proto_messages(text):
    """{message name: [(label, type, field name, default text)]}."""
    out, name = {}, None
    for line in text.splitlines():
        m = re.match(r"^message (\w+) \{", line)
        if m:
            name = m.group(1)
            out[name] = []
            continue
        if line.startswith("}"):
            name = None
            continue
        m = re.match(r"^\s+(optional |repeated )?([\w.]+) (\w+) = \d+;"
                     r"(?:.*\[([^\]]*)\])?", line)
        if name and m:
            out[name].append(((m.group(1) or "").strip(), m.group(2), m.group(3),
                              m.group(4)))
    return out


def enum_value(enum, choice):
    # The inverse of server/params_mapper.cc EnumChoiceName: choice
    # "min_max" of enum Objective is OBJECTIVE_MIN_MAX.
    return re.sub(r"(?<!^)([A-Z])", r"_\1", enum).upper() + "_" + choice.upper()


def default_params(fields):
    lines = []
    for label, ftype, name, default in fields:
        if default is None:
            raise SystemExit(f"job.proto: {name} has no [default] comment")
        if ftype == "Vec3":
            lines.append(f"{name} {{ x: 85000 y: 447000 z: 0 }}")
        elif label == "repeated" and default == "none":
            lines.append(f"{name}: 5000")
        elif ftype[0].isupper():
            lines.append(f"{name}: {enum_value(ftype, default)}")
        else:
            lines.append(f"{name}: {default}")
    return "\n".join(lines)


with open(os.path.join(PROTO, "vantage", "v1", "job.proto")) as f:
    messages = proto_messages(f.read())
kinds = [("route", 1, "RouteParams", ["way"]),
         ("repair", 2, "RepairParams", ["city", "cloud"]),
         ("reconstruct", 3, "ReconstructParams", ["mesh"])]
for kind, job_type, message, scenes in kinds:
    text = (f"type: {job_type}\n" +
            "".join(f'scene_ids: "{s}"\n' for s in scenes) +
            f"{kind} {{\n{default_params(messages[message])}\n}}\n")
    encoded = subprocess.run(
        ["protoc", f"--proto_path={PROTO}", "--proto_path=/usr/include",
         "--encode=vantage.v1.SubmitJobRequest", "vantage/v1/job.proto"],
        input=text.encode(), capture_output=True, check=True).stdout
    write(f"submit_job/{kind}_defaults.pb", encoded)
