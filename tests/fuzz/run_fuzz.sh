#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# A short, bounded, deterministic libFuzzer run (ctest): FUZZ_TARGET WORKDIR SEED...
# Each SEED is a seed writer (an executable, run with the corpus directory), a directory whose
# files are copied in, or one file. A regressions/ directory that does not exist yet (no crash
# ever found for the target) is skipped; every other missing seed is an error. libFuzzer runs
# every corpus file once before it mutates, so each past crash input is replayed on every run.
# FUZZ_RUNS (default 20000) executions. Exit 77 (ctest: skipped) only when the fuzz target
# could not be built: no clang++.
fuzz=$1 dir=$2
shift 2
if [ ! -x "$fuzz" ]; then
  echo "skipped: $fuzz not built (clang++ missing, or a sanitizer build of the main tree)"
  exit 77
fi
rm -rf "$dir/corpus" && mkdir -p "$dir/corpus" || exit 1
for s in "$@"; do
  if [ -d "$s" ]; then
    cp "$s"/* "$dir/corpus/" 2>/dev/null || [ -z "$(ls -A "$s")" ] || exit 1
  elif [ -f "$s" ] && [ -x "$s" ]; then
    "$s" "$dir/corpus" || exit 1
  elif [ -f "$s" ]; then
    cp "$s" "$dir/corpus/" || exit 1
  elif [ "$(basename "$(dirname "$s")")" != regressions ]; then
    echo "run_fuzz.sh: seed $s does not exist" >&2
    exit 1
  fi
done
# -malloc_limit_mb: one allocation above 64 MB is a finding (hostile length fields).
exec "$fuzz" -runs="${FUZZ_RUNS:-20000}" -seed=1 -max_len=16384 -malloc_limit_mb=64 -rss_limit_mb=1024 \
  -artifact_prefix="$dir/" "$dir/corpus"
