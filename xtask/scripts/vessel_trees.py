# Branching tube trees as vessel and neuron meshes come: manifold3d unions of
# 16-sided cylinders (sides single triangles from joint to joint) with balls
# at the joints, and each tree's truth (its segments and radii) as JSON.
#
#   python3 xtask/scripts/vessel_trees.py DIR [SEED]
#
# writes vessel5 (5 forks, 32 tips), vessel6_thin (6 forks, tips of radius
# 0.005), neuron (a soma with five 3-fork dendrites) and vessel_loop (genus
# 1) as OBJ. data/hard/vessel_tree.ply is vessel5 of seed 1, written as binary
# PLY by trimesh. Needs numpy, trimesh and manifold3d; not run by tests.
import numpy as np, manifold3d as m3, trimesh, sys, os
rng = np.random.default_rng(int(sys.argv[2]) if len(sys.argv) > 2 else 1)
out = sys.argv[1]
SEG = 16

TRUTH = []
def tube(a, b, r):
    TRUTH.append((np.asarray(a, float), np.asarray(b, float), r))
    a = np.asarray(a, float); b = np.asarray(b, float)
    d = b - a; L = np.linalg.norm(d)
    c = m3.Manifold.cylinder(L, r, r, SEG)
    z = d / L
    x = np.cross(z, [1, 0, 0] if abs(z[0]) < 0.9 else [0, 1, 0]); x /= np.linalg.norm(x)
    y = np.cross(z, x)
    M = np.column_stack([x, y, z, a])
    return c.transform(M[:3, :4].tolist())

def ball(p, r):
    return m3.Manifold.sphere(r, SEG).translate(list(p))

def perp(v):
    p = np.cross(v, rng.normal(size=3)); return p / np.linalg.norm(p)

def tree(p, d, r, L, depth, parts, ends, ratio=0.794, angle=0.6, pn=None):
    q = p + d * L
    parts.append(tube(p, q, r)); parts.append(ball(q, r))
    if depth == 0:
        ends.append(q); return
    if pn is None:
        pn = perp(d)
    # children in the plane across pn, the next generation's plane turned by 90 degrees
    side = np.cross(pn, d); side /= np.linalg.norm(side)
    for s in (1, -1):
        a = angle * (0.85 + 0.3 * rng.random())
        nd = np.cos(a) * d + s * np.sin(a) * side
        nd /= np.linalg.norm(nd)
        npn = np.cross(nd, pn); npn /= np.linalg.norm(npn)
        tree(q, nd, r * ratio, L * 0.8, depth - 1, parts, ends, ratio, angle, npn)

def save(name, parts, leaves, note, loops=0):
    global TRUTH
    import json
    pls, rads = [], []
    for a, b, r in TRUTH:
        n = max(2, int(np.linalg.norm(b - a) / 0.01) + 1)
        pls.append([list(a + (b - a) * k / (n - 1)) for k in range(n)]); rads.append([r] * n)
    json.dump({'name': name, 'components': 1, 'loops': loops, 'leaves': leaves, 'junctions': 0, 'polylines': pls, 'radius': rads}, open(os.path.join(out, name + '.truth.json'), 'w'))
    TRUTH = []
    u = m3.Manifold.batch_boolean(parts, m3.OpType.Add)
    mm = u.to_mesh()
    t = trimesh.Trimesh(mm.vert_properties[:, :3], mm.tri_verts)
    t.export(os.path.join(out, name + '.obj'))
    if name == 'vessel5':
        t.export(os.path.join(out, name + '.ply'), encoding='binary')
    print(name, 'genus', (2 - t.euler_number) // 2, len(t.vertices), 'verts, expect leaves', leaves, note, 'watertight', t.is_watertight)

# vessel: 5 generations, 32 terminals + root end
parts, ends = [], []
tree(np.array([0, 0, -1.0]), np.array([0, 0, 1.0]), 0.05, 0.5, 5, parts, ends)
save('vessel5', parts, len(ends) + 1, 'root r 0.05, tip r %.4f' % (0.05 * 0.794**5))
# thin vessel: tips at r 0.05*0.7^6
parts, ends = [], []
tree(np.array([0, 0, -1.0]), np.array([0, 0, 1.0]), 0.04, 0.5, 6, parts, ends, ratio=0.7)
save('vessel6_thin', parts, len(ends) + 1, 'tip r %.4f' % (0.04 * 0.7**6))
# neuron: soma + 5 dendrites of 3 levels
TRUTH = []; parts, ends = [ball([0, 0, 0], 0.12)], []
for k in range(5):
    d = rng.normal(size=3); d /= np.linalg.norm(d)
    tree(d * 0.1, d, 0.02, 0.35, 3, parts, ends, ratio=0.75, angle=0.5)
save('neuron', parts, len(ends), 'dendrite tips r %.4f' % (0.02 * 0.75**3))
# vessel with an anastomosis: two branches joined by a bridge -> genus 1
parts, ends = [], []
a = np.array([0, 0, -1.0]); b = np.array([0, 0, 0.0])
parts += [tube(a, b, 0.05), ball(b, 0.05)]
l = np.array([-0.5, 0, 0.8]); r = np.array([0.5, 0, 0.8])
parts += [tube(b, l, 0.04), ball(l, 0.04), tube(b, r, 0.04), ball(r, 0.04)]
parts += [tube(l, r, 0.03)]
parts += [tube(l, l + [-0.3, 0, 0.4], 0.03), ball(l + [-0.3, 0, 0.4], 0.03), tube(r, r + [0.3, 0, 0.4], 0.03), ball(r + [0.3, 0, 0.4], 0.03)]
save('vessel_loop', parts, 3, 'genus 1', loops=1)
