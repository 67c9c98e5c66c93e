#!/bin/sh
# test/fuzz/build.sh: build the libFuzzer targets (clang, with
# AddressSanitizer and UndefinedBehaviorSanitizer), linking src/*.c
# directly, and optionally run them or remake the seed corpus.
#
#   test/fuzz/build.sh                  build into $OUT
#   test/fuzz/build.sh run [SECONDS]    build, then run every target for
#                                       SECONDS (default 120) on a copy of
#                                       the seed corpus
#   test/fuzz/build.sh corpus           remake test/corpus/ (mkcorpus)
#
# Environment: CC (default clang-14, else clang), OUT (default
# ${TMPDIR:-/tmp}/volpack-fuzz), VOLPACK_SHARED (for the brainsmall-derived seeds).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/../.." && pwd)
out=${OUT:-${TMPDIR:-/tmp}/volpack-fuzz}
if [ -z "${CC:-}" ]; then
    if command -v clang-14 >/dev/null 2>&1; then CC=clang-14; else CC=clang; fi
fi
mkdir -p "$out"
# the library sources
srcs=$(ls "$top"/src/*.c)
flags="-g -O1 -std=gnu11 -ffp-contract=off -fno-omit-frame-pointer \
 -I$top/include -I$top/src"
san="-fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined"

link() {
    # $1 output, rest: sources and flags
    o=$1; shift
    $CC $flags "$@" $srcs -lm -lpthread -o "$o"
}

targets="fuzz_rv fuzz_cv fuzz_vpc fuzz_oct fuzz_den fuzz_render"
for t in $targets; do
    case $t in
    # the examples' .den reader
    fuzz_den) link "$out/$t" $san -I"$top/examples" "$here/$t.c" \
                  "$top/examples/phantom.c" ;;
    *) link "$out/$t" $san "$here/$t.c" ;;
    esac
done
echo "build.sh: built $targets in $out"

case "${1:-}" in
corpus)
    link "$out/mkcorpus" -fsanitize=address,undefined "$here/mkcorpus.c"
    shared=${VOLPACK_SHARED:-$top/../shared}
    rm -rf "$top/test/corpus"
    mkdir -p "$top/test/corpus"
    "$out/mkcorpus" "$top/test/corpus" "$shared/reference/volpack-files"
    ;;
run)
    secs=${2:-120}
    for t in $targets; do
        case $t in
        fuzz_rv) pat='*.rv' ;; fuzz_cv) pat='*.cv' ;;
        fuzz_vpc) pat='*.vpc' ;; fuzz_oct) pat='*.oct' ;;
        fuzz_den) pat='*.den' ;; *) pat='*.rnd' ;;
        esac
        work="$out/corpus-$t"
        mkdir -p "$work"
        find "$top/test/corpus" -name "$pat" -exec cp {} "$work/" \;
        (cd "$out" && ASAN_OPTIONS=detect_leaks=1 "./$t" -max_total_time="$secs" \
            -rss_limit_mb=4096 -timeout=20 -print_final_stats=1 \
            "$work" >"$out/$t.log" 2>&1) || echo "build.sh: $t stopped: see $out/$t.log" >&2
        grep -E 'stat::number_of_executed_units|ERROR|SUMMARY' "$out/$t.log" || :
    done
    ;;
"") ;;
*) echo "usage: $0 [run [SECONDS] | corpus]" >&2; exit 2 ;;
esac
