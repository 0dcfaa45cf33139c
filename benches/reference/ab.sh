#!/usr/bin/env bash
# Before/after comparison of the hot paths in one run: the same criterion benches of two
# checkouts, alternated round by round so both see the same machine load.
#   bash benches/reference/ab.sh OLD_CHECKOUT NEW_CHECKOUT [ROUNDS] > ab.log 2>&1
# Prints criterion's "time: [low mid high]" line for every bench id, tagged with the side.
set -euo pipefail
old=$(cd "$1" && pwd); new=$(cd "$2" && pwd); rounds=${3:-2}
# One target directory for both: the dependencies are built once.
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$new/target/ab}
quick="--warm-up-time 1 --measurement-time 4 --noplot"
uptime
for dir in "$old" "$new"; do (cd "$dir" && cargo bench --no-run -q 2>/dev/null); done
run() {
  local side=$1 dir=$2
  cd "$dir"
  {
    cargo bench -q --bench steppers -- $quick '^(cn_step|exp_step|mean_step)/6$'
    cargo bench -q --bench paper_run -- $quick
    cargo bench -q --bench monte_carlo -- $quick 'mc_path_steps'
  } 2>&1 | grep -E "time:|^[A-Za-z_]+/[^ ]+$|^[A-Za-z_]+/[^ ]+ +time:" | sed "s/^/$side /"
}
for r in $(seq "$rounds"); do
  echo "== round $r"
  run old "$old"
  run new "$new"
done
uptime
