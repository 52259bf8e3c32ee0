# Helpers of the CLI test scripts (sourced): count failures, report, check an exit code and
# the needles of a message.
failures=0
fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
}
ok() { echo "ok: $*"; }
# expect WHAT RC WANT_RC MSG NEEDLE...: the exit code and every needle in the message.
expect() {
  local what="$1" rc="$2" want="$3" msg="$4" n
  shift 4
  if [ "$rc" -ne "$want" ]; then
    fail "$what: exit $rc, expected $want; message: $msg"
    return
  fi
  for n in "$@"; do
    grep -qF -- "$n" <<<"$msg" || {
      fail "$what: the message lacks '$n': $msg"
      return
    }
  done
  ok "$what: exit $rc"
}
