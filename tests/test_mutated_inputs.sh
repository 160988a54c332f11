#!/usr/bin/env bash
# test_mutated_inputs.sh BIN_DIR WORK_DIR [COUNT]
# Mutated inputs (issue 19): COUNT zzuf-mutated copies of each file of a short simulated sequence
# (sequence.yaml, radar.csv, imu.csv, events.h5, groundtruth.csv) and of each file of its
# estimate; twist-estimate and twist-eval must exit 0 (read) or 1 (refused with a message),
# never on a signal, a sanitizer abort or a hang (60 s). Flip ratios cycle through 0.1%, 1% and
# 5% of the bits. COUNT defaults to $TWIST_MUTATIONS, else 20. Exit 77 (skip) without zzuf.
set -u
bin=$1
work=$2
count=${3:-${TWIST_MUTATIONS:-20}}
command -v zzuf > /dev/null || { echo "SKIP: zzuf is not installed (setup.sh installs it)"; exit 77; }
rm -rf "$work" && mkdir -p "$work"
"$bin/twist-gen" -q --scene room --profile flip --duration 0.3 --seed 2 --noise realistic --out "$work/seq" \
  > "$work/gen.log" 2>&1 || { cat "$work/gen.log"; exit 1; }
"$bin/twist-estimate" --seq "$work/seq" --out "$work/est" > "$work/est.log" 2>&1 || { cat "$work/est.log"; exit 1; }

ratios=(0.001 0.01 0.05)
runs=0 refused=0 bad=0
# run WHAT CMD...: one mutated run; 0 and 1 are fine, anything else is a failure.
run() {
  local what=$1
  shift
  timeout 60 "$@" > "$work/run.log" 2>&1
  local st=$?
  runs=$((runs + 1))
  if [ $st -eq 1 ]; then
    refused=$((refused + 1))
  elif [ $st -ne 0 ]; then
    bad=$((bad + 1))
    echo "FAIL: $what exited $st ($([ $st -eq 124 ] && echo 'timeout' || echo 'signal or abort'))"
    tail -5 "$work/run.log"
  fi
}
# mutate SRC_DIR FILE SEED DST_DIR: DST_DIR is SRC_DIR with FILE mutated.
mutate() {
  rm -rf "$4" && cp -r "$1" "$4"
  zzuf -s "$3" -r "${ratios[$(($3 % 3))]}" cat "$1/$2" > "$4/$2"
}

for f in sequence.yaml radar.csv imu.csv events.h5 groundtruth.csv; do
  for s in $(seq 1 "$count"); do
    mutate "$work/seq" "$f" "$s" "$work/m"
    run "twist-estimate, $f mutated (zzuf -s $s -r ${ratios[$((s % 3))]})" \
      "$bin/twist-estimate" --seq "$work/m" --out "$work/m_est"
    [ "$f" = groundtruth.csv ] && run "twist-eval, $f mutated (zzuf -s $s)" \
      "$bin/twist-eval" --seq "$work/m" --est "$work/est"
  done
done
for f in twist.csv front_linear.csv front_angular.csv trajectory_tum.txt; do
  for s in $(seq 1 "$count"); do
    mutate "$work/est" "$f" "$s" "$work/me"
    run "twist-eval, estimate $f mutated (zzuf -s $s -r ${ratios[$((s % 3))]})" \
      "$bin/twist-eval" --seq "$work/seq" --est "$work/me"
  done
done
echo "mutated runs: $runs, refused (exit 1): $refused, failures: $bad"
[ $bad -eq 0 ]
