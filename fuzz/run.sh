#!/usr/bin/env bash
# Runs each cargo-fuzz target for a fixed time, seeded from tests/bad and tests/data, and
# prints executions and time per target. Not part of CI.
#
#   fuzz/run.sh SECONDS [TARGET ...]      (targets: iea21_reader bsdf_xml mkillum_options)
#
# Needs cargo-fuzz (`cargo install cargo-fuzz`) and a nightly toolchain; without nightly it
# sets RUSTC_BOOTSTRAP=1 so that stable rustc accepts the -Z flags cargo-fuzz passes.
# New inputs accumulate in fuzz/corpus/TARGET; crashes land in fuzz/artifacts/TARGET.
set -uo pipefail
cd "$(dirname "$0")"
secs=${1:-60}
shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(iea21_reader bsdf_xml mkillum_options)

if rustup toolchain list 2>/dev/null | grep -q '^nightly'; then
  tc=(+nightly)
else
  tc=()
  export RUSTC_BOOTSTRAP=1
fi
python3 seeds.py || exit 1
# Debug assertions on (overflow checks), no sanitizer: the code is safe Rust, so what we
# look for is panics, hangs and runaway memory, and executions per second count.
flags=(--sanitizer none --debug-assertions)
cargo "${tc[@]}" fuzz build "${flags[@]}" || exit 1

status=0
summary=()
for t in "${targets[@]}"; do
  mkdir -p "corpus/$t" "logs"
  log="logs/$t.log"
  start=$(date +%s.%N)
  cargo "${tc[@]}" fuzz run "${flags[@]}" "$t" "corpus/$t" "seeds/$t" -- \
    -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
    -print_final_stats=1 >"$log" 2>&1
  rc=$?
  end=$(date +%s.%N)
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  units=$(ls "corpus/$t" | wc -l)
  wall=$(python3 -c "print(f'{$end - $start:.0f}')")
  if [ $rc -ne 0 ]; then
    status=1
    summary+=("$t: FAILED (exit $rc) after ${execs:-?} executions, ${wall} s; see fuzz/$log and fuzz/artifacts/$t")
  else
    summary+=("$t: ${execs:-?} executions in ${secs} s of fuzzing (${wall} s wall with start-up), corpus ${units} inputs, no crash")
  fi
done
printf '%s\n' "${summary[@]}"
exit $status
