"""svlight's own OBJ parser vs trimesh's on one generated file (a grid of quads with UVs).

    python benchmarks/bench_obj_parse.py [--n 300] [--repeats 5]

Prints the median seconds of each and their ratio, measured in the same run, and checks the
two give the same triangles (on this file trimesh reads correctly: positive indices, spaces).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh

from svlight.scenes.meshfile.obj import parse_obj


def write_grid(path: Path, n: int) -> None:
    g = np.stack(np.meshgrid(np.arange(n), np.arange(n), indexing="ij"), -1).reshape(-1, 2)
    lines = ["o grid"] + [f"v {x * 0.01} 0 {y * 0.01}" for x, y in g] + [f"vt {x / n} {y / n}" for x, y in g]
    idx = np.arange(n * n).reshape(n, n) + 1
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    lines += [f"f {p}/{p} {q}/{q} {r}/{r} {s}/{s}" for p, q, r, s in zip(a, b, c, d)]
    path.write_text("\n".join(lines) + "\n")


def triangles(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    t = np.sort(np.round(np.asarray(vertices, np.float64)[faces], 6).reshape(len(faces), 3, 3).view(
        [("x", float), ("y", float), ("z", float)]).reshape(len(faces), 3), axis=1)
    t = t.view(float).reshape(len(faces), 9)
    return t[np.lexsort(t.T[::-1])]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=300, help="grid vertices per side")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "grid.obj"
        write_grid(path, args.n)
        ours, theirs = [], []
        for _ in range(args.repeats):
            t = time.perf_counter()
            shape = parse_obj(path).shapes[0]
            ours.append(time.perf_counter() - t)
            t = time.perf_counter()
            mesh = trimesh.load(str(path), process=False, force="mesh")
            theirs.append(time.perf_counter() - t)
        same = np.array_equal(triangles(shape.vertices, shape.faces), triangles(mesh.vertices, mesh.faces))
        print(f"{len(shape.faces)} triangles, {path.stat().st_size / 1e6:.1f} MB: svlight {np.median(ours):.2f} s, "
              f"trimesh {np.median(theirs):.2f} s, ratio {np.median(ours) / np.median(theirs):.2f}, "
              f"same triangles: {same}")


if __name__ == "__main__":
    main()
