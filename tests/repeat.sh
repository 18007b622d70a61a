#!/usr/bin/env bash
# Runs the stochastic test targets N times, seconds apart, and prints the spread of every
# figure they print (the tests print what they assert on). Under -u- each spread must
# be 0. Usage: tests/repeat.sh [N] [TARGET...]   (issue 11; not run by CI: ~3 min a round)
set -euo pipefail
cd "$(dirname "$0")/.."
n="${1:-20}"; shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(bench_quick demo_quick mkillum_physics bsdf_physics convert_physics engine)
out="${REPEAT_OUT:-$(mktemp -d)}"; mkdir -p "$out"
declare -A bin
while IFS= read -r line; do
  t=$(sed -n 's/.*"name":"\([a-z_]*\)","src_path":"[^"]*tests\/[a-z_]*\.rs".*"executable":"\([^"]*\)".*/\1 \2/p' <<<"$line")
  [ -n "$t" ] && bin[${t%% *}]=${t#* }
done < <(cargo test --no-run --message-format=json 2>/dev/null)
# (Do not rebuild this checkout while the loop runs: the tests call its binaries.)
for i in $(seq 1 "$n"); do
  for t in "${targets[@]}"; do
    "${bin[$t]}" --nocapture --test-threads 1 >"$out/$t.$i.log" 2>&1 || { echo "run $i: $t FAILED (see $out/$t.$i.log)"; }
    # every printed line with a number is a figure; the harness's own lines are not
    sed -e 's/^test [a-z_0-9:]* \.\.\. //' "$out/$t.$i.log" \
      | grep -E '[0-9]' | grep -vE '^(running [0-9]+ tests?|test result:|ok$)|finished in' >"$out/$t.$i.fig" || true
  done
  echo "round $i done $(date +%T)"
  sleep 2
done
python3 - "$out" "$n" "${targets[@]}" <<'PY'
import sys, re, collections
out, n, targets = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
num = re.compile(r'-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?')
for t in targets:
    runs = []
    for i in range(1, n + 1):
        try: runs.append(open(f"{out}/{t}.{i}.fig").read().splitlines())
        except FileNotFoundError: runs.append([])
    keys = collections.OrderedDict()
    for r in runs:
        seen = collections.Counter()
        for line in r:
            key = num.sub('#', line)
            seen[key] += 1
            keys.setdefault((key, seen[key]), []).append([float(x) for x in num.findall(line)])
    print(f"{t}: {len(keys)} figure lines over {n} runs")
    for key, vals in keys.items():
        cols = list(zip(*vals))
        spread = max((max(c) - min(c)) / max(abs(max(c)), abs(min(c)), 1e-300) for c in cols) if cols else 0.0
        print(f"  {len(vals):3d} runs  rel. spread {spread:.2e}  {key[0][:120]}")
PY
echo "logs in $out"
