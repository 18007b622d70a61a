#!/usr/bin/env bash
# The figures of docs/cluster.md: a study of 8 small units (the LESO office, one day of the
# synthetic year each, --quick, no check hours, sensors in blocks of 20: 6 stages a unit)
# run with 1 core, all cores and Slurm on a one-node cluster (start.sh); a façade study of
# 8 CFS variants on one day (one group of shared stages, 8 unit stages) against the same 8
# units one process each; and a plan of 16 empty stages for the scheduling overhead.
# Usage: tests/cluster/figures.sh OUTDIR  (cfsrad from target/release)
set -euo pipefail
out=$(mkdir -p "${1:?usage: figures.sh OUTDIR}" && cd "$1" && pwd)
here=$(cd "$(dirname "$0")" && pwd)
C=${CFSRAD:-$here/../../target/release/cfsrad}
cd "$out"
"$C" annual --write-synthetic-epw year.epw
ws=()
for m in 1 2 3 4 5 6 7 8; do
  # Day 21 of month m (EPW: 8 header lines, 24 rows a day).
  doy=$(python3 -c "import datetime; print(datetime.date(2001,$m,21).timetuple().tm_yday)")
  { head -n 8 year.epw; tail -n +9 year.epw | sed -n "$(( (doy-1)*24+1 )),$(( doy*24 ))p"; } > "m$m.epw"
  ws+=(--weather "m$m.epw")
done
small=(--quick --ab 3 --v-ab 4 --ad 1024 --sunny-checks 0 --overcast-checks 0 --sensor-block 20)
mkdir -p cluster
trap '"$here/stop.sh" "$out/cluster"' EXIT
export SLURM_CONF=$("$here/start.sh" "$out/cluster")
t() { local s=$(date +%s.%N); "$@" 2>>log.txt; python3 -c "print(f'{$(date +%s.%N)-$s:.1f}')"; }
echo "local, 1 core:    $(t "$C" annual "${ws[@]}" "${small[@]}" --plan one --executor local --jobs 1) s"
echo "local, $(nproc) cores:  $(t "$C" annual "${ws[@]}" "${small[@]}" --plan all --executor local) s"
echo "slurm, 1 node:    $(t "$C" annual "${ws[@]}" "${small[@]}" --plan slurm --executor slurm --poll 0.5) s"
for p in one all slurm; do "$C" plan show "$p" --json > "$p-costs.json"; done
# A façade study: 8 CFS variants (copies of the demo's sample under 8 names) on one day.
vs=()
for k in 1 2 3 4 5 6 7 8; do cp one/units/leso-m1-demo/scene/upper.xml "cfs$k.xml"; vs+=(--variant "cfs$k.xml"); done
echo "facade, 8 variants, staged, local 1 core: $(t "$C" annual --weather m3.epw "${vs[@]}" "${small[@]}" --plan facade --executor local --jobs 1) s"
"$C" plan show facade --json > facade-costs.json
s=$(date +%s.%N)
for k in 1 2 3 4 5 6 7 8; do "$C" annual --weather m3.epw --xml "cfs$k.xml" "${small[@]}" --out "apart$k" 2>>log.txt; done
echo "facade, 8 variants, 8 one-process runs: $(python3 -c "print(f'{$(date +%s.%N)-$s:.1f}')") s"

# 16 stages that do nothing: what running a stage costs by itself.
python3 - "$C" <<'PY'
import json, os, sys
for name in ("empty-local", "empty-slurm"):
    d = os.path.abspath(name); os.makedirs(d, exist_ok=True)
    st = [{"name": f"s{i}", "argv": [sys.argv[1], "stage", "run", d, f"s{i}"], "inputs": [], "outputs": [],
           "after": [], "chunks": 1, "cost": {"cpu_s": 1, "mem_mb": 50, "threads": 1},
           "work": {"kind": "command", "program": ["true"]}} for i in range(16)]
    json.dump({"format": "cfsrad-plan/1", "dir": d, "exe": sys.argv[1], "version": "0.1.0", "stages": st}, open(f"{d}/plan.json", "w"), indent=1)
PY
echo "16 empty stages, local: $(t "$C" plan run empty-local --executor local) s"
echo "16 empty stages, slurm: $(t "$C" plan run empty-slurm --executor slurm --poll 0.5) s"
