#!/bin/sh
# test/fuzz/build.sh: build the libFuzzer targets (clang, with
# AddressSanitizer and UndefinedBehaviorSanitizer), linking src/*.c
# directly, and optionally run them or remake the seed corpus.
#
#   test/fuzz/build.sh                  build into $OUT
#   test/fuzz/build.sh run [SECONDS [TARGET...]]
#                                       build, then run every target (or
#                                       the ones named) for SECONDS
#                                       (default 120) on a copy of its
#                                       seeds
#   test/fuzz/build.sh corpus           remake test/corpus/ (mkcorpus)
#   test/fuzz/build.sh seeds            remake the image and PGM seeds
#                                       (test/corpus/img-*.img, pgm-*.pgm)
#   test/fuzz/build.sh ci [SECONDS]     build, then run every target for
#                                       SECONDS (default 30) with a fixed
#                                       seed, JOBS at a time, and print one
#                                       line per target, "PASS: fuzz_x" or
#                                       "FAIL: fuzz_x" (a crash, a leak, a
#                                       timeout or a broken invariant or
#                                       oracle; the input is kept in $OUT);
#                                       exits 1 if any failed
#
# The library's sources are compiled once into $OUT/obj (JOBS at a time)
# and linked into every target.
#
# Environment: CC (default clang-14, else clang), CXX (default clang++-14,
# else clang++; fuzz_image only), OUT (default ${TMPDIR:-/tmp}/volpack-fuzz),
# JOBS (default 2), SEED (the libFuzzer seed of "ci", default 1),
# VP_TEST_DATA (for the brainsmall-derived seeds: the test data folder
# that "make check" makes, default ./test-data of the working directory,
# whose volpack-files/ test/mkref made with the original VolPack).
# fuzz_image needs OpenImageIO (pkg-config OpenImageIO); without it it is
# left out.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/../.." && pwd)
out=${OUT:-${TMPDIR:-/tmp}/volpack-fuzz}
if [ -z "${CC:-}" ]; then
    if command -v clang-14 >/dev/null 2>&1; then CC=clang-14; else CC=clang; fi
fi
if [ -z "${CXX:-}" ]; then
    if command -v clang++-14 >/dev/null 2>&1; then CXX=clang++-14; else CXX=clang++; fi
fi
jobs=${JOBS:-2}
mkdir -p "$out"
flags="-g -O1 -std=gnu11 -ffp-contract=off -fno-omit-frame-pointer \
 -I$top/include -I$top/src"
san="-fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined"

# The library, compiled once with every sanitizer and libFuzzer's
# coverage (fuzzer-no-link), JOBS files at a time: $out/obj/san/*.o.
# mkcorpus and the image seeds' writer (no libFuzzer) compile the sources
# themselves.
objs() {
    # $1 folder, rest: flags.  Kept while the sources and flags are the
    # same (a checksum of both in $1/stamp).
    d=$1; shift
    sum=$( (cat "$top"/src/*.[ch] "$top"/include/*.h; echo "$CC $flags $*") |
          cksum)
    if [ "$(cat "$d/stamp" 2>/dev/null)" != "$sum" ]; then
        rm -rf "$d" && mkdir -p "$d"
        printf '%s\n' "$top"/src/*.c | xargs -P "$jobs" -I{} sh -c \
            'f=$1; d=$2; shift 2; exec "$@" -c "$f" -o "$d/${f##*/}.o"' \
            sh {} "$d" $CC $flags "$@"
        echo "$sum" >"$d/stamp"
    fi
}
objs "$out/obj/san" -fsanitize=fuzzer-no-link,address,undefined \
    -fno-sanitize-recover=undefined
srcs=$(ls "$out"/obj/san/*.o)

link() {
    # $1 output, rest: sources and flags
    o=$1; shift
    $CC $flags "$@" $srcs -lm -lpthread -o "$o"
}
link_plain() {
    # as link, with the library compiled from source (other flags)
    o=$1; shift
    $CC $flags "$@" "$top"/src/*.c -lm -lpthread -o "$o"
}

# The examples' image reader: vp_image.cpp with clang++, linked with the
# C++ driver.  OpenImageIO and its codecs are not instrumented: coverage
# comes from our wrapper alone, so this target mostly mutates its seeds.
image_reader() {
    # $1 output, $2 the C file, rest: flags
    o=$1; c=$2; shift 2
    $CXX -g -O1 -std=c++17 -fno-omit-frame-pointer "$@" -I"$top/examples" \
        $(pkg-config --cflags OpenImageIO) -c "$top/examples/vp_image.cpp" \
        -o "$o-vp_image.o"
    $CC $flags "$@" -I"$top/examples" -c "$c" -o "$o.o"
    $CXX "$@" "$o.o" "$o-vp_image.o" $(pkg-config --libs OpenImageIO) \
        ${image_libs:-} -o "$o"
    rm -f "$o.o" "$o-vp_image.o"
}

targets="fuzz_rv fuzz_cv fuzz_vpc fuzz_oct fuzz_den fuzz_pgm fuzz_render"
if pkg-config --exists OpenImageIO; then
    targets="$targets fuzz_image"
else
    echo "build.sh: no OpenImageIO (pkg-config): fuzz_image left out" >&2
fi
for t in $targets; do
    case $t in
    # the examples' .den reader
    fuzz_den) link "$out/$t" $san -I"$top/examples" "$here/$t.c" \
                  "$top/examples/phantom.c" ;;
    # the tests' reader of the reference PGM images
    fuzz_pgm) link "$out/$t" $san -I"$top/test" "$here/$t.c" \
                  "$top/test/testutil.c" ;;
    fuzz_image) image_reader "$out/$t" "$here/$t.c" $san ;;
    # with the differential oracles (fuzz_render.c)
    fuzz_render) link "$out/$t" $san -DFZ_ORACLES "$here/$t.c" ;;
    *) link "$out/$t" $san "$here/$t.c" ;;
    esac
done
echo "build.sh: built $targets in $out"

# Runs target $1 for $2 seconds on a copy of its seeds ($out/corpus-$1;
# new inputs go there too), the log in $out/$1.log; rest: libFuzzer
# options.  Fails if libFuzzer stopped on an input (a crash, leak,
# timeout or broken invariant; the input is saved in $out).
fuzz_one() {
    t=$1; secs=$2; shift 2
    case $t in
    fuzz_rv) pat='*.rv' ;; fuzz_cv) pat='*.cv' ;;
    fuzz_vpc) pat='*.vpc' ;; fuzz_oct) pat='*.oct' ;;
    fuzz_den) pat='*.den' ;; fuzz_pgm) pat='*.pgm' ;;
    fuzz_image) pat='*.img' ;; *) pat='*.rnd' ;;
    esac
    # the PGM reader holds at most 64 KB or twice the input: a
    # header's claim must not reach malloc
    case $t in fuzz_pgm) extra=-malloc_limit_mb=16 ;; *) extra= ;; esac
    work="$out/corpus-$t"
    mkdir -p "$work"
    find "$top/test/corpus" -name "$pat" -exec cp {} "$work/" \;
    (cd "$out" && ASAN_OPTIONS=detect_leaks=1 "./$t" -max_total_time="$secs" \
        -rss_limit_mb=4096 -timeout=20 -print_final_stats=1 $extra "$@" \
        "$work" >"$out/$t.log" 2>&1)
}

case "${1:-}" in
corpus)
    link_plain "$out/mkcorpus" -fsanitize=address,undefined "$here/mkcorpus.c"
    data=${VP_TEST_DATA:-$(pwd)/test-data}
    if [ ! -f "$data/volpack-files/brainsmall.rv" ]; then
        echo "build.sh: $data/volpack-files/brainsmall.rv is missing: run" \
             "\"make check\" first, or set VP_TEST_DATA" >&2
        exit 1
    fi
    rm -rf "$top/test/corpus"
    mkdir -p "$top/test/corpus"
    "$out/mkcorpus" "$top/test/corpus" "$data/volpack-files"
    ;;
seeds)
    # the PGM seeds, by hand: valid ones, then each way to be wrong
    c=$top/test/corpus
    pgm() { printf "$2" >"$c/pgm-$1.pgm"; }
    pgm small 'P5\n3 2\n255\n\001\002\003\375\376\377'
    pgm one 'P5 1 1 1 \000'
    pgm comments 'P5\n# a comment\n3 # width\n#\n2\n#x\n255\tABCDEF'
    pgm crlf 'P5\r\n2 2\r\n200\r\n\r\n\001\002'
    pgm trailing 'P5\n2 1\n255\nABtrailing bytes'
    pgm maxval0 'P5\n2 1\n0\nAB'
    pgm maxval256 'P5\n2 1\n256\nAB'
    pgm maxval65535 'P5\n2 1\n65535\nABCD'
    pgm zero-width 'P5\n0 1\n255\n'
    pgm huge 'P5\n100000 100000\n255\n\001\002\003\004'
    pgm limit 'P5\n16384 16385\n255\n\001'
    pgm claim 'P5\n10000 10000\n255\nAB'
    pgm long-number 'P5\n10000000000 1\n255\nA'
    pgm truncated-header 'P5\n3 2'
    pgm truncated-pixels 'P5\n3 2\n255\nABCDE'
    pgm no-space 'P5\n3 2\n255A\nABCDEF'
    pgm comment-at-end 'P5\n3 2\n255#c\nABCDEF'
    pgm ascii 'P2\n2 1\n255\n1 2\n'
    pgm negative 'P5\n-3 2\n255\nABCDEF'
    pgm magic-only 'P5'
    : >"$c/pgm-empty.pgm"
    # the image seeds: files written by vp_image_write, and edited ones
    image_libs=-lz image_reader "$out/mkseeds" "$here/fuzz_image.c" \
        -DFZ_IMAGE_SEEDS -fsanitize=address,undefined
    "$out/mkseeds" "$c"
    ;;
run)
    secs=${2:-120}
    if [ $# -gt 2 ]; then shift 2; targets=$*; fi
    for t in $targets; do
        fuzz_one "$t" "$secs" || echo "build.sh: $t stopped: see $out/$t.log" >&2
        grep -E 'stat::number_of_executed_units|ERROR|SUMMARY' "$out/$t.log" || :
    done
    ;;
ci)
    # JOBS targets at a time; each one's status in $out/$t.status
    secs=${2:-30}
    running=0
    for t in $targets; do
        rm -f "$out/$t.status"
        (if fuzz_one "$t" "$secs" -seed="${SEED:-1}"; then echo 0; else echo 1; fi \
            >"$out/$t.status") &
        running=$((running + 1))
        if [ "$running" -ge "$jobs" ]; then wait; running=0; fi
    done
    wait
    failed=0
    for t in $targets; do
        runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$out/$t.log")
        if [ "$(cat "$out/$t.status" 2>/dev/null)" = 0 ]; then
            echo "PASS: $t (${runs:-?} inputs in $secs s, seed ${SEED:-1})"
        else
            failed=$((failed + 1))
            echo "FAIL: $t (see $out/$t.log)"
            grep -E -A12 'ERROR|invariant broken|SUMMARY|Test unit written' \
                "$out/$t.log" | head -60 || :
        fi
    done
    [ "$failed" -eq 0 ]
    ;;
"") ;;
*) echo "usage: $0 [run [SECONDS [TARGET...]] | ci [SECONDS] | corpus | seeds]" >&2; exit 2 ;;
esac
