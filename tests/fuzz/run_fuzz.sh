#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# A short, bounded, deterministic libFuzzer run (ctest): FUZZ_TARGET SEED_WRITER WORKDIR.
# Exit 77 (ctest: skipped) only when the fuzz target could not be built: no clang++.
fuzz=$1 seeds=$2 dir=$3
if [ ! -x "$fuzz" ]; then
  echo "skipped: $fuzz not built (clang++ missing, or a sanitizer build of the main tree)"
  exit 77
fi
rm -rf "$dir/corpus" && mkdir -p "$dir/corpus" || exit 1
"$seeds" "$dir/corpus" || exit 1
# -malloc_limit_mb: one allocation above 64 MB is a finding (hostile length fields).
exec "$fuzz" -runs=20000 -seed=1 -max_len=16384 -malloc_limit_mb=64 -rss_limit_mb=1024 -artifact_prefix="$dir/" "$dir/corpus"
