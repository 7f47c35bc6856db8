"""Wild meshes: the kinds downloaded models come as (one-quad sheets among solid parts,
parts inside a body, flipped and inside-out faces, duplicate and degenerate faces, far from
the origin, a 1:100 wire, a 1:40 disc, a trefoil tube, an open-bottomed noisy scan, unwelded
box panels). Used for stop 29 of issue 14 (docs/TUNING.md, "Open panels"). Usage:
    pip install trimesh manifold3d; cd DIR && python3 wild_meshes.py"""
import manifold3d as m, trimesh, numpy as np
rng = np.random.default_rng(7)
def tm(man):
    mm = man.to_mesh(); return trimesh.Trimesh(np.array(mm.vert_properties)[:, :3], np.array(mm.tri_verts))
B = lambda x,y,z, c=(0,0,0): m.Manifold.cube([x,y,z], center=True).translate(c)
C = lambda r,h, c=(0,0,0), n=32: m.Manifold.cylinder(h, r, r, n, center=True).translate(c)
def save(name, t): t.export(f'{name}.obj'); print(name, len(t.vertices), len(t.faces))
# 1. zero-thickness chair: seat and back as single quads, legs as open tubes
parts=[]
seat = trimesh.Trimesh([[-.5,-.5,0],[.5,-.5,0],[.5,.5,0],[-.5,.5,0]],[[0,1,2],[0,2,3]])
back = trimesh.Trimesh([[-.5,.5,0],[.5,.5,0],[.5,.5,.8],[-.5,.5,.8]],[[0,1,2],[0,2,3]])
parts += [seat, back]
for x in (-.45,.45):
  for y in (-.45,.45):
    c = trimesh.creation.cylinder(0.04, 0.8, sections=12); c.apply_translation([x,y,-.4])
    # drop caps: keep faces whose normal is horizontal
    keep = np.abs(c.face_normals[:,2])<0.5; c.update_faces(keep); c.remove_unreferenced_vertices()
    parts.append(c)
save('sheet_chair', trimesh.util.concatenate(parts))
# 2. closed car body with seats inside (interior parts)
body = tm(B(2,1,0.6)); seats=[tm(B(0.3,0.3,0.3,(x,0,0))) for x in (-.5,0,.5)]
save('interior_parts', trimesh.util.concatenate([body]+seats))
# 3. capsule with half its faces flipped
cap = trimesh.creation.capsule(1.5, 0.3, count=[24,24]); f = cap.faces.copy()
sel = rng.random(len(f))<0.5; f[sel] = f[sel][:, ::-1]
save('flipped_half', trimesh.Trimesh(cap.vertices, f, process=False))
# 4. inside-out torus
t = tm(m.Manifold.revolve(m.CrossSection.circle(0.25, 24).translate([0.8,0]), 64))
save('inside_out_torus', trimesh.Trimesh(t.vertices, t.faces[:, ::-1], process=False))
# 5. duplicate faces + degenerate triangles + unreferenced vertices on a capsule
cap = trimesh.creation.capsule(1.0, 0.3, count=[20,20]); v = np.vstack([cap.vertices, rng.random((50,3))])
f = np.vstack([cap.faces, cap.faces[:100], [[0,0,1],[2,2,2],[5,6,5]]])
save('dirty_capsule', trimesh.Trimesh(v, f, process=False))
# 6. far from origin: capsule at 1e6
cap = trimesh.creation.capsule(1.0, 0.3, count=[20,20]); cap.apply_translation([1e6, -2e6, 5e5])
save('far_capsule', cap)
# 7. very elongated wire 1:100 (genus 0), 8. thin disk 1:40
save('wire', trimesh.creation.cylinder(0.01, 2.0, sections=16))
save('thin_disk', trimesh.creation.cylinder(1.0, 0.05, sections=64))
# 9. big ball + tiny far rod
ball = trimesh.creation.icosphere(3, 1.0); rod = trimesh.creation.cylinder(0.01, 0.3, sections=8); rod.apply_translation([3,0,0])
save('ball_and_tiny_rod', trimesh.util.concatenate([ball, rod]))
# 10. knot-like helix tube over torus: a trefoil tube
tt = np.linspace(0, 2*np.pi, 200, endpoint=False)
path = np.c_[np.sin(tt)+2*np.sin(2*tt), np.cos(tt)-2*np.cos(2*tt), -np.sin(3*tt)]
# tube by sweeping circles
k=12; verts=[]; faces=[]
for i,p in enumerate(path):
    tng = path[(i+1)%200]-path[i-1]; tng/=np.linalg.norm(tng)
    a = np.cross(tng,[0,0,1.0]); a/=np.linalg.norm(a); b=np.cross(tng,a)
    for j in range(k):
        th=2*np.pi*j/k; verts.append(p+0.3*(np.cos(th)*a+np.sin(th)*b))
for i in range(200):
    for j in range(k):
        a0=i*k+j; a1=i*k+(j+1)%k; b0=((i+1)%200)*k+j; b1=((i+1)%200)*k+(j+1)%k
        faces += [[a0,b0,a1],[a1,b0,b1]]
save('trefoil', trimesh.Trimesh(verts, faces))
# 11. scan-like: noisy sphere-capped box with big holes (a 'bust' with open bottom)
bx = trimesh.creation.capsule(1.0, 0.5, count=[32,32]); bx=bx.subdivide()
keep = bx.triangles_center[:,2] > -0.7  # cut the bottom off: open at one end, big hole
bx.update_faces(keep); bx.remove_unreferenced_vertices()
bx.vertices += rng.normal(0, 0.003, bx.vertices.shape)
save('open_bottom', bx)
# 12. two overlapping spheres, soup and with a shared wall (non-manifold T)
s1 = trimesh.creation.icosphere(3, 0.5); s2 = trimesh.creation.icosphere(3, 0.5); s2.apply_translation([0.6,0,0])
save('two_balls_soup', trimesh.util.concatenate([s1,s2]))

# unwelded box panels, apart and overlapping
for name, eps in (('box_patches_gap', -0.002), ('box_patches_overlap', 0.01)):
  fs=[]
  for ax in range(3):
    for s in (-1,1):
      g = trimesh.creation.box([2,1,0.5]).subdivide().subdivide().subdivide()
      keep = g.face_normals[:,ax]*s > 0.9; g.update_faces(keep); g.remove_unreferenced_vertices()
      c = g.vertices.mean(0); v = g.vertices.copy()
      for k in range(3):
        if k!=ax: v[:,k] = c[k] + (v[:,k]-c[k])*(1+eps)
      fs.append(trimesh.Trimesh(v, g.faces, process=False))
  m = trimesh.util.concatenate(fs); m.export(f'{name}.obj'); print(name, len(m.vertices))
