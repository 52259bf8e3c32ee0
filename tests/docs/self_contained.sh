#!/usr/bin/env bash
# ctest driver (label docs): the repository stands on its own. No tracked file may cite the
# specification by a name other than docs/model.md, a folder beside the repository, an
# absolute path on a development machine, or an issue number (history belongs in commit
# messages). CHANGELOG.md and BENCHMARKS.md are records of the history and are not checked.
# Each offending line is printed as FILE:LINE: what is wrong: the line.
# Usage: self_contained.sh REPOSITORY_ROOT
set -uo pipefail

root=${1:?usage: self_contained.sh REPOSITORY_ROOT}
cd "$root" || { echo "self_contained.sh: cannot enter $root" >&2; exit 2; }

# The tracked files; a tree without git (an unpacked archive) is read whole, less .git and
# the build folders (generated files name the machine's paths).
list_files() {
  if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
    git ls-files -z
  else
    find . \( -path ./.git -o -path ./build \) -prune -o -type f -printf '%P\0'
  fi
}

files=()
while IFS= read -r -d '' f; do
  case "$f" in
    CHANGELOG.md | BENCHMARKS.md) continue ;;
  esac
  [ -f "$f" ] && files+=("$f")
done < <(list_files)
[ "${#files[@]}" -gt 0 ] || { echo "self_contained.sh: no files found under $root" >&2; exit 2; }

failed=0
# check DESCRIPTION PERL_REGEX: every matching line of a text file, named by file and line.
check() {
  local what=$1 regex=$2 hits
  hits=$(printf '%s\0' "${files[@]}" | xargs -0 grep -HnIP -- "$regex" 2>/dev/null)
  [ -z "$hits" ] && return 0
  failed=1
  while IFS= read -r hit; do
    # FILE:LINE:TEXT -> FILE:LINE: what: TEXT
    local file=${hit%%:*} rest=${hit#*:}
    local line=${rest%%:*} text=${rest#*:}
    echo "$file:$line: $what: $text"
  done <<<"$hits"
}

check "cites the specification outside docs/model.md" '(?<!docs/)MODEL\.md'
check "points to a folder beside the repository" '\.\./shared'
check "names an absolute path on a development machine" '(?<![\w.~/-])/(work|home)/'
check "cites an issue number" '[Ii]ssues? #?[0-9]+|\(#[0-9]+\)|[Ii]ssue items? [0-9]+'

if [ "$failed" != 0 ]; then
  echo "self_contained.sh: FAILED: cite docs/model.md by section, name paths inside the" \
    "repository, and say what a thing is instead of its issue number" >&2
  exit 1
fi
echo "self_contained.sh: ${#files[@]} files checked, none points outside the repository"
