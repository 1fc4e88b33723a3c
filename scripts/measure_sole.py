#!/usr/bin/python3
"""Measure a foot's (or hand's) contact face from its STL mesh, in the link frame.

Usage: /usr/bin/python3 scripts/measure_sole.py MESH.stl [--axis=-z] [--tol 0.002]

Reads a binary STL (the DRC-HUBO meshes of Debian's dart-doc are binary despite a text
header), finds the extreme coordinate along --axis (default -z: the lowest point of a foot
whose link frame has z up in the zero pose), and reports the faces lying within --tol of that
plane whose normals point along --axis: their vertices' bounding rectangle (the sole), its
centre and the plane's offset. The URDF visual origin of the mesh must be the identity (it is
for every DRC-HUBO link); otherwise transform the output.
"""
import argparse
import struct
import sys

import numpy as np


def read_stl(path):
    with open(path, "rb") as f:
        data = f.read()
    n = struct.unpack_from("<I", data, 80)[0]
    if 84 + 50 * n == len(data):
        rec = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)),
                                                  ("a", "<u2")]), count=n, offset=84)
        return rec["n"].astype(float), rec["v"].astype(float)
    # ASCII fallback
    normals, verts = [], []
    cur = []
    for line in data.decode("ascii", "replace").splitlines():
        w = line.split()
        if not w:
            continue
        if w[0] == "facet":
            normals.append([float(x) for x in w[2:5]])
        elif w[0] == "vertex":
            cur.append([float(x) for x in w[1:4]])
            if len(cur) == 3:
                verts.append(cur)
                cur = []
    return np.array(normals), np.array(verts)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mesh")
    ap.add_argument("--axis", default="-z", choices=["-x", "+x", "-y", "+y", "-z", "+z"])
    ap.add_argument("--tol", type=float, default=0.002, help="plane tolerance [m]")
    a = ap.parse_args()
    normals, verts = read_stl(a.mesh)
    k = "xyz".index(a.axis[1])
    sign = -1.0 if a.axis[0] == "-" else 1.0
    # Recompute normals from the vertices (STL normals are not always trusted).
    e1 = verts[:, 1] - verts[:, 0]
    e2 = verts[:, 2] - verts[:, 0]
    nrm = np.cross(e1, e2)
    area = 0.5 * np.linalg.norm(nrm, axis=1)
    ok = area > 0
    nrm[ok] /= (2 * area[ok])[:, None]
    allv = verts.reshape(-1, 3)
    lo, hi = allv.min(axis=0), allv.max(axis=0)
    print(f"{a.mesh}: {len(verts)} faces; bbox min {np.round(lo, 4)} max {np.round(hi, 4)}")
    extreme = (allv[:, k] * sign).max() * sign
    d = np.abs(verts[:, :, k] - extreme).max(axis=1)
    face = ok & (d < a.tol) & (nrm[:, k] * sign > 0.99)
    if not face.any():
        print(f"no face within {a.tol} m of {a.axis[1]} = {extreme:.4f} facing {a.axis}")
        return 1
    fv = verts[face].reshape(-1, 3)
    others = [i for i in range(3) if i != k]
    flo, fhi = fv.min(axis=0), fv.max(axis=0)
    print(f"extreme {a.axis[1]} = {extreme:.4f} m; {face.sum()} faces on that plane, area "
          f"{area[face].sum():.5f} m^2")
    for i in others:
        n = "xyz"[i]
        print(f"  {n}: {flo[i]:.4f} .. {fhi[i]:.4f}  (size {fhi[i] - flo[i]:.4f}, centre "
              f"{0.5 * (flo[i] + fhi[i]):.4f})")
    rect = np.prod([fhi[i] - flo[i] for i in others])
    print(f"  bounding rectangle area {rect:.5f} m^2 (face area / rectangle "
          f"{area[face].sum() / rect:.3f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
