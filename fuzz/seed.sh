#!/usr/bin/env bash
# Seeds for the fuzz targets: a simulated push recorded as a log, imported into a library
# (needs the `exp` binary: cargo build --release -p exp-cli).
set -euo pipefail
cd "$(dirname "$0")/.."
exp=${EXP:-target/release/exp}
mkdir -p fuzz/corpus/load_library fuzz/corpus/ros2_cdr
tmp=$(mktemp -d)
for seed in 1 2 3; do
  "$exp" sim push --object chair --dir-deg $((seed * 20)) --duration 2 --seed "$seed" --record "$tmp/push$seed.mcap" --json > /dev/null
  "$exp" import "$tmp/push$seed.mcap" --out "fuzz/corpus/load_library/lib$seed.mcap" --replace > /dev/null
done
cp "$tmp/push1.mcap" fuzz/corpus/load_library/log1.mcap
# CDR payloads: a little-endian PoseStamped header, and an empty one.
printf '\x00\x01\x00\x00\x01\x00\x00\x00\x02\x00\x00\x00\x05\x00\x00\x00odom\x00\x00\x00\x00' > fuzz/corpus/ros2_cdr/pose_header
printf '\x00\x01\x00\x00' > fuzz/corpus/ros2_cdr/empty
rm -rf "$tmp"
