"""Tubes of slivers, as CAD exports and boolean unions give them: cylinders
whose sides are single triangles from end to end (8, 16 or 24 sides), on a
ball, as a stick figure's limbs, and as a bent wire of straight pieces with
balls at the joints; each at a few radii, from well above the normal offset
to a fifth of it, and each also with its edges split to 0.02 (the same
solid finely tessellated). Each mesh has its truth (segments and radii) as
NAME.truth.json. A user expects a branch per tube, on its axis, to its end.
Usage:

    pip install trimesh manifold3d
    python3 xtask/scripts/sliver_tubes.py OUT_DIR

Not run by the tests (tests/rough_meshes.rs has the tail); docs/TUNING.md
"A tube of slivers thinner than twice the offset is split along it"
measures on it.
"""
import sys, os, json, numpy as np, trimesh, manifold3d as m3

out = '.'


def tube(a, b, r, sides):
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    L = np.linalg.norm(d)
    z = d / L
    x = np.cross(z, [1, 0, 0] if abs(z[0]) < 0.9 else [0, 1, 0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    M = np.column_stack([x, y, z, a])
    return m3.Manifold.cylinder(L, r, r, sides).transform(M[:3, :4].tolist())


def ball(p, r, segments=32):
    return m3.Manifold.sphere(r, segments).translate(list(map(float, p)))


def save(name, parts, segments, leaves, junctions=0):
    u = m3.Manifold.batch_boolean(parts, m3.OpType.Add).to_mesh()
    t = trimesh.Trimesh(u.vert_properties[:, :3], u.tri_verts)
    pls, rads = [], []
    for a, b, r in segments:
        a, b = np.asarray(a, float), np.asarray(b, float)
        n = max(2, int(np.linalg.norm(b - a) / 0.01) + 1)
        pls.append([list(a + (b - a) * k / (n - 1)) for k in range(n)])
        rads.append([r] * n)
    truth = {'components': 1, 'loops': 0, 'leaves': leaves, 'junctions': junctions, 'polylines': pls, 'radius': rads}
    for suffix, mesh in [('', t), ('_fine', None)]:
        if mesh is None:
            v, f = trimesh.remesh.subdivide_to_size(t.vertices, t.faces, max_edge=0.02)
            mesh = trimesh.Trimesh(v, f)
        mesh.export(os.path.join(out, name + suffix + '.obj'))
        json.dump(dict(truth, name=name + suffix), open(os.path.join(out, name + suffix + '.truth.json'), 'w'))
        print(name + suffix, len(mesh.vertices), 'vertices')


if __name__ == '__main__':
    out = sys.argv[1] if len(sys.argv) > 1 else '.'
    os.makedirs(out, exist_ok=True)
    for r in (0.03, 0.012, 0.004):
        for sides in (8, 16):
            # A ball of radius 0.3 with a tail from its surface to x = 1.2.
            save(f'tail_r{r}_s{sides}', [ball([0, 0, 0], 0.3), tube([0.2, 0, 0], [1.2, 0, 0], r, sides)],
                 [([0, 0, 0], [0.3, 0, 0], 0.3), ([0.3, 0, 0], [1.2, 0, 0], r)], 2)

    # A stick figure: a ball body, four legs and a neck of 24-sided slivers.
    for r in (0.04, 0.015):
        legs = [([sx * 0.15, sy * 0.1, -0.1], [sx * 0.2, sy * 0.15, -0.8]) for sx in (-1, 1) for sy in (-1, 1)]
        parts = [ball([0, 0, 0], 0.25)] + [tube(a, b, r, 24) for a, b in legs] + [tube([0, 0, 0.2], [0.3, 0, 0.7], r, 24)]
        # Each limb's axis starts inside the ball: its truth runs from the ball's
        # centre to where the axis leaves the ball, then along the limb.
        segs = []
        for a, b in legs + [([0, 0, 0.2], [0.3, 0, 0.7])]:
            a, b = np.asarray(a, float), np.asarray(b, float)
            d = (b - a) / np.linalg.norm(b - a)
            t = -a @ d + np.sqrt((a @ d) ** 2 - a @ a + 0.25 ** 2)
            segs += [([0, 0, 0], a + t * d, 0.25), (a + t * d, b, r)]
        save(f'stick_r{r}', parts, segs, 5, junctions=1)

    # A bent wire: straight 16-sided pieces with balls at the joints.
    for r in (0.02, 0.006):
        pts = [np.array([np.cos(t) * 0.8, np.sin(t) * 0.8, 0.3 * t]) for t in np.linspace(0, 3.0, 7)]
        parts = [tube(a, b, r, 16) for a, b in zip(pts, pts[1:])] + [ball(p, r, 16) for p in pts]
        save(f'wire_r{r}', parts, [(a, b, r) for a, b in zip(pts, pts[1:])], 2)
