# Shared by the benchmark scripts (source it): a scratch folder removed at exit, optional
# busy processes (SHARED=1: one per core, a machine shared with another job; SHARED=core0:
# one pinned to core 0, a rank whose core is shared), and the median of numbers on stdin.
work=$(mktemp -d)
busy=()
cleanup() {
  for p in "${busy[@]}"; do kill "$p" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
case "${SHARED:-0}" in
  1)
    for _ in $(seq "$(nproc)"); do
      (while :; do :; done) &
      busy+=($!)
    done
    ;;
  core0)
    taskset -c 0 bash -c 'while :; do :; done' &
    busy+=($!)
    ;;
esac
median() { sort -g | awk '{v[NR]=$1} END {print (NR % 2) ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2}'; }
# A markdown table's header line and its separator (the first column left, the rest right).
table_header() { printf '%s\n|%s\n' "$1" "$(sed 's/[^|]*|/---:|/g; s/^---:|/---|/' <<<"${1#|}")"; }
