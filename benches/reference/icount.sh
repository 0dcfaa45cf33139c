#!/usr/bin/env bash
# Instructions per workload for two checkouts, counted by callgrind (exact and repeatable
# whatever the machine's load, unlike wall time):
#   bash benches/reference/icount.sh OLD_CHECKOUT NEW_CHECKOUT
# Workloads: 20,000 Crank–Nicolson and 5,000 exponential steps of the paper's model X, and a
# 256-path × 200-step Monte Carlo run of it. Needs valgrind.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
for side in "$1" "$2"; do
  dir=$(cd "$side" && pwd)
  work=$(mktemp -d)
  cp -r "$here/icount/src" "$work/"
  sed "s|path = \"../../..\"|path = \"$dir\"|" "$here/icount/Cargo.toml" > "$work/Cargo.toml"
  (cd "$work" && CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$here/../../target/icount}" cargo build --release -q)
  bin="${CARGO_TARGET_DIR:-$here/../../target/icount}/release/icount"
  for w in "cn 20000" "exp 5000" "mc 200"; do
    set -- $w
    n=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" "$2" 2>&1 | awk '/Collected/ {print $NF}')
    echo "$dir $1 $2 $n"
  done
done
