#!/usr/bin/env bash
# test_kill.sh BIN_DIR WORK_DIR [KILLS]
# Atomic outputs (issue 19): twist-gen and twist-estimate are killed (SIGKILL) at KILLS random
# instants between 60% and 110% of a whole run's duration (where the files are written); every file they left under its final name must be
# byte-identical to the one of a complete run (and two complete runs give the same bytes).
# Files still named *.partial (and a sequence folder still named DIR.partial) are allowed:
# nothing under a final name is ever half written.
set -u
bin=$1
work=$2
kills=${3:-12}
RANDOM=19  # the same instants on every run
rm -rf "$work" && mkdir -p "$work"
gen=("$bin/twist-gen" -q --scene room --profile flip --duration 0.5 --seed 4 --noise realistic)

now_ms() { date +%s%3N; }
t0=$(now_ms)
"${gen[@]}" --out "$work/ref_seq" > /dev/null 2>&1 || { echo "reference twist-gen failed"; exit 1; }
gen_ms=$(($(now_ms) - t0))
t0=$(now_ms)
"$bin/twist-estimate" --seq "$work/ref_seq" --out "$work/ref_est" > /dev/null 2>&1 || { echo "reference twist-estimate failed"; exit 1; }
est_ms=$(($(now_ms) - t0))
echo "whole runs: twist-gen ${gen_ms} ms, twist-estimate ${est_ms} ms"
# Determinism first: a second whole run gives the same bytes.
"$bin/twist-estimate" --seq "$work/ref_seq" --out "$work/ref_est2" > /dev/null 2>&1 || { echo "second twist-estimate failed"; exit 1; }
diff -r "$work/ref_est" "$work/ref_est2" > /dev/null || { echo "FAIL: two runs of twist-estimate gave different bytes"; exit 1; }

bad=0 whole=0 partial=0
# check OUT REF: every file under OUT not named *.partial equals its twin under REF.
check() {
  local out=$1 ref=$2
  [ -e "$out" ] || return 0
  while IFS= read -r -d '' f; do
    case "$f" in *.partial | *.partial/*) partial=$((partial + 1)); continue ;; esac
    local rel=${f#"$out"/}
    if cmp -s "$f" "$ref/$rel"; then
      whole=$((whole + 1))
    else
      echo "FAIL: $f is not the complete run's file"
      bad=$((bad + 1))
    fi
  done < <(find "$out" -type f -print0)
}
seconds() { awk -v ms="$1" 'BEGIN { printf "%.3f", ms / 1000 }'; }
for k in $(seq 1 "$kills"); do
  d=$((gen_ms * 6 / 10 + RANDOM % (gen_ms / 2 + 1)))  # the last 40% and beyond: the writes
  "${gen[@]}" --out "$work/seq_$k" > /dev/null 2>&1 &
  pid=$!
  sleep "$(seconds "$d")"
  kill -KILL "$pid" 2> /dev/null
  wait "$pid" 2> /dev/null
  check "$work/seq_$k" "$work/ref_seq"
  d=$((est_ms * 6 / 10 + RANDOM % (est_ms / 2 + 1)))
  "$bin/twist-estimate" --seq "$work/ref_seq" --out "$work/est_$k" > /dev/null 2>&1 &
  pid=$!
  sleep "$(seconds "$d")"
  kill -KILL "$pid" 2> /dev/null
  wait "$pid" 2> /dev/null
  check "$work/est_$k" "$work/ref_est"
done
echo "after $kills kills of each tool: $whole whole files, $partial partial (temporary names), $bad half files"
[ $bad -eq 0 ]
