#!/usr/bin/env bash
# `make test`: builds and runs every gtest, pytest and rostest through catkin, then prints one
# summary. Exits non-zero if any test failed or errored, or if no test ran at all.
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
ws="$root/ws"
results="$ws/build/test_results"
rm -rf "$results"
start=$(date +%s)
echo "make test: building and running gtest, pytest and rostest (log: ws/test.log)"
(cd "$ws" && catkin_make -j"$(nproc)" run_tests) > "$ws/test.log" 2>&1
rc=$?
grep -E '^\[ +(OK|FAILED) +\]|^(PASSED|FAILED|ERROR)|^\[ROSTEST\]|passed|failed' "$ws/test.log" \
  | grep -vE '^\[ROSTEST\]-+$' | tail -n 120
if [ $rc -ne 0 ]; then
  echo "catkin_make run_tests failed (exit $rc); last lines of ws/test.log:"
  tail -n 40 "$ws/test.log"
fi
"$root/.venv/bin/python" "$root/test/summarize_results.py" "$results" --seconds $(( $(date +%s) - start ))
summary=$?
[ $rc -eq 0 ] || exit $rc
exit $summary
