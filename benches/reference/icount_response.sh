#!/usr/bin/env bash
# Instructions added by the response statistics, counted by callgrind (exact and repeatable
# whatever the machine's load):
#   bash benches/reference/icount_response.sh [T_END]
# Workloads (the paper's vehicle, model X, high irregularity, 0..T_END s, default 2):
#   cov            Crank–Nicolson at 1 ms, observed every 10 ms (a plain observer)
#   rec_fixed      the same with the ReliabilityRecorder, two requests, fixed q
#   rec_frozen     ... frozen (quasi-stationary) q, interpolated within its default tolerance
#   rec_frozen_every ... frozen q analysed at every record (tolerance 0)
#   rec_envelope   ... non-stationary q from the pre-envelope covariance, max_step 1 ms
#   rec_envelope10 ... the same, max_step 10 ms
#   mc             Monte Carlo, 256 paths at 2 ms
#   mc_stats       the same with crossings, first passage, maxima and rainflow
# and the recorder workloads again without finish() (NOFINISH=1).
# Needs valgrind. Wall time, paired (no valgrind): `$CARGO_TARGET_DIR/release/icount_response
# wall ROUNDS T_END` times the plain propagation and the recorders once per round
# (`WORKS=cov,rec_fixed` picks the workloads); `... repeat WORK ROUNDS T_END` runs one
# workload ROUNDS times in one process, for a sampling profiler. `EVERY=K` records every K
# steps instead of every 10 (EVERY=100: every 0.1 s, as examples/reliability.rs records);
# `TIMEFIN=1` prints the wall time of each finish() (the end-of-run quadratures).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
t_end=${1:-2}
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$here/../../target/icount}"
work=$(mktemp -d)
cp -r "$here/icount_response/src" "$work/"
sed "s|path = \"../../..\"|path = \"$here/../..\"|" "$here/icount_response/Cargo.toml" > "$work/Cargo.toml"
(cd "$work" && cargo build --release -q)
bin="$CARGO_TARGET_DIR/release/icount_response"
for w in cov rec_fixed rec_frozen rec_frozen_every rec_envelope rec_envelope10 mc mc_stats; do
  n=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$w" "$t_end" 2>&1 | awk '/Collected/ {print $NF}')
  echo "$w $t_end $n"
done
# Recording only (NOFINISH: no end-of-run extremes and damage quadratures).
for w in rec_fixed rec_frozen rec_frozen_every rec_envelope rec_envelope10; do
  n=$(NOFINISH=1 valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$w" "$t_end" 2>&1 | awk '/Collected/ {print $NF}')
  echo "$w-record-only $t_end $n"
done
