"""Everyday CAD-like solids (furniture, tools, frames) as downloaded models
come: boxes and cylinders unioned (NAME.obj) and, for those of several parts,
the parts only concatenated, a soup (NAME_soup.obj). Prints each union's
vertex count, surface components and genus, which a skeleton should
match (but for a cavity, whose wall is a component of the same body).

    pip install manifold3d trimesh
    python3 xtask/scripts/cad_solids.py OUT_DIR
    for f in OUT_DIR/*.obj; do rbfskel skeleton $f -o ${f%.obj}.json -q; rbfskel eval $f ${f%.obj}.json; done

Not run by the tests (they need no Python): the measurements of
docs/TUNING.md "Triangles longer than their part is thick", "Parts that
only touch are one body" and "Loops of a solid its surface does not tell"
come from it.
"""
import manifold3d as m, trimesh, numpy as np, sys, os
out = sys.argv[1] if len(sys.argv) > 1 else '.'
B = lambda x,y,z, c=(0,0,0): m.Manifold.cube([x,y,z], center=True).translate(c)
C = lambda r,h, c=(0,0,0), n=24: m.Manifold.cylinder(h, r, r, n, center=True).translate(c)
def rotx(s, a): return s.rotate([a,0,0])
def roty(s, a): return s.rotate([0,a,0])
S = lambda r, c=(0,0,0), n=32: m.Manifold.sphere(r, n).translate(c)
def U(parts):
    r = parts[0]
    for p in parts[1:]: r = r + p
    return r
shapes = {}
legs = [B(0.08,0.08,0.8,(sx*0.9,sy*0.5,-0.44)) for sx in (-1,1) for sy in (-1,1)]
shapes['table'] = [B(2,1.2,0.08)] + legs
# round legs, each side one sliver from floor to top (data/hard/table_round_legs.obj)
shapes['table_round_legs'] = [B(1.6,1.0,0.06,(0,0,0.5))] + [C(0.04,1.0,(sx*0.7,sy*0.4,0.0)) for sx in (-1,1) for sy in (-1,1)]
seat = B(0.9,0.9,0.06)
cl = [B(0.06,0.06,0.8,(sx*0.4,sy*0.4,-0.43)) for sx in (-1,1) for sy in (-1,1)]
posts = [B(0.06,0.06,0.9,(sx*0.4,0.4,0.48)) for sx in (-1,1)]
shapes['chair'] = [seat] + cl + posts + [B(0.86,0.06,0.12,(0,0.4,0.9))]
shapes['stool'] = [C(0.5,0.08)] + [roty(C(0.04,0.9,n=12),0).translate([0.35*np.cos(a),0.35*np.sin(a),-0.47]) for a in np.arange(3)*2*np.pi/3]
mug = C(0.4,1.0,n=48) - C(0.34,1.0,(0,0,0.08),n=48)
handle = rotx(m.Manifold.revolve(m.CrossSection.circle(0.05,16).translate([0.25,0]),48),90).translate([0.45,0,0])
shapes['mug'] = [mug + (handle - C(0.39,1.2,n=48))]
shapes['dumbbell'] = [C(0.06,1.6,n=16).rotate([0,90,0]), C(0.3,0.15,(0,0,0)).rotate([0,90,0]).translate([0.7,0,0]), C(0.3,0.15).rotate([0,90,0]).translate([-0.7,0,0])]
shapes['ladder'] = [B(0.06,0.06,2.0,(sx*0.35,0,0)) for sx in (-1,1)] + [B(0.7,0.05,0.05,(0,0,z)) for z in np.linspace(-0.8,0.8,5)]
shapes['wheel'] = [m.Manifold.revolve(m.CrossSection.circle(0.06,16).translate([0.8,0]),64)] + [C(0.15,0.12)] + [B(0.8,0.05,0.05).translate([0.45,0,0]).rotate([0,0,a]) for a in np.arange(5)*72]
shapes['shelf'] = [B(0.04,0.4,1.6,(sx*0.6,0,0)) for sx in (-1,1)] + [B(1.24,0.4,0.04,(0,0,z)) for z in (-0.78,-0.26,0.26,0.78)]
shapes['H'] = [B(0.2,0.2,1.6,(-0.5,0,0)), B(0.2,0.2,1.6,(0.5,0,0)), B(1.0,0.2,0.2)]
shapes['tree'] = [C(0.08,1.2,(0,0,-0.4),n=12)] + [C(0.04,0.7,n=10).rotate([a,0,b]).translate([0,0,0.1+0.15*i]) for i,(a,b) in enumerate([(40,0),(40,120),(40,240),(30,60)])]
shapes['snowman'] = [S(0.5,(0,0,-0.5)), S(0.35,(0,0,0.25)), S(0.22,(0,0,0.75))]
shapes['spring'] = None
shapes['frame'] = [B(1.6,1.0,0.1) - B(1.4,0.8,0.2)]
shapes['plate3'] = [B(2.0,0.8,0.1) - C(0.2,0.3,(-0.6,0,0)) - C(0.2,0.3,(0,0,0)) - C(0.2,0.3,(0.6,0,0))]
shapes['hammer'] = [C(0.05,1.4,(0,0,-0.2),n=16), B(0.6,0.14,0.14,(0,0,0.55))]
shapes['lamp'] = [C(0.35,0.06,(0,0,-0.8)), C(0.03,1.4,(0,0,-0.1),n=10), m.Manifold.cylinder(0.35,0.4,0.15,32).translate([0,0,0.55])]
# helix tube
t = np.linspace(0,4*np.pi,400)
pts = np.c_[0.5*np.cos(t),0.5*np.sin(t),np.linspace(-0.8,0.8,len(t))]
sp = S(0.07,tuple(pts[0]),12)
for p in pts[::4][1:]:
    sp = sp + S(0.07,tuple(p),12)
shapes['spring'] = [sp]
# Parts as downloads have them beyond furniture (one solid each, no soup):
# a gear with and without its bore, three interlocked chain links (three
# bodies), a thin-walled pipe, three overlapping rings, a slab with two
# windows, a hollow box (a cavity), a bracket, a ball among 30 small cubes
# (31 bodies), two boxes touching along an edge.
def ring(R, r): return m.Manifold.revolve(m.CrossSection.circle(r, 16).translate([R, 0]), 64)
gear = C(0.6, 0.15, n=64)
for k in range(16):
    gear = gear + B(0.18, 0.1, 0.15).translate([0.66, 0, 0]).rotate([0, 0, 360 * k / 16])
shapes['gear'] = [gear]
shapes['gear_holed'] = [gear - C(0.15, 0.3)]
shapes['chain'] = [ring(0.3, 0.05) + ring(0.3, 0.05).rotate([90, 0, 0]).translate([0.45, 0, 0]) + ring(0.3, 0.05).translate([0.9, 0, 0])]
shapes['pipe'] = [C(0.3, 1.6, n=48) - C(0.27, 1.8, n=48)]
shapes['pretzel'] = [ring(0.35, 0.08) + ring(0.35, 0.08).translate([0.6, 0, 0]) + ring(0.35, 0.08).translate([1.2, 0, 0])]
shapes['letter_b'] = [B(0.8, 1.2, 0.2) - B(0.4, 0.35, 0.4, (0, 0.25, 0)) - B(0.4, 0.35, 0.4, (0, -0.25, 0))]
shapes['hollow_box'] = [B(1, 1, 1) - B(0.8, 0.8, 0.8)]
shapes['bracket'] = [B(1.2, 0.6, 0.1) + B(0.1, 0.6, 0.8, (0.55, 0, 0.35)) - C(0.12, 0.3, (-0.3, 0, 0)) - C(0.1, 0.3, (0.55, 0, 0.45))]
rng = np.random.default_rng(1)
debris = S(0.5, n=48)
for i in range(30):
    c = rng.uniform(-1, 1, 3)
    debris = debris + B(0.02, 0.02, 0.02, tuple(c / np.linalg.norm(c) * rng.uniform(0.7, 1.0)))
shapes['debris'] = [debris]
shapes['edge_touch'] = [B(0.5, 0.5, 0.5, (-0.25, 0, -0.25)) + B(0.5, 0.5, 0.5, (0.25, 0, 0.25))]
def mesh_of(parts):
    return [trimesh.Trimesh(p.to_mesh().vert_properties[:, :3], p.to_mesh().tri_verts) for p in parts]
for name, parts in shapes.items():
    u = U(parts)
    tm = trimesh.Trimesh(u.to_mesh().vert_properties[:,:3], u.to_mesh().tri_verts)
    tm.export(os.path.join(out, name + '.obj'))
    if len(parts) > 1:
        soup = trimesh.util.concatenate(mesh_of(parts))
        soup.export(os.path.join(out, name + '_soup.obj'))
    # Per surface component (a cavity's wall is one of its own, so the
    # hollow box shows 2 components for its 1 body).
    comps = tm.split(only_watertight=False)
    g = sum((2 - c.euler_number) // 2 for c in comps)
    print(f"{name}: {len(tm.vertices)} v, surface components {len(comps)}, genus {g}")
