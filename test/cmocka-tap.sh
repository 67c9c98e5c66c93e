#!/bin/sh
# test/cmocka-tap.sh: run one CMocka test binary (optionally under a command
# such as valgrind: "cmocka-tap.sh valgrind -q ./test/test_x") with TAP
# output for automake's tap-driver.sh.
#
# CMocka 1.1.5 prints a skipped test as "not ok N # SKIP name", which
# automake's tap-driver counts as a FAIL: rewrite it to "ok N # SKIP".
#
# CMocka exits with the number of failed tests.  When that equals the number
# of "not ok" lines, the failures are already counted from the TAP lines and
# the wrapper exits 0 (so each failure is counted once, not also as an
# ERROR).  Any other status (a crash, valgrind's --error-exitcode) is kept.
CMOCKA_MESSAGE_OUTPUT=TAP
export CMOCKA_MESSAGE_OUTPUT
out=$(mktemp "${TMPDIR:-/tmp}/cmocka-tap.XXXXXX") || exit 99
"$@" >"$out"
rc=$?
sed -e 's/^not ok \([0-9][0-9]*\) # SKIP/ok \1 # SKIP/' "$out" >"$out.tap"
cat "$out.tap"
nfail=$(grep -c '^not ok [0-9]' "$out.tap")
rm -f "$out" "$out.tap"
if test "$rc" -ne 0 && test "$rc" -eq "$nfail"; then
    exit 0
fi
exit $rc
