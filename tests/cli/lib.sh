# shared by the CLI test scripts (sourced): expect RC PATTERN -- command...
# runs the command, fails the script (fail=1) unless it exits RC and its output contains PATTERN
expect() {
  local rc=$1 pat=$2; shift 3
  out=$("$@" 2>&1); got=$?
  if [ "$got" -ne "$rc" ] || ! grep -qF -- "$pat" <<<"$out"; then
    echo "FAIL: $* -> rc $got (want $rc), output: $out (want: $pat)"; fail=1
  fi
}
