"""libigl's side of the re-solve comparison (issue 27): the skin fit's problem as
`picture-character fit --dump-problem` writes it, posed to libigl's min_quad_with_fixed and
timed there.

The scale-free energy (Igarashi, Moscovich and Hughes 2005, step one; src/core/deform/skin.rs)
is built here from the dumped mesh, independently of the crate: every triangle expresses each
corner k in the frame of the opposite edge (i, j), z_k - z_i = w (z_j - z_i) with w complex,
and the energy is the sum of |z_k - (1 - w) z_i - w z_j|^2 over corners (a relation of a
sliver edge, |e|^2 <= 1e-6 of the triangle's, is left out as the crate does), plus
|z_a - z_b|^2 for every bridge and the regularisation's eps |z - z_rest|^2. In real unknowns
(x_v, y_v interleaved) that is |R Z|^2 + eps |Z - Z_rest|^2, which min_quad_with_fixed takes as
A = 2 (R^T R + eps I), B = -2 eps Z_rest, with the pinned unknowns known. Its precompute
factors A's free block (Eigen's SimplicialLLT, AMD ordering); its solve forms the right-hand
side from the known values and back-substitutes: what the crate's re-solve does.

Prints one JSON object per problem: median seconds of the precompute and of one solve, and the
largest distance (pixels) between libigl's solution and the crate's (`solution-rust.txt`,
written by `cargo bench --bench peer`), when that is there.
"""

import argparse
import json
import statistics
import time
from pathlib import Path

import igl
import numpy as np
import scipy.sparse as sp

# The edge opposite each corner, as the crate's TRIANGLE_EDGES.
OPPOSITE_EDGES = [(1, 2), (2, 0), (0, 1)]
SLIVER = 1e-6


def load(folder):
    vertices, triangles, bridges = [], [], []
    with open(folder / "mesh.obj") as obj:
        for line in obj:
            words = line.split()
            if not words:
                continue
            if words[0] == "v":
                vertices.append((float(words[1]), float(words[2])))
            elif words[0] == "f":
                triangles.append([int(w) - 1 for w in words[1:4]])
            elif words[0] == "l":
                bridges.append([int(w) - 1 for w in words[1:3]])
    constraints = json.loads((folder / "constraints.json").read_text())
    if constraints["energy"] != "scale-free":
        raise SystemExit(f"{folder}: only the scale-free energy is built here")
    # The crate reads the positions and targets in single precision: so are they here, or the
    # relations of the sliver triangles seen edge on would differ.
    xy = np.array(vertices, dtype=np.float32).astype(np.float64)
    rest = xy[:, 0] + 1j * xy[:, 1]
    return (
        rest,
        np.array(triangles, dtype=np.int64).reshape(-1, 3),
        np.array(bridges, dtype=np.int64).reshape(-1, 2),
        constraints,
    )


def relations(rest, triangles):
    """Each kept relation's three vertices and complex coefficients."""
    corners = rest[triangles]
    edges = [corners[:, j] - corners[:, i] for i, j in OPPOSITE_EDGES]
    size2 = sum(np.abs(e) ** 2 for e in edges)
    columns, coefficients = [], []
    for k, (i, j) in enumerate(OPPOSITE_EDGES):
        e = edges[k]
        keep = np.abs(e) ** 2 > SLIVER * size2
        w = (corners[keep, k] - corners[keep, i]) / e[keep]
        t = triangles[keep]
        columns.append(np.stack([t[:, k], t[:, i], t[:, j]], axis=1))
        coefficients.append(np.stack([np.ones_like(w), w - 1.0, -w], axis=1))
    return np.concatenate(columns), np.concatenate(coefficients)


def energy_matrix(rest, triangles, bridges, eps):
    """A = 2 (R^T R + eps I) over the interleaved real unknowns."""
    vertices, c = relations(rest, triangles)
    count = len(vertices)
    rows, cols, values = [], [], []
    # Re(c z) = Re c x - Im c y and Im(c z) = Im c x + Re c y, each a real row.
    relation = np.repeat(np.arange(count), 3)
    v = vertices.ravel()
    cr, ci = c.real.ravel(), c.imag.ravel()
    for row, col, value in (
        (2 * relation, 2 * v, cr),
        (2 * relation, 2 * v + 1, -ci),
        (2 * relation + 1, 2 * v, ci),
        (2 * relation + 1, 2 * v + 1, cr),
    ):
        rows.append(row)
        cols.append(col)
        values.append(value)
    # Then each bridge's relation z_a - z_b, again as two real rows.
    base = 2 * count
    b = np.arange(len(bridges))
    for axis in (0, 1):
        for end, sign in ((0, 1.0), (1, -1.0)):
            rows.append(base + 2 * b + axis)
            cols.append(2 * bridges[:, end] + axis)
            values.append(np.full(len(b), sign))
    size = 2 * len(rest)
    r = sp.csr_matrix(
        (np.concatenate(values), (np.concatenate(rows), np.concatenate(cols))),
        shape=(base + 2 * len(bridges), size),
    )
    q = (r.T @ r + eps * sp.identity(size)).tocsc()
    return 2.0 * q


def median_seconds(run, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def compare(folder, factor_repeats, solve_repeats):
    rest, triangles, bridges, constraints = load(folder)
    eps = constraints["regularisation"]
    a = energy_matrix(rest, triangles, bridges, eps)
    pinned = np.array(constraints["pinned"], dtype=np.int64)
    known = np.stack([2 * pinned, 2 * pinned + 1], axis=1).ravel()
    y = np.array(constraints["targets"], dtype=np.float32).astype(np.float64).reshape(-1, 1)
    b = (-2.0 * eps * np.stack([rest.real, rest.imag], axis=1)).reshape(-1, 1)
    empty = sp.csc_matrix((0, a.shape[0]))
    beq = np.zeros((0, 1))

    def precompute():
        data = igl.min_quad_with_fixed_data()
        igl.min_quad_with_fixed_precompute(a, known, empty, True, data)
        return data

    data = precompute()
    solve = lambda: igl.min_quad_with_fixed_solve(data, b, y, beq)  # noqa: E731
    solve()
    result = {
        "problem": folder.name,
        "vertices": len(rest),
        "pinned": len(pinned),
        "factor_s": median_seconds(precompute, factor_repeats),
        "resolve_s": median_seconds(solve, solve_repeats),
    }
    ours = folder / "solution-rust.txt"
    if ours.exists():
        theirs = solve().reshape(-1, 2)
        crate = np.loadtxt(ours).reshape(-1, 2)
        result["max_difference_px"] = float(np.max(np.linalg.norm(theirs - crate, axis=1)))
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("problems", nargs="+", type=Path, help="dumped problem folders")
    parser.add_argument("--factor-repeats", type=int, default=3)
    parser.add_argument("--solve-repeats", type=int, default=50)
    arguments = parser.parse_args()
    for folder in arguments.problems:
        print(json.dumps(compare(folder, arguments.factor_repeats, arguments.solve_repeats)))


if __name__ == "__main__":
    main()
