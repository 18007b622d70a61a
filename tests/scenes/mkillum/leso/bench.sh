#!/bin/sh
# Benchmark (not a test): the paper's LESO office at noon on the equinox (scene-leso.md
# choices), synthetic Lumitop (labelled synthetic: cfsrad synth --kind lumitop).
# Work-plane illuminance at 15 points (0.8 m), reference = the BSDF material with many
# ambient divisions; then mkillum + rtrace and the BSDF material at lower settings:
# time and RMS error against the reference. The BSDF material gets one ambient bounce more
# than the mkillum scene: light through it needs one bounce to arrive at all, whereas the
# mkillum light source lights the room directly. Interreflections matter (white ceiling,
# light walls): -ab 7 / -ab 6.
# Usage: bench.sh BIN_DIR (with cfsrad, btdf2radiance, mkillum); RAYPATH must hold the engine lib.
set -e
BIN=$1
W=$(mktemp -d); cd "$W"; HERE=$(dirname "$0")
cp "$OLDPWD/$HERE"/room.rad "$OLDPWD/$HERE"/upper.rad "$OLDPWD/$HERE"/bsdf_window.rad . 2>/dev/null || cp "$HERE"/room.rad "$HERE"/upper.rad "$HERE"/bsdf_window.rad .
"$BIN"/cfsrad synth --kind lumitop --out data >/dev/null
"$BIN"/btdf2radiance -o lumi.xml data/*.txt >/dev/null 2>&1
for x in 0.6 1.7 2.8; do for y in 0.5 1.5 2.5 3.5 4.5; do echo "$x $y 0.8 0 0 1"; done; done > pts.txt
oconv -f room.rad bsdf_window.rad > mat.oct
oconv -f room.rad upper.rad > scene.oct
t() { /usr/bin/time -f %e -o time.txt "$@"; cat time.txt; }
rms() { paste "$1" ref.txt | awk '{d=($1-$2)/$2; s+=d*d; n++} END{printf "%.4f", sqrt(s/n)}'; }
lum() { awk '{print 179*(0.265*$1+0.670*$2+0.065*$3)}'; }
printf 'reference (BSDF material, -ab 7 -ad 16384 -aa 0) time: '
t sh -c 'rtrace -h -I -ab 7 -ad 16384 -as 0 -aa 0 -lw 1e-7 mat.oct < pts.txt > ref.raw'
lum < ref.raw > ref.txt
echo "reference lux: $(tr '\n' ' ' < ref.txt)"
for ad in 256 1024 4096; do
  printf 'BSDF material -ab 7 -ad %s: ' $ad
  tm=$(t sh -c "rtrace -h -I -ab 7 -ad $ad -as 0 -aa 0 -lw 1e-6 mat.oct < pts.txt > m.raw")
  lum < m.raw > m.txt; echo "time $tm s, rms error $(rms m.txt)"
done
for s in 500 2000; do
  sed "s/s=2000/s=$s/" upper.rad > u.rad
  rm -f illum*.dat cfsrad_*.cal
  tm1=$(t sh -c "$BIN/mkillum -u- -ab 1 -ad 512 -as 0 -aa 0 scene.oct < u.rad > lit.rad")
  oconv -f room.rad lit.rad > lit.oct
  for ad in 256 1024 4096; do
    tm2=$(t sh -c "rtrace -h -I -ab 6 -ad $ad -as 0 -aa 0 -lw 1e-6 lit.oct < pts.txt > k.raw")
    lum < k.raw > k.txt; echo "mkillum s=$s ($tm1 s) + rtrace -ab 6 -ad $ad ($tm2 s): rms error $(rms k.txt)"
  done
done
rm -rf "$W"
