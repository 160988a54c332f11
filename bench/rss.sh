#!/usr/bin/env bash
# bench/rss.sh [OUT] [SHORT_S] [LONG_S]: peak resident memory (GNU time's maximum RSS) of
# twist-gen and twist-estimate on a SHORT_S and a LONG_S second sequence (room, lissajous,
# realistic noise, events and radar), and the growth from one to the other. Flat memory
# (issue 19) is a growth below 20% from 6 s to 60 s.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${TWIST_BIN:-$root/build/bin}"
out="${1:-$root/out/rss}"
short=${2:-6}
long=${3:-60}
mkdir -p "$out"
rss() {  # rss LOG CMD...: runs CMD, prints its peak RSS in MB
  local log=$1
  shift
  /usr/bin/time -f "%M" -o "$log.rss" "$@" > "$log" 2>&1
  awk '{ printf "%.1f", $1 / 1024 }' "$log.rss"
}
printf '| tool | %s s | %s s | growth |\n|---|---|---|---|\n' "$short" "$long"
declare -A gen est
for d in "$short" "$long"; do
  gen[$d]=$(rss "$out/gen_$d.log" "$bin/twist-gen" -q --scene room --profile lissajous --duration "$d" --seed 1 \
    --noise realistic --out "$out/seq_$d")
  est[$d]=$(rss "$out/est_$d.log" "$bin/twist-estimate" -q --seq "$out/seq_$d" --out "$out/est_$d")
done
growth() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%+.0f%%", 100 * (b - a) / a }'; }
printf '| twist-gen | %s MB | %s MB | %s |\n' "${gen[$short]}" "${gen[$long]}" "$(growth "${gen[$short]}" "${gen[$long]}")"
printf '| twist-estimate | %s MB | %s MB | %s |\n' "${est[$short]}" "${est[$long]}" "$(growth "${est[$short]}" "${est[$long]}")"
