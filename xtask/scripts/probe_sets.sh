#!/usr/bin/env bash
# The probe sets: every generated mesh set that docs/TUNING.md measures a
# rule on, written into one folder for `cargo xtask dataset`, so a change is
# judged on the same few hundred meshes before and after it:
#
#   bash xtask/scripts/probe_sets.sh OUT        # writes OUT/<set>/*.obj ...
#   cargo xtask dataset OUT -o RUN_A            # then the change, -o RUN_B
#   cargo xtask compare RUN_A RUN_B             # mesh by mesh
#
# Sets: the CAD-like solids and their soups, the
# wild meshes, the vessel trees, the low-poly solids and their subdivisions,
# curved sheets, tubes of slivers, limbs meeting a ball off its centre,
# the rough set and 40 random creatures (`cargo xtask shapes`), and the
# sample meshes of the pymeshlab wheel (real models: a scan with an open
# base, an airplane, a cow, a bone; downloaded from PyPI, skipped offline).
# Needs python3 with numpy, trimesh, shapely and manifold3d (pip install
# trimesh shapely manifold3d). Not run by the tests.
set -euo pipefail
out=${1:?usage: probe_sets.sh OUT}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
out=$(cd "$out" && pwd)
mkdir -p "$out"/{cad,wild,vessels,lowpoly,curved,slivers,limbs}
python3 "$here/cad_solids.py" "$out/cad" > /dev/null
(cd "$out/wild" && python3 "$here/wild_meshes.py" > /dev/null)
python3 "$here/vessel_trees.py" "$out/vessels" > /dev/null
python3 "$here/low_poly_solids.py" "$out/lowpoly" > /dev/null
python3 "$here/curved_sheets.py" "$out/curved" > /dev/null
python3 "$here/sliver_tubes.py" "$out/slivers" > /dev/null
python3 "$here/off_centre_limbs.py" "$out/limbs" > /dev/null
cd "$here/../.."
cargo xtask shapes --rough --vertices 4000 --out "$out/rough" > /dev/null
cargo xtask shapes --creatures 40 --vertices 4000 --out "$out/creatures" > /dev/null
# The wheel's test meshes, but the range map (an open sheet: exit 2 by design).
tmp=$(mktemp -d)
if pip download --quiet pymeshlab --no-deps --only-binary :all: -d "$tmp" 2> /dev/null; then
    mkdir -p "$out/pymeshlab"
    python3 - "$tmp" "$out/pymeshlab" <<'PY'
import sys, glob, zipfile, os
whl = glob.glob(os.path.join(sys.argv[1], '*.whl'))[0]
with zipfile.ZipFile(whl) as z:
    for n in z.namelist():
        b = os.path.basename(n)
        if '/sample_meshes/' in n and b.split('.')[-1] in ('obj', 'ply', 'off', 'stl') and not b.startswith('face'):
            with open(os.path.join(sys.argv[2], b), 'wb') as f:
                f.write(z.read(n))
PY
else
    echo "pymeshlab wheel not downloaded (offline?): that set is skipped" >&2
fi
rm -rf "$tmp"
find "$out" -type f \( -name '*.obj' -o -name '*.ply' -o -name '*.off' -o -name '*.stl' \) | wc -l
