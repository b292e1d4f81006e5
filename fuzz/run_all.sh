#!/bin/sh
# Run every target to 1 M executions (bounded in time), seeded from fuzz/corpus/<target>
# (copy tests/hostile/ files there first). Findings land in fuzz/artifacts/<target>/.
cd "$(dirname "$0")"
for t in ${TARGETS:-glb gltf_json obj baked plain draco}; do
  mkdir -p corpus/$t
  # A baked file holds its noise PNG: the reader's seeds are ~10 KiB.
  len=4096; [ "$t" = baked ] && len=32768
  # A Draco seed is a 2-10 KiB bufferView.
  [ "$t" = draco ] && len=16384
  RUSTC_BOOTSTRAP=1 cargo fuzz run -s none -a "$t" corpus/$t -- \
    -runs=${RUNS:-1000000} -max_len=$len -max_total_time=${MAX_TIME:-1200} -timeout=10 \
    -rss_limit_mb=2048 -print_final_stats=1 > "/tmp/fuzz-$t.log" 2>&1
  echo "$t: exit $?" >> /tmp/fuzz-summary.log
done
