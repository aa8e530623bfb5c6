#!/usr/bin/env bash
# Whole-run timings of two source trees, interleaved (benchmarks/runtime.py in fresh processes):
# bash benchmarks/interleave_trees.sh OLD_TREE NEW_TREE, e.g. a git worktree of 1454d48 and main.
# CASES (";"-separated "PRESET N T_END REPS") and ROUNDS override the cases and the 3 rounds.

cd "$(dirname "$0")/.."
IFS=';' read -r -a cases <<< "${CASES:-control 21 10 5;control 100 3 3;cpg_feedback 21 10 5}"
for round in $(seq 1 "${ROUNDS:-3}"); do
  for tree in "$1" "$2"; do
    for c in "${cases[@]}"; do
      echo -n "round $round $(basename $tree): "
      # shellcheck disable=SC2086  # the case's words are the script's arguments
      PYTHONPATH=$tree/src python benchmarks/runtime.py $c 2>&1 | tail -1
    done
  done
done
