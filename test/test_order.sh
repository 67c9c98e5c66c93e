#!/bin/sh
# test/test_order.sh: runs CMocka test programs with their tests in
# reverse order (test/cmocka-filter.c, preloaded, with
# VP_TEST_ORDER=reverse), one TAP result per program: each test must
# build and tear down its own state, so the order cannot matter.
#
#   VP_ORDER_TESTS  the programs (paths from the build directory); default
#                   test/test_stereo, the longest and the one with the
#                   most state per test.  "make check-order" passes all
#                   of them.
#   VP_TOP_SRCDIR, VP_TOP_BUILDDIR, VP_TEST_OUTDIR, CC: as "make check"
#                   sets them.
LC_ALL=C; export LC_ALL
here=$(cd "$(dirname "$0")" && pwd)
srcdir=${VP_TOP_SRCDIR:-$(cd "$here/.." && pwd)}
builddir=${VP_TOP_BUILDDIR:-$srcdir}
out=${VP_TEST_OUTDIR:-$builddir/test-output}
progs=${VP_ORDER_TESTS:-test/test_stereo}
CC=${CC:-cc}
n=0
for p in $progs; do n=$((n + 1)); done
echo "1..$((n + 1))"
mkdir -p "$out" || exit 99
so="$out/cmocka-filter.so"
if $CC -shared -fPIC -O1 -o "$so" "$srcdir/test/cmocka-filter.c" \
        >"$out/cmocka-filter.log" 2>&1; then
    echo "ok 1 - cmocka-filter.so built"
else
    echo "not ok 1 - cmocka-filter.so built"
    sed 's/^/# /' "$out/cmocka-filter.log"
    i=1
    for p in $progs; do
        i=$((i + 1))
        echo "not ok $i - $p in reverse order (no cmocka-filter.so)"
    done
    exit 0
fi
i=1
for p in $progs; do
    i=$((i + 1))
    log="$out/order-$(basename "$p").log"
    if [ ! -x "$builddir/$p" ]; then
        echo "not ok $i - $p in reverse order (not built)"
        continue
    fi
    # (a sanitizer build: the preloaded filter comes before the ASan
    # runtime, which ASan would otherwise refuse)
    if (cd "$builddir" && LD_PRELOAD="$so" VP_TEST_ORDER=reverse \
            ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}verify_asan_link_order=0" \
            "./$p") >"$log" 2>&1; then
        echo "ok $i - $p in reverse order ($(grep -c '^\[ RUN' "$log") tests)"
    else
        echo "not ok $i - $p in reverse order"
        grep -E '^\[  (FAILED|ERROR) |error:|Failure' "$log" | sed 's/^/# /'
    fi
done
exit 0
