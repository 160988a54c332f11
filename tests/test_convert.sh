#!/usr/bin/env bash
# twist-convert as a user runs it (README "Automotive radars"): the shared nuScenes scene to a
# sequence, twist-estimate with the vehicle preset, twist-eval; then the refusals (exit 1, the
# problem named). Skips (77) when the shared data are absent.
# Usage: test_convert.sh BIN_DIR WORK_DIR SHARED_DATA_DIR
set -u
bin=$1; work=$2; data=$3/nuscenes-scene0061-5radars
if [ ! -d "$data" ]; then echo "skip: $data is absent"; exit 77; fi
rm -rf "$work" && mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }

"$bin/twist-convert" --from "$data" --to "$work/seq" > "$work/convert.log" || fail "twist-convert exit $?"
grep -q "5 radars" "$work/convert.log" || fail "expected 5 radars: $(cat "$work/convert.log")"
for f in sequence.yaml radar.csv groundtruth.csv imu.csv; do [ -s "$work/seq/$f" ] || fail "no $f"; done
grep -q doppler "$work/seq/sequence.yaml" && fail "the ARS408's Doppler noise must stay unstated"
printf 'preset: vehicle\npipeline: {progress: false}\n' > "$work/vehicle.yaml"
"$bin/twist-estimate" --seq "$work/seq" --out "$work/est" --config "$work/vehicle.yaml" > "$work/estimate.log" 2> "$work/estimate.err" \
  || fail "twist-estimate exit $?: $(cat "$work/estimate.err")"
grep -q "Doppler noise unstated, found" "$work/estimate.log" || fail "the summary should say what noise it found"
grep -q "gyro samples fused" "$work/estimate.log" || fail "the summary should say the IMU's gyro was fused"
grep -q "warning: imu: nothing but the gyro measures wx, wy" "$work/estimate.err" \
  || fail "expected the gyro-only warning on roll and pitch rates: $(cat "$work/estimate.err")"
# Without the IMU: radar only, and the lever arms cannot give roll and pitch rates.
printf 'preset: vehicle\npipeline: {progress: false, use_imu: false}\n' > "$work/vehicle_noimu.yaml"
"$bin/twist-estimate" --seq "$work/seq" --out "$work/est_noimu" --config "$work/vehicle_noimu.yaml" > "$work/estimate_noimu.log" \
  2> "$work/estimate_noimu.err" || fail "twist-estimate (no IMU) exit $?: $(cat "$work/estimate_noimu.err")"
grep -q "warning: radar only: the radars' lever arms do not determine wx, wy" "$work/estimate_noimu.err" \
  || fail "expected the radar-only warning: $(cat "$work/estimate_noimu.err")"
for f in front_linear.csv twist.csv trajectory_tum.txt; do [ -s "$work/est/$f" ] || fail "no $f"; done
"$bin/twist-eval" --seq "$work/seq" --est "$work/est" > "$work/eval.log" || fail "twist-eval exit $?"

# Refusals: an existing output, a folder of another layout, a bad flag list, a broken scan.
expect_refusal() {  # expect_refusal WHAT MESSAGE cmd...
  local what=$1 msg=$2; shift 2
  "$@" > "$work/r.out" 2> "$work/r.err"
  local rc=$?
  [ $rc -eq 1 ] || fail "$what: exit $rc, expected 1"
  grep -q "$msg" "$work/r.err" || fail "$what: expected '$msg' in: $(cat "$work/r.err")"
}
expect_refusal "existing output" "already exists" "$bin/twist-convert" --from "$data" --to "$work/seq"
expect_refusal "other layout" "not a layout twist-convert knows" "$bin/twist-convert" --from "$work/est" --to "$work/x"
expect_refusal "bad flag list" "'three' is not an integer" "$bin/twist-convert" --from "$data" --to "$work/y" --ambig-states 3,three
mkdir -p "$work/broken/radar"
cp -r "$data/radar/front" "$work/broken/radar/" && cp "$data/radar/front_calib_extrinsic.csv" "$work/broken/radar/"
printf 'x,y\n1,2\n' > "$work/broken/radar/front/7.csv"
expect_refusal "broken scan" "front/7.csv:1: no column 'vx'" "$bin/twist-convert" --from "$work/broken" --to "$work/z"
[ -e "$work/z" ] || [ -e "$work/z.partial" ] && fail "a refused conversion left a folder"
echo "ok"
