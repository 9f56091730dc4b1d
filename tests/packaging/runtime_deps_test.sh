#!/usr/bin/env bash
# packaging.runtime_deps: the runtime package list of scripts/deps.txt (what
# the Dockerfile's runtime stage installs) covers every shared library that
# vantaged and vantage load.
#
#   runtime_deps_test.sh VANTAGED VANTAGE REPO_ROOT [--allow PACKAGE]...
#
# Meant for the Release/RelWithDebInfo build (what the image ships); not run
# in sanitizer builds (see tests/CMakeLists.txt).
#
# For every library ldd resolves for a binary, the owning package is found
# with dpkg -S (on the symlink-resolved path, trying the /usr-merged and
# unmerged spellings, since Debian 12's dpkg database still records many
# libraries under /lib while the files live under /usr/lib). Then:
#  - a library the binary links directly (an ELF NEEDED entry) must come from
#    a package named in the runtime list, or from the base image (below);
#  - a library it loads indirectly must come from a package that the runtime
#    list or the base image brings in through Depends/Pre-Depends (the closure
#    is computed from dpkg's database of this machine, so no network). apt
#    installs those with the runtime list, so they need not be listed.
# --allow adds a package to the base set (e.g. to try a build variant).
set -euo pipefail

# Packages that come with debian:bookworm-slim and that apt, dpkg and
# coreutils themselves need (glibc incl. the dynamic loader and libm, the
# C++ runtime, the GCC unwinder): always there, so not in the runtime list.
BASE_PACKAGES=(libc6 libstdc++6 libgcc-s1)

die() {
  echo "runtime_deps_test: $*" >&2
  exit 2
}
[ $# -ge 3 ] || die "usage: runtime_deps_test.sh VANTAGED VANTAGE REPO_ROOT [--allow PACKAGE]..."
binaries=("$1" "$2")
repo="$3"
shift 3
base=("${BASE_PACKAGES[@]}")
while [ $# -gt 0 ]; do
  case "$1" in
    --allow)
      [ $# -ge 2 ] || die "--allow needs a package"
      base+=("$2")
      shift 2
      ;;
    *) die "unknown argument '$1'" ;;
  esac
done
for tool in ldd objdump dpkg dpkg-query readlink; do
  command -v "$tool" >/dev/null || die "'$tool' not found"
done
for b in "${binaries[@]}"; do
  [ -x "$b" ] || die "not an executable: $b"
done

runtime_text="$("$repo/scripts/deps" runtime)" || die "scripts/deps runtime failed"
mapfile -t runtime <<<"$runtime_text"
if [ -z "${runtime[0]:-}" ]; then die "the runtime list is empty"; fi

declare -A in_list=() in_base=() covered=()
for p in "${runtime[@]}"; do in_list[$p]=1; done
for p in "${base[@]}"; do in_base[$p]=1; done

# Closure of runtime list + base over Depends/Pre-Depends of installed
# packages. Alternatives ("a | b") and virtual packages (Provides) count for
# every installed package that satisfies them.
while IFS= read -r p; do covered[$p]=1; done < <(
  dpkg-query -W -f='${db:Status-Abbrev}\t${Package}\t${Provides}\t${Pre-Depends}, ${Depends}\n' |
    awk -F'\t' -v roots="${runtime[*]} ${base[*]}" '
      function names(field, out,   n, i, parts) {
        # "a (>= 1), b:any | c" -> one entry per comma group, alternatives
        # separated by spaces, versions and arch qualifiers dropped.
        gsub(/\([^)]*\)/, "", field); gsub(/:[a-z0-9-]+/, "", field)
        gsub(/[ \t]/, "", field)
        n = split(field, parts, ",")
        for (i = 1; i <= n; i++) out[i] = parts[i]
        return n
      }
      substr($1, 2, 1) != "i" { next }
      {
        installed[$2] = 1; deps[$2] = $4
        n = names($3, prov)
        for (i = 1; i <= n; i++) if (prov[i] != "") providers[prov[i]] = providers[prov[i]] " " $2
        delete prov
      }
      END {
        n = split(roots, queue, " "); head = 1
        for (i = 1; i <= n; i++) seen[queue[i]] = 1
        while (head <= n) {
          p = queue[head++]
          if (!(p in installed)) continue
          print p
          g = names(deps[p], groups)
          for (i = 1; i <= g; i++) {
            a = split(groups[i], alts, "|")
            for (j = 1; j <= a; j++) {
              cand = alts[j] " " providers[alts[j]]
              c = split(cand, cs, " ")
              for (k = 1; k <= c; k++)
                if (cs[k] != "" && (cs[k] in installed) && !(cs[k] in seen)) {
                  seen[cs[k]] = 1; queue[++n] = cs[k]
                }
            }
          }
          delete groups
        }
      }'
)

toggle_usr() {
  case "$1" in
    /usr/*) echo "${1#/usr}" ;;
    *) echo "/usr$1" ;;
  esac
}

# Libraries per binary: ldd's "soname => /path" and bare "/path" lines.
declare -A lib_path=() needed=() candidates_of=()
declare -a order=()
all_candidates=()
status=0
for b in "${binaries[@]}"; do
  bn="$(basename "$b")"
  ldd_out="$(ldd "$b")" || die "ldd $b failed"
  while IFS= read -r line; do
    line="${line#"${line%%[![:space:]]*}"}"
    soname="" path=""
    if [[ "$line" == *" => not found"* ]]; then
      echo "FAIL: $bn: ldd cannot find ${line%% =>*} (not installed?)"
      status=1
      continue
    elif [[ "$line" =~ ^([^[:space:]]+)\ =\>\ (/[^[:space:]]+) ]]; then
      soname="${BASH_REMATCH[1]}" path="${BASH_REMATCH[2]}"
    elif [[ "$line" =~ ^(/[^[:space:]]+) ]]; then
      path="${BASH_REMATCH[1]}" soname="$(basename "$path")"
    else
      continue # linux-vdso.so.1 and the like: not a file
    fi
    lib_path["$bn|$soname"]="$path"
    order+=("$bn|$soname")
    if [ -z "${candidates_of[$path]:-}" ]; then
      resolved="$(readlink -f "$path")"
      c="$resolved $(toggle_usr "$resolved")"
      [ "$path" = "$resolved" ] || c="$c $path $(toggle_usr "$path")"
      candidates_of[$path]="$c"
      read -r -a cs <<<"$c"
      all_candidates+=("${cs[@]}")
    fi
  done <<<"$ldd_out"
  while read -r key value; do
    [ "$key" = NEEDED ] && needed["$bn|$value"]=1
  done < <(objdump -p "$b")
done

# One dpkg -S for every spelling of every path ("pkg[:arch][, pkg]: path").
declare -A owner=()
while IFS= read -r line; do
  [[ "$line" == diversion* ]] && continue
  pkgs="${line%%: /*}" file="/${line#*: /}"
  pkgs="$(sed -E 's/:[a-z0-9-]+//g; s/,//g' <<<"$pkgs")"
  owner[$file]="$pkgs"
done < <(dpkg -S "${all_candidates[@]}" 2>/dev/null || true)

declare -A used=() indirect_pkgs=()
n_indirect=0
for key in "${order[@]}"; do
  bn="${key%%|*}" soname="${key#*|}" path="${lib_path[$key]}"
  pkgs=""
  for c in ${candidates_of[$path]}; do
    if [ -n "${owner[$c]:-}" ]; then
      pkgs="${owner[$c]}"
      break
    fi
  done
  resolved="$(readlink -f "$path")"
  where="$soname ($resolved)"
  if [ -z "$pkgs" ]; then
    echo "FAIL: $bn loads $where, which belongs to no Debian package (dpkg -S finds none of: ${candidates_of[$path]})"
    status=1
    continue
  fi
  direct=""
  [ -n "${needed[$key]:-}" ] && direct=1
  ok=""
  for p in $pkgs; do
    used[$p]=1
    if [ -n "${in_list[$p]:-}" ] || [ -n "${in_base[$p]:-}" ]; then
      ok="listed"
    elif [ -z "$direct" ] && [ -n "${covered[$p]:-}" ] && [ -z "$ok" ]; then
      ok="dependency"
    fi
  done
  if [ -z "$direct" ]; then
    n_indirect=$((n_indirect + 1))
    for p in $pkgs; do indirect_pkgs[$p]=1; done
  fi
  if [ -n "$direct" ]; then
    if [ "$ok" = listed ]; then
      echo "ok: $bn links $where from $pkgs"
    else
      echo "FAIL: $bn links $where from package $pkgs, which is not in the runtime list:" \
        "add '$pkgs runtime' to scripts/deps.txt"
      status=1
    fi
  elif [ -z "$ok" ]; then
    echo "FAIL: $bn loads $where (indirectly) from package $pkgs, which neither the runtime" \
      "list nor its dependencies bring in: add '$pkgs runtime' to scripts/deps.txt"
    status=1
  fi
done

echo "indirect: $n_indirect more libraries, from:" \
  "$(printf '%s\n' "${!indirect_pkgs[@]}" | sort | tr '\n' ' ')"

unused=()
for p in "${runtime[@]}"; do
  [ -n "${used[$p]:-}" ] || unused+=("$p")
done
if [ ${#unused[@]} -gt 0 ]; then
  # Not a failure: data packages (proj-data) load no library.
  echo "note: runtime packages no loaded library comes from (data, or no longer needed?): ${unused[*]}"
fi

if [ $status -ne 0 ]; then
  echo "runtime_deps_test: FAILED: the runtime list of scripts/deps.txt misses packages (see FAIL lines)"
else
  echo "runtime_deps_test: passed: every library of ${binaries[*]##*/} comes from the runtime list (${#runtime[@]} packages), its dependencies or the base image (${base[*]})"
fi
exit $status
