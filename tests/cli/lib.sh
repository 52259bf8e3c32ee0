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
# private_fontconfig DIR: later runs read fonts through a configuration of their own whose
# cache lives in DIR. Fontconfig started under `ulimit -n`, `-v` or `-f` can find no font in
# a folder it rescans and write that empty (or cut) result into the system's cache (as root:
# /var/cache/fontconfig); every later picture on the machine then lacks its font (seen:
# cli.byte_identical failing after cli.resources).
private_fontconfig() {
  mkdir -p "$1/fontconfig-cache"
  cat >"$1/fonts.conf" <<EOF
<?xml version="1.0"?>
<!DOCTYPE fontconfig SYSTEM "urn:fontconfig:fonts.dtd">
<fontconfig>
  <dir>/usr/share/fonts</dir>
  <cachedir>$1/fontconfig-cache</cachedir>
</fontconfig>
EOF
  export FONTCONFIG_FILE="$1/fonts.conf"
}
