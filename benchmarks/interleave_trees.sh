#!/usr/bin/env bash
# Whole-run timings of two source trees, interleaved (benchmarks/runtime.py in fresh processes):
# bash benchmarks/interleave_trees.sh OLD_TREE NEW_TREE, e.g. a git worktree of 1454d48 and main.

cd "$(dirname "$0")/.."
for round in 1 2 3; do
  for tree in "$1" "$2"; do
    for c in "control 21 10 5" "control 100 3 3" "cpg_feedback 21 10 5"; do
      echo -n "round $round $(basename $tree): "
      PYTHONPATH=$tree/src python benchmarks/runtime.py $c 2>&1 | tail -1
    done
  done
done
