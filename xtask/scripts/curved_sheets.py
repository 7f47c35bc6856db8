"""Curved sheets: parts of a pipe's wall, as a cupped ear, a bent board or a
shell segment give them, where a straight chord across the part leaves it
through a face long before its rim. Annular sectors (radii 0.5 to 0.55, or
to 0.62 for the thick one) extruded 2 long, spanning 90, 150 and 120
degrees, their edges split to 0.06 (about 58,000 vertices each). A user
expects one segment along the middle of the arc. Usage:

    pip install trimesh shapely
    python3 xtask/scripts/curved_sheets.py OUT_DIR

Not run by the tests: docs/TUNING.md "Not adopted: the way across a curved
sheet walked along it" measures on it.
"""
import sys, os, numpy as np, trimesh
from shapely.geometry import Polygon

out = sys.argv[1] if len(sys.argv) > 1 else '.'
os.makedirs(out, exist_ok=True)


def sector(r_in, r_out, span_deg, length, n_arc=40):
    a = np.radians(np.linspace(-span_deg / 2, span_deg / 2, n_arc))
    outline = [(r_out * np.cos(t), r_out * np.sin(t)) for t in a] + \
              [(r_in * np.cos(t), r_in * np.sin(t)) for t in a[::-1]]
    m = trimesh.creation.extrude_polygon(Polygon(outline), length)
    m.apply_translation([0, 0, -length / 2])
    return m


for name, span, thickness in [('cup90', 90, 0.05), ('cup150', 150, 0.05), ('cup120_thick', 120, 0.12)]:
    m = sector(0.5, 0.5 + thickness, span, 2.0).subdivide_to_size(0.06)
    m.export(os.path.join(out, name + '.obj'))
    print(name, len(m.vertices))
