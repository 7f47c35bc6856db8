# A ball with tentacles tapering below what the field resolves, as a boolean
# union gives it: each tentacle ten capsules of 12 sides, radius 0.06 down
# by 0.78 a capsule to a tip of 0.0064, bending down. Writes the mesh and
# its truth (segments and radii, the ball's centre joined to each
# tentacle's base) as JSON.
#
#   python3 xtask/scripts/tentacles.py OUT.ply [ARMS=4] [SIDES=12]
#
# data/hard/tentacles.ply is its default, written as binary PLY by trimesh.
# Needs numpy, trimesh and manifold3d; not run by tests.
import json, sys
import manifold3d as m, numpy as np, trimesh

out = sys.argv[1]
arms = int(sys.argv[2]) if len(sys.argv) > 2 else 4
sides = int(sys.argv[3]) if len(sys.argv) > 3 else 12
ball = lambda r, c=(0, 0, 0), n=32: m.Manifold.sphere(r, n).translate(list(c))

def capsule(a, b, r):
    d = b - a; L = np.linalg.norm(d)
    z = d / L
    x = np.cross(z, [1, 0, 0] if abs(z[0]) < 0.9 else [0, 1, 0]); x /= np.linalg.norm(x)
    M = np.column_stack([x, np.cross(z, x), z, a])
    return m.Manifold.cylinder(L, r, r, sides).transform(M[:3, :4].tolist()) + ball(r, a, sides) + ball(r, b, sides)

parts, segments = [ball(0.3)], []
for k in range(arms):
    a = 2 * np.pi * k / arms
    p = np.array([0.25 * np.cos(a), 0.25 * np.sin(a), -0.1]); r = 0.06
    segments.append((np.zeros(3), p, 0.3, r))
    way = np.array([np.cos(a), np.sin(a), -0.4]); way /= np.linalg.norm(way)
    for _ in range(10):
        q = p + way * 0.09
        parts.append(capsule(p, q, r)); segments.append((p, q, r, r))
        p, r = q, r * 0.78
        way = way + np.array([0, 0, -0.08]); way /= np.linalg.norm(way)
mesh = m.Manifold.batch_boolean(parts, m.OpType.Add).to_mesh()
tm = trimesh.Trimesh(np.array(mesh.vert_properties)[:, :3], np.array(mesh.tri_verts))
tm.export(out)
pls, rads = [], []
for a, b, ra, rb in segments:
    n = max(2, int(np.linalg.norm(b - a) / 0.01) + 1)
    pls.append([list(a + (b - a) * k / (n - 1)) for k in range(n)])
    rads.append([ra + (rb - ra) * k / (n - 1) for k in range(n)])
truth = {'name': 'tentacles', 'components': 1, 'loops': 0, 'leaves': arms, 'junctions': 1, 'polylines': pls, 'radius': rads}
json.dump(truth, open(out.rsplit('.', 1)[0] + '.truth.json', 'w'))
print(out, len(tm.vertices), 'vertices, tips of radius %.4f' % (0.06 * 0.78 ** 9))
