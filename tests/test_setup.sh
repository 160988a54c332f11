#!/usr/bin/env bash
# setup.sh is complete: every file from outside the repository that the build read or linked,
# and every shared library that a run of the tools loaded, belongs to a Debian package that
# setup.sh installs or that its list pulls in (Depends and Pre-Depends, recursively, as
# `apt-get install --no-install-recommends` does), or to the minimal base system.
#
# A machine that has more installed than a fresh Debian 12 (every developer's and CI's) builds
# fine without the missing package, so the build alone cannot catch it; this check can.
#
#   tests/test_setup.sh SETUP_SH BUILD_DIR [-- PROBE_COMMAND...]
#
# What it looks at, in BUILD_DIR:
#   - CMakeCache.txt: the CMake config folders found (X_DIR) and the toolchain;
#   - the compiler's dependency files (*.o.d, or `ninja -t deps`): every header compiled;
#   - the include folders of every target (flags.make, or build.ninja);
#   - the link commands (link.txt, or build.ninja): every library linked by path;
#   - PROBE_COMMAND, run with LD_DEBUG=libs: every shared library it loaded, dlopen'd ones
#     included (Mesa's driver is dlopen'd by libEGL, so only a run shows it).
# Exit 0 when complete, 1 with one line per missing package (and the files that need it),
# 77 (skipped) on a system without dpkg.
set -euo pipefail

setup_sh=${1:?usage: test_setup.sh SETUP_SH BUILD_DIR [-- PROBE...]}
build=${2:?usage: test_setup.sh SETUP_SH BUILD_DIR [-- PROBE...]}
shift 2
[ "${1:-}" = "--" ] && shift
probe=("$@")

if ! command -v dpkg-query >/dev/null || ! command -v dpkg >/dev/null; then
  echo "test_setup: SKIPPED: not a Debian system (no dpkg), package completeness cannot be checked"
  exit 77
fi
[ -f "$build/CMakeCache.txt" ] || { echo "test_setup: $build/CMakeCache.txt: missing (configure first)" >&2; exit 1; }

tmp=$(mktemp -d)
trap '[ -n "${KEEP_TMP:-}" ] || rm -rf "$tmp"' EXIT
src_dir=$(sed -n 's/^CMAKE_HOME_DIRECTORY:INTERNAL=//p' "$build/CMakeCache.txt")
build_abs=$(cd "$build" && pwd)

# ---- 1. the packages setup.sh stands for: its list, closed under Depends / Pre-Depends -------
"$setup_sh" --list > "$tmp/list"
[ -s "$tmp/list" ] || { echo "test_setup: $setup_sh --list printed no package" >&2; exit 1; }

dpkg-query -W -f='${db:Status-Abbrev}\t${Package}\t${Provides}\t${Pre-Depends}, ${Depends}\t${Priority}\t${Essential}\n' \
  > "$tmp/status"

# A minimal root (debootstrap --variant=minbase) holds the Essential and Priority: required
# packages and apt. An alternative "a | b" follows the first one installed; a virtual name
# follows its first installed provider. Versions and ":any" qualifiers are ignored.
awk -F'\t' -v listfile="$tmp/list" '
  function clean(s) { gsub(/\([^)]*\)/, "", s); gsub(/:[a-z0-9]+/, "", s); gsub(/[ \t]/, "", s); return s }
  function resolve(name) {
    if (name in deps) return name
    if (name in provider) return provider[name]
    return ""
  }
  $1 ~ /^ii/ {
    pkg = $2; deps[pkg] = $4
    n = split($3, pv, ","); for (i = 1; i <= n; i++) { v = clean(pv[i]); if (v != "" && !(v in provider)) provider[v] = pkg }
    if ($5 == "required" || $6 == "yes" || pkg == "apt") base[pkg] = 1
  }
  END {
    q = 0
    while ((getline line < listfile) > 0) {
      p = resolve(clean(line))
      if (p == "") { print "NOTINSTALLED\t" line; continue }
      if (!(p in seen)) { seen[p] = 1; queue[q++] = p }
    }
    for (p in base) if (!(p in seen)) { seen[p] = 1; queue[q++] = p }
    for (h = 0; h < q; h++) {
      n = split(deps[queue[h]], group, ",")
      for (i = 1; i <= n; i++) {
        m = split(group[i], alt, "|")
        for (j = 1; j <= m; j++) {
          d = resolve(clean(alt[j]))
          if (d != "") { if (!(d in seen)) { seen[d] = 1; queue[q++] = d }; break }
        }
      }
    }
    for (p in seen) print "OK\t" p
  }' "$tmp/status" > "$tmp/closure"

if grep -q '^NOTINSTALLED' "$tmp/closure"; then
  echo "test_setup: packages in setup.sh's list that are not installed (run ./setup.sh):"
  sed -n 's/^NOTINSTALLED\t/  /p' "$tmp/closure"
  exit 1
fi
cut -f2 "$tmp/closure" | sort -u > "$tmp/allowed"

# ---- 2. the files from outside the repository that the build and a run used -----------------
{
  # CMakeCache: the config packages found (X_DIR) and the toolchain. Not every FindXXX result:
  # FindOpenGL also finds libGLU.so here, which nothing links, and a fresh machine without it
  # builds fine; what the build does use shows in the headers and the link lines below.
  sed -n -E -e 's/^[A-Za-z0-9_.+-]+_DIR:PATH=(\/.*)$/\1/p' \
    -e 's/^CMAKE_(C|CXX)_COMPILER(_AR|_RANLIB)?:FILEPATH=(\/.*)$/\3/p' \
    -e 's/^CMAKE_(MAKE_PROGRAM|LINKER|AR|RANLIB|STRIP):FILEPATH=(\/.*)$/\2/p' "$build/CMakeCache.txt"
  # headers: the compiler's dependency files
  if [ -f "$build/build.ninja" ] && command -v ninja >/dev/null; then
    ninja -C "$build" -t deps 2>/dev/null | sed -n -E 's/^ +(\/.*)$/\1/p'
  else
    find "$build" -name '*.o.d' -print0 | xargs -0 -r cat | tr ' \\' '\n\n' | grep '^/' || true
  fi
  # include folders: an imported target's folder must exist even when no header is read from it
  # (MuJoCo's config names /usr/include/libqhull_r, so CMake stops without libqhull-dev)
  { find "$build" -name flags.make -print0 | xargs -0 -r grep -h '_INCLUDES =' || true
    [ -f "$build/build.ninja" ] && grep -h '^ *INCLUDES =' "$build/build.ninja" || true; } |
    tr ' ' '\n' | sed -n -E 's/^(-I|-isystem)?(\/.+)$/\2/p'
  # libraries linked by path
  { find "$build" -name link.txt -print0 | xargs -0 -r cat; [ -f "$build/build.ninja" ] && cat "$build/build.ninja"; } \
    | tr ' ' '\n' | grep -E '^/[^ ]+\.(so[.0-9]*|a)$' || true
  # shared libraries a run loaded (dlopen included)
  if [ ${#probe[@]} -gt 0 ]; then
    LD_DEBUG=libs LD_DEBUG_OUTPUT="$tmp/lddebug" "${probe[@]}" > "$tmp/probe.log" 2>&1 ||
      { echo "test_setup: probe failed: ${probe[*]}" >&2; cat "$tmp/probe.log" >&2; exit 1; }
    cat "$tmp"/lddebug.* 2>/dev/null | sed -n -E 's/.*calling init: (\/[^ ]+).*/\1/p'
  fi
} | grep -v -e '-NOTFOUND$' | sort -u > "$tmp/used_raw"

: > "$tmp/used"
while IFS= read -r f; do
  [ -e "$f" ] || continue
  case "$f" in "$build_abs"/* | "$src_dir"/* | /tmp/* | /proc/* | /dev/*) continue ;; esac
  printf '%s\n' "$f" >> "$tmp/used"
done < "$tmp/used_raw"
[ -s "$tmp/used" ] || { echo "test_setup: found no file used by the build in $build (built?)" >&2; exit 1; }

# ---- 3. who owns them -----------------------------------------------------------------------
# dpkg's file lists name the paths it unpacked: try the literal path, then the one with
# symlinks resolved (alternatives such as /usr/bin/c++), then without /usr (/lib -> /usr/lib on
# merged-/usr systems). One grep over the lists is much faster than dpkg -S per file.
while IFS= read -r f; do
  r=$(readlink -f "$f")
  printf '%s\t%s\t1\n%s\t%s\t2\n%s\t%s\t3\n' "$f" "$f" "$f" "$r" "$f" "${r#/usr}"
done < "$tmp/used" > "$tmp/candidates"
cut -f2 "$tmp/candidates" | sort -u > "$tmp/candidate_paths"
find /var/lib/dpkg/info -name '*.list' -print0 |
  xargs -0 grep -H -x -F -f "$tmp/candidate_paths" 2>/dev/null |
  sed -E 's|^/var/lib/dpkg/info/([^:/]+)(:[a-z0-9]+)?\.list:|\1\t|' > "$tmp/pkg_of_path" || true
# the owners of the first candidate that has any: a -dev symlink is the -dev package's, even
# though the library it points to belongs to the runtime package
awk -F'\t' 'NR == FNR { owners[$2] = owners[$2] "," $1; next }
             ($2 in owners) && !($1 in done) { done[$1] = 1; print $1 "\t" owners[$2] }' \
  "$tmp/pkg_of_path" "$tmp/candidates" > "$tmp/owned"
cut -f1 "$tmp/owned" | sort -u > "$tmp/owned_paths"
comm -23 "$tmp/used" "$tmp/owned_paths" > "$tmp/unowned"

# ---- 4. every used file needs one owner in the closure ----------------------------------------
awk -F'\t' -v allowedfile="$tmp/allowed" '
  BEGIN { while ((getline p < allowedfile) > 0) ok[p] = 1 }
  { ownedby[$1] = ownedby[$1] "," $2 }
  END {
    for (f in ownedby) {
      n = split(ownedby[f], pk, ","); good = 0; first = ""
      for (i = 1; i <= n; i++) if (pk[i] != "") { if (first == "") first = pk[i]; if (pk[i] in ok) good = 1 }
      if (!good) print first "\t" f
    }
  }' "$tmp/owned" | sort > "$tmp/missing"

status=0
if [ -s "$tmp/missing" ]; then
  echo "test_setup: files used by the build or a run come from packages that setup.sh neither"
  echo "installs nor pulls in (a fresh Debian 12 lacks them): add the package to setup.sh"
  awk -F'\t' '{ files[$1] = files[$1] (files[$1] ? ", " : "") $2; cnt[$1]++ }
    END { for (p in files) { s = files[p]; if (cnt[p] > 3) { split(s, a, ", "); s = a[1] ", " a[2] ", " a[3] ", ... (" cnt[p] " files)" }
          print "  MISSING " p ": " s } }' "$tmp/missing" | sort
  status=1
fi
if [ -s "$tmp/unowned" ]; then
  echo "test_setup: files used by the build that no Debian package owns (installed by hand?):"
  sed 's/^/  UNOWNED /' "$tmp/unowned"
  status=1
fi
n_used=$(wc -l < "$tmp/used")
n_pk=$(cut -f2 "$tmp/owned" | tr ',' '\n' | sort -u | wc -l)
n_list=$(wc -l < "$tmp/list")
n_allowed=$(wc -l < "$tmp/allowed")
if [ $status -eq 0 ]; then
  echo "test_setup: complete: $n_used files from $n_pk packages, all within setup.sh's $n_list packages and their closure ($n_allowed packages)"
fi
exit $status
