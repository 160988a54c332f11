#!/usr/bin/env bash
# A simulated room sequence -> bag -> sequence: python3-rosbag finds the standard types and every
# event and detection (check_bag.py); the sequence back gives twist-estimate's outputs byte for byte.
# Usage: roundtrip.sh BIN_DIR WORK_DIR PYTHON SCRIPT_DIR
set -u
bin=$1; work=$2; py=$3; here=$4
rm -rf "$work" && mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }
"$bin/twist-gen" -q --scene room --profile lissajous --duration 0.3 --seed 1 --noise realistic --out "$work/seq" \
  || fail "twist-gen exit $?"
"$bin/twist-convert" --from "$work/seq" --to "$work/seq.bag" || fail "sequence -> bag: exit $?"
PYTHONPATH="$here" "$py" -B "$here/check_bag.py" "$work/seq" "$work/seq.bag" || fail "check_bag.py"
"$bin/twist-convert" --from "$work/seq.bag" --to "$work/back" > "$work/back.log" || fail "bag -> sequence: exit $?"
grep -q "sequence.yaml from the bag" "$work/back.log" || fail "expected sequence.yaml from the bag: $(cat "$work/back.log")"
cmp "$work/seq/sequence.yaml" "$work/back/sequence.yaml" || fail "sequence.yaml differs"
cmp "$work/seq/radar.csv" "$work/back/radar.csv" || fail "radar.csv differs"
cmp "$work/seq/imu.csv" "$work/back/imu.csv" || fail "imu.csv differs"
printf 'pipeline: {progress: false}\n' > "$work/quiet.yaml"
for s in seq back; do
  "$bin/twist-estimate" --seq "$work/$s" --out "$work/est-$s" --config "$work/quiet.yaml" > "$work/est-$s.log" \
    || fail "twist-estimate on $s: exit $?"
done
n=0
for f in "$work"/est-seq/*; do
  cmp "$f" "$work/est-back/$(basename "$f")" || fail "$(basename "$f") differs after the round trip"
  n=$((n + 1))
done
[ -s "$work/est-seq/twist.csv" ] && [ -s "$work/est-seq/front_angular.csv" ] && [ -s "$work/est-seq/front_linear.csv" ] \
  || fail "the estimate lacks twist.csv or a front_*.csv"
# the converter refuses to overwrite
"$bin/twist-convert" --from "$work/seq" --to "$work/seq.bag" 2> "$work/r.err"; rc=$?
[ $rc -eq 1 ] && grep -q "already exists" "$work/r.err" || fail "overwrite: exit $rc: $(cat "$work/r.err")"
echo "ok: $n estimate files identical ($(wc -l < "$work/est-seq/twist.csv") twist.csv rows)"
rm -rf "$work"
