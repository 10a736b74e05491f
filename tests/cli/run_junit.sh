#!/usr/bin/env bash
# run_junit.sh SPARKSIM SOURCE_DIR WORK_DIR
# `sparksim run --junit FILE`: one test case per check; a passing scenario has no failure, a
# fault fails it with failures that carry the measured value and the limit, and the counts in
# the testsuites element add up.
source "$(dirname "$0")/lib.sh" "$@"
asset=(--asset "$src/assets/eav24/eav24.glb")
scenario="$src/scenarios/approach_120m.yaml"
"$sparksim" run "$scenario" --labels-only "${asset[@]}" --junit "$work/pass.xml" \
  --out "$work/pass" >/dev/null || fail "the scenario should pass"
"$sparksim" run "$scenario" --labels-only "${asset[@]}" --inject-fault keypoint-order \
  --junit "$work/fail.xml" --out "$work/fail" >/dev/null
[ $? -eq 1 ] || fail "the injected fault should fail the scenario (exit 1)"
checks=$(grep -c '^  ok \|^  FAIL\|^  -- ' <("$sparksim" run "$scenario" --labels-only "${asset[@]}" \
  --out "$work/again"))
for f in pass fail; do
  head -1 "$work/$f.xml" | grep -q '^<?xml version="1.0" encoding="UTF-8"?>$' || fail "$f: XML header"
  [ "$(grep -c '<testcase ' "$work/$f.xml")" -eq "$checks" ] || fail "$f: $checks checks expected"
  grep -q "<testsuites name=\"sparksim run\" tests=\"$checks\"" "$work/$f.xml" || fail "$f: totals"
  [ "$(grep -c '</testcase>' "$work/$f.xml")" -eq "$checks" ] || fail "$f: unclosed test cases"
done
grep -q '<failure' "$work/pass.xml" && fail "a passing run has failures"
failures=$(grep -c '<failure type="expectation" message="[^"]*: measured [^"]*, limit [<>&a-z;]*= ' \
  "$work/fail.xml")
[ "$failures" -ge 1 ] || fail "no failure with the measured value and the limit"
grep -q "failures=\"$failures\"" "$work/fail.xml" || fail "the failure count does not add up"
echo "run --junit: $checks test cases, $failures failures under the fault"
