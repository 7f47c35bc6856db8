"""Low-poly solids as CAD exports and game assets give them, each also
subdivided (NAME_fine: every triangle split until no edge is longer than a
tenth of the solid's diagonal), so a run shows whether the same solid gives
the same skeleton at any tessellation. Boxes of every aspect (a cube, square
and flat bars, slabs, a thin plate), an 8-sided cylinder squat and tall, a
cone, a triangular prism, an icosahedron and a tetrahedron, in trimesh's own
triangulation (the order a downloaded box's faces come in). Usage:

    pip install trimesh
    python3 xtask/scripts/low_poly_solids.py OUT_DIR

Not run by the tests (they need no Python): docs/TUNING.md "Flat parts'
maxima to the middle of their width" measures on it.
"""
import sys, os, numpy as np, trimesh
out = sys.argv[1] if len(sys.argv) > 1 else '.'
os.makedirs(out, exist_ok=True)
shapes = {
    'cube': trimesh.creation.box([1, 1, 1]),
    'bar_square': trimesh.creation.box([2, 1, 1]),
    'bar_square_long': trimesh.creation.box([4, 1, 1]),
    'bar_flat': trimesh.creation.box([2, 1, 0.5]),
    'bar_flat_long': trimesh.creation.box([3, 1, 0.5]),
    'bar_thin': trimesh.creation.box([3, 0.6, 0.15]),
    'slab': trimesh.creation.box([2, 1.5, 0.3]),
    'plate_square': trimesh.creation.box([2, 2, 0.2]),
    'cyl8_squat': trimesh.creation.cylinder(0.5, 1.0, sections=8),
    'cyl8_tall': trimesh.creation.cylinder(0.3, 2.0, sections=8),
    'disc8': trimesh.creation.cylinder(1.0, 0.25, sections=8),
    'cone8': trimesh.creation.cone(0.5, 1.5, sections=8),
    'icosahedron': trimesh.creation.icosahedron(),
    'tetrahedron': trimesh.Trimesh([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]],
                                   [[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]]),
}
# A triangular prism 2.5 long: the convex hull of its six corners.
corners = [(x, y, z) for z in (0, 2.5) for (x, y) in ((0, 0), (1, 0), (0.5, 0.8))]
shapes['prism'] = trimesh.convex.convex_hull(np.array(corners, float))
for name, t in shapes.items():
    t.export(os.path.join(out, f'{name}.obj'))
    fine = t.copy()
    v, f = trimesh.remesh.subdivide_to_size(fine.vertices, fine.faces, 0.1 * t.scale)
    fine = trimesh.Trimesh(v, f)
    fine.export(os.path.join(out, f'{name}_fine.obj'))
    print(name, len(t.vertices), len(fine.vertices))
