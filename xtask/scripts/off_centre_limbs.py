"""Balls with limbs that meet them off their centre, as stick figures,
molecules' ball-and-stick models and neurons' somata give them: each of
12 seeded shapes is a ball (radius 0.2-0.35) with 3-6 straight cylinders
(radius 0.008-0.06, 8-24 sides, as single slivers or split to 0.02)
whose axes pass the ball's centre at 0-85% of its radius, at any angle.
Each mesh has its truth (NAME.truth.json): every limb from the ball's
centre to where its axis leaves the ball, then along the limb. A user
expects one component, a branch per limb along its axis, inside.
Usage:

    pip install trimesh manifold3d
    python3 xtask/scripts/off_centre_limbs.py OUT_DIR

Not run by the tests (tests/rough_meshes.rs has `data/hard/stick_figure`);
docs/TUNING.md "Links that graze a limb's crease" measures on it.
"""
import sys, os, json, numpy as np, trimesh, manifold3d as m3

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sliver_tubes import tube  # noqa: E402

out = sys.argv[1] if len(sys.argv) > 1 else '.'
os.makedirs(out, exist_ok=True)


def polyline(a, b):
    n = max(2, int(np.linalg.norm(b - a) / 0.01) + 1)
    return [list(a + (b - a) * k / (n - 1)) for k in range(n)]


for seed in range(12):
    rng = np.random.default_rng(seed)
    R = rng.uniform(0.2, 0.35)
    sides = int(rng.choice([8, 16, 24]))
    fine = seed % 2 == 1
    n_limbs = int(rng.integers(3, 7))
    parts = [m3.Manifold.sphere(R, 48)]
    pls, rads = [], []
    dirs = []
    while len(dirs) < n_limbs:
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        # Limbs apart from each other, so each has its own branch.
        if all(d @ e < 0.8 for e in dirs):
            dirs.append(d)
    for d in dirs:
        r = rng.uniform(0.008, 0.06)
        # The axis passes the centre at `off` of the radius; it starts
        # inside the ball and runs out along a direction near d.
        off = rng.uniform(0.0, 0.85) * R
        side = np.cross(d, rng.normal(size=3))
        side /= np.linalg.norm(side)
        a = side * off
        length = rng.uniform(0.4, 0.9)
        t_exit = np.sqrt(R * R - off * off)
        exit_ = a + t_exit * d
        tip = exit_ + length * d
        parts.append(tube(a, tip, r, sides))
        pls += [polyline(np.zeros(3), exit_), polyline(exit_, tip)]
        rads += [[R] * len(pls[-2]), [r] * len(pls[-1])]
    u = m3.Manifold.batch_boolean(parts, m3.OpType.Add).to_mesh()
    v, f = u.vert_properties[:, :3], u.tri_verts
    if fine:
        v, f = trimesh.remesh.subdivide_to_size(v, f, max_edge=0.02)
    mesh = trimesh.Trimesh(v, f)
    name = f'limbs_{seed:02d}'
    mesh.export(os.path.join(out, name + '.obj'))
    truth = {'name': name, 'components': 1, 'loops': 0, 'leaves': n_limbs, 'junctions': 1,
             'polylines': pls, 'radius': rads}
    json.dump(truth, open(os.path.join(out, name + '.truth.json'), 'w'))
    print(name, len(mesh.vertices), 'vertices', n_limbs, 'limbs', 'fine' if fine else f'{sides} slivers')
