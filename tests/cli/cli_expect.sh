#!/usr/bin/env bash
# cli_expect.sh EXIT_CODE OUTPUT_REGEX COMMAND...
# Runs COMMAND, passes when it exits with EXIT_CODE and its stdout+stderr match OUTPUT_REGEX
# (extended grep). Used by CTest for the command-line contract.
set -u
expected_exit=$1
pattern=$2
shift 2
output=$("$@" 2>&1)
code=$?
if [ "$code" -ne "$expected_exit" ]; then
  printf 'expected exit %s, got %s from: %s\n%s\n' "$expected_exit" "$code" "$*" "$output"
  exit 1
fi
if ! printf '%s' "$output" | grep -Eq -- "$pattern"; then
  printf 'output of %s does not match /%s/:\n%s\n' "$*" "$pattern" "$output"
  exit 1
fi
exit 0
