#!/usr/bin/env python3
"""Derives data/demo/delft_roof_waypoints.csv from the Delft city model in
../shared/data/ahn3-delft/delft_lod1.city.json (CityJSON 2.0, EPSG:7415): one
waypoint 30 m above the highest roof point of every Building, over the plan
centroid of its vertices. Deterministic; rerun to regenerate."""
import json
import sys
from pathlib import Path

src = Path(sys.argv[1] if len(sys.argv) > 1 else "../shared/data/ahn3-delft/delft_lod1.city.json")
dst = Path(sys.argv[2] if len(sys.argv) > 2 else "data/demo/delft_roof_waypoints.csv")
doc = json.loads(src.read_text())
scale = doc["transform"]["scale"]
translate = doc["transform"]["translate"]
verts = doc["vertices"]


def walk(b, out):
    if isinstance(b, int):
        out.add(b)
    else:
        for x in b:
            walk(x, out)


rows = []
for oid in sorted(doc["CityObjects"]):
    obj = doc["CityObjects"][oid]
    if obj.get("type") != "Building":
        continue
    idx = set()
    for g in obj.get("geometry", []):
        walk(g["boundaries"], idx)
    if not idx:
        continue
    pts = [[verts[i][k] * scale[k] + translate[k] for k in range(3)] for i in idx]
    x = sum(p[0] for p in pts) / len(pts)
    y = sum(p[1] for p in pts) / len(pts)
    z = max(p[2] for p in pts) + 30.0
    rows.append((x, y, z))

dst.parent.mkdir(parents=True, exist_ok=True)
with dst.open("w") as f:
    f.write("x,y,z,gimbal_pitch_deg\n")
    for x, y, z in rows:
        f.write(f"{x:.3f},{y:.3f},{z:.3f},-90\n")
print(f"{len(rows)} waypoints -> {dst}")
