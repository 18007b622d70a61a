#!/bin/sh
# Writes the two-CFS model of docs/model.md's figures into DIR (default ./two-cfs-model):
# a 4 x 5 x 3 m room (metres) with a south CFS window of two panes (a mullion between them,
# up +Z), a roof CFS window (up -Y: the up frads gives a window facing down, rfluxmtx u=0,-1,0,
# so that frads sees the CFS turned the same way), plain glazing on the west wall (Radiance `glass`),
# window polygons drawn facing OUT of the room (cfsrad finds the room side), a grid of 4
# desk sensors and a work-plane grid on the floor every 0.4 m (120 sensors): 124 sensors.
# The same room as tests/annual_model.rs, with a finer grid.
#
# CFS files, made here by the project's and the engine's own programs (nothing copied):
#   lumitop.xml   cfsrad synth --kind lumitop --sym 3 + btdf2radiance (EPFL 145 x 1297)
#   redirect.xml  cfsrad synth --kind redirect --sym 3 + btdf2radiance (EPFL 145 x 1297)
#   *_klems.xml   the same files sampled into LBNL/Klems Full by the engine's bsdf2klems
#                 (for tools that read Klems only: frads, dctimestep)
#
# Usage: examples/two-cfs/make.sh [DIR]   (CFSRAD=path/to/cfsrad, default ./target/release/cfsrad)
set -eu
DIR=${1:-two-cfs-model}
CFSRAD=${CFSRAD:-./target/release/cfsrad}
BTDF=${BTDF:-$(dirname "$CFSRAD")/btdf2radiance}
mkdir -p "$DIR"
DIR=$(cd "$DIR" && pwd)

cat > "$DIR/materials.rad" <<'R'
void plastic wall_mat
0
0
5 .6 .6 .6 0 0

void plastic floor_mat
0
0
5 .3 .3 .3 0 0

void plastic ceiling_mat
0
0
5 .8 .8 .8 0 0

void glass clear_glass
0
0
3 .85 .85 .85
R

# rect MOD NAME ox oy oz ax ay az bx by bz: the polygon o, o+a, o+a+b, o+b
rect() {
    awk -v m="$1" -v n="$2" -v ox="$3" -v oy="$4" -v oz="$5" -v ax="$6" -v ay="$7" -v az="$8" \
        -v bx="$9" -v by="${10}" -v bz="${11}" 'BEGIN {
        printf "%s polygon %s\n0\n0\n12\n", m, n
        printf "  %g %g %g\n", ox, oy, oz
        printf "  %g %g %g\n", ox+ax, oy+ay, oz+az
        printf "  %g %g %g\n", ox+ax+bx, oy+ay+by, oz+az+bz
        printf "  %g %g %g\n\n", ox+bx, oy+by, oz+bz }'
}

{
    # South wall (y = 0), holes x 1-1.95 and 2.05-3, z 1.2-2.4.
    rect wall_mat south_below 0 0 0    4 0 0     0 0 1.2
    rect wall_mat south_above 0 0 2.4  4 0 0     0 0 0.6
    rect wall_mat south_side0 0 0 1.2  1 0 0     0 0 1.2
    rect wall_mat south_side1 1.95 0 1.2  0.1 0 0  0 0 1.2
    rect wall_mat south_side_end 3 0 1.2  1 0 0  0 0 1.2
    # West wall (x = 0), hole y 1.5-3.5, z 1-2.
    rect wall_mat west_below 0 0 0     0 5 0     0 0 1
    rect wall_mat west_above 0 0 2     0 5 0     0 0 1
    rect wall_mat west_side0 0 0 1     0 1.5 0   0 0 1
    rect wall_mat west_side_end 0 3.5 1  0 1.5 0  0 0 1
    # Roof (z = 3), hole x 1.5-2.5, y 3-4.
    rect ceiling_mat roof_below 0 0 3  4 0 0     0 3 0
    rect ceiling_mat roof_above 0 4 3  4 0 0     0 1 0
    rect ceiling_mat roof_side0 0 3 3  1.5 0 0   0 1 0
    rect ceiling_mat roof_side_end 2.5 3 3  1.5 0 0  0 1 0
    rect wall_mat east 4 0 0   0 5 0   0 0 3
    rect wall_mat north 0 5 0  4 0 0   0 0 3
    rect floor_mat floor 0 0 0  4 0 0   0 5 0
} > "$DIR/room.rad"

{ rect void pane_a 1 0 1.2  0.95 0 0  0 0 1.2; rect void pane_b 2.05 0 1.2  0.95 0 0  0 0 1.2; } > "$DIR/south.rad"
rect void roof_pane 1.5 3 3  1 0 0  0 1 0 > "$DIR/roof.rad"
rect clear_glass west_glass 0 1.5 1  0 0 1  0 2 0 > "$DIR/west.rad"
rect void wp 0 0 0  4 0 0  0 5 0 > "$DIR/floor.rad"
printf '1 1.5 0.8 0 0 1\n2 1.5 0.8 0 0 1\n3 2.5 0.8 0 0 1\n2 3.5 0.8 0 0 1\n' > "$DIR/desks.pts"

# The CFS files. bsdf2klems runs wrapBSDF (the engine's bin first on PATH), which reads its
# template from the engine's lib (RAYPATH).
ENGINE=$("$CFSRAD" engine path)
RADBIN=$ENGINE/bin
PATH=$RADBIN:$PATH
RAYPATH=.:$ENGINE/lib
export PATH RAYPATH
for kind in lumitop redirect; do
    rm -rf "$DIR/iea21-$kind"
    "$CFSRAD" synth --kind "$kind" --sym 3 --out "$DIR/iea21-$kind" > /dev/null
    "$BTDF" -q -o "$DIR/$kind.xml" "$DIR/iea21-$kind"/*
    # bsdf2klems: the engine's Klems Full sampling of the same BSDF (-n: samples per patch).
    "$RADBIN/bsdf2klems" -n 2000 "$DIR/$kind.xml" > "$DIR/${kind}_klems.xml.tmp"
    mv "$DIR/${kind}_klems.xml.tmp" "$DIR/${kind}_klems.xml"
done

cat > "$DIR/cfsrad.toml" <<'T'
[model]
name = "two-cfs"
units = "m"
materials = ["materials.rad"]
scene = ["room.rad"]

[[window]]
name = "south"
file = "south.rad"
bsdf = "lumitop.xml"
up = "+Z"

[[window]]
name = "roof"
file = "roof.rad"
bsdf = "redirect.xml"
up = "-Y"

[[window]]
name = "west"
file = "west.rad"

[[grid]]
name = "desks"
file = "desks.pts"

[[grid]]
name = "floor"
surface = "floor.rad"
height = 0.8
spacing = 0.4
T
# A copy of the model with the Klems files: the same room as frads sees it.
sed -e 's/"lumitop.xml"/"lumitop_klems.xml"/' -e 's/"redirect.xml"/"redirect_klems.xml"/' \
    -e 's/name = "two-cfs"/name = "two-cfs-klems"/' "$DIR/cfsrad.toml" > "$DIR/cfsrad-klems.toml"
echo "$DIR/cfsrad.toml"
