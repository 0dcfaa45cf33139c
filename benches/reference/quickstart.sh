#!/usr/bin/env bash
# The README's two commands on a fresh clone, timed (docs/benchmarks.md, "Build time of the
# quickstart"). Usage: bash benches/reference/quickstart.sh [commit] [work-dir]
# Clones this repository at `commit` (default HEAD) into `work-dir` (default a new temporary
# directory) with an empty target directory, then runs and times
#   cargo run --profile test --example paper
#   cargo test --timings
# and prints the wall time of each (bash's $SECONDS) and the load average at the end.
set -uo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
commit=${1:-HEAD}
dir=${2:-$(mktemp -d)}
rm -rf "$dir/clone"
git clone -q "$repo" "$dir/clone" && cd "$dir/clone" && git checkout -q "$commit" || exit 1
export CARGO_TARGET_DIR=$dir/clone/target
s=$SECONDS
cargo run --profile test --example paper >"$dir/run.log" 2>&1
a=$((SECONDS - s))
s=$SECONDS
cargo test --timings >"$dir/test.log" 2>&1
rc=$?
b=$((SECONDS - s))
echo "$(git rev-parse --short HEAD): example $a s, cargo test $b s (exit $rc), both $((a + b)) s;" \
    "load $(cut -d' ' -f1-3 /proc/loadavg); logs in $dir"
exit $rc
