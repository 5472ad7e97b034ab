#!/usr/bin/env bash
# Usage: corpus_is_generated.sh GENERATOR CORPUS_DIR. Every seed that coevo_fuzz_corpus
# writes is committed in CORPUS_DIR with the same bytes (the committed corpus may hold more:
# inputs kept from fuzzing).
set -u
generator=$1 corpus=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$generator" "$work" || { echo "FAIL coevo_fuzz_corpus exited $?"; exit 1; }
failures=0 seeds=0
while IFS= read -r -d '' seed; do
  name=${seed#"$work"/}
  seeds=$((seeds + 1))
  if ! cmp -s "$seed" "$corpus/$name"; then
    echo "FAIL $name: not committed as generated (run: coevo_fuzz_corpus tests/fuzz/corpus)"
    failures=$((failures + 1))
  fi
done < <(find "$work" -type f -print0)
echo "$seeds seeds, $failures not as committed"
[ "$seeds" -gt 0 ] && [ "$failures" -eq 0 ]
