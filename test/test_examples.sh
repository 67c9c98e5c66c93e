#!/bin/sh
# test_examples.sh: VolPack's own example programs, built UNCHANGED from the
# installed libvolpack1-dev package against OUR header and OUR library,
# run on brainsmall, with their outputs compared to the real VolPack's
# (the files and the image test/mkref made with the original library in
# the test data folder).  Emits TAP (one line per step).
#
# Environment (any of the spellings is accepted):
#   TOP_SRCDIR | abs_top_srcdir | VP_TOP_SRCDIR
#                    source tree (has include/volpack.h); default: the
#                    parent of this script's directory
#   TOP_BUILDDIR | abs_top_builddir | VP_TOP_BUILDDIR
#                    build tree (has .libs/libvolpack.so); default: srcdir
#   VP_LIBVOLPACK    explicit path of our libvolpack.so or libvolpack.a
#   VP_LIBDIR        folder holding our libvolpack.so / .a (searched first)
#   VP_VALGRIND      if set, the example programs run under this command
#   VP_TEST_DATA     the test data folder "make check" makes (brainsmall.den,
#                    volpack-files/, volpack-images/); default
#                    TOP_BUILDDIR/test-data
#   VP_EXAMPLES_DIR  example sources; default
#                    /usr/share/doc/libvolpack1-dev/examples
#   VP_TEST_KEEP     if set (not 0), the work directory is kept
#   CC               compiler (default gcc)
#
# Nothing is skipped: a missing prerequisite (the example sources, the
# test data, a file a previous step failed to produce) fails the steps
# that need it, with the reason.

LC_ALL=C; export LC_ALL
# The bars for rendervolume's image against VolPack 1.0's.  Measured (the
# "# PSNR" lines of make check TESTS=test/test_examples.sh,
# test/test_examples.log): 82.15 dB, max error 1, 26 differing pixels, the
# same for every way of making the image.  MIN_PSNR is 1 dB below it,
# MAX_ERR the largest error measured.
MIN_PSNR=81.1
MAX_ERR=1
NTESTS=22

here=$(cd "$(dirname "$0")" && pwd)
srcdir=${TOP_SRCDIR:-${abs_top_srcdir:-${VP_TOP_SRCDIR:-$(cd "$here/.." && pwd)}}}
builddir=${TOP_BUILDDIR:-${abs_top_builddir:-${VP_TOP_BUILDDIR:-$srcdir}}}
data=${VP_TEST_DATA:-$builddir/test-data}
exdir=${VP_EXAMPLES_DIR:-/usr/share/doc/libvolpack1-dev/examples}
CC=${CC:-gcc}
refimg=$data/volpack-images/rendervolume-classified.pgm
reffiles=$data/volpack-files

n=0
failed=0
ok()      { n=$((n + 1)); echo "ok $n - $1"; }
notok()   { n=$((n + 1)); echo "not ok $n - $1"; failed=$((failed + 1)); }
comment() { sed -e 's/^/# /' -e 's/[[:space:]]*$//'; }

echo "1..$NTESTS"

fail_rest() {
    while [ "$n" -lt "$NTESTS" ]; do
        notok "step $((n + 1)) ($1)"
    done
    exit 0
}

# --- 1. the example sources -------------------------------------------
need="makevolume.c classifyvolume.c rendervolume.c makeoctree.c volume.h"
have_src=yes
for f in $need; do
    [ -f "$exdir/$f" ] || [ -f "$exdir/$f.gz" ] || have_src=no
done
if [ "$have_src" = no ]; then
    notok "VolPack example sources: not found in $exdir (apt-get install libvolpack1-dev)"
    fail_rest "VolPack example sources not found"
fi

work=$(mktemp -d "${TMPDIR:-/tmp}/vp-examples.XXXXXX") || {
    echo "Bail out! cannot create a temporary directory"; exit 99; }
if [ -n "$VP_TEST_KEEP" ] && [ "$VP_TEST_KEEP" != 0 ]; then
    echo "# work directory kept: $work"
else
    trap 'rm -rf "$work"' EXIT INT TERM
fi

copy_ok=yes
for f in "$exdir"/*; do
    b=$(basename "$f")
    case "$b" in
        *.gz) gunzip -c "$f" > "$work/${b%.gz}" || copy_ok=no ;;
        *) cp "$f" "$work/$b" || copy_ok=no ;;
    esac
done
chmod u+w "$work"/* 2>/dev/null
# the input volume: the test data folder's (from test/data), not the
# package's own copy
rm -f "$work/brainsmall.den"
if [ -f "$data/brainsmall.den" ]; then
    cp "$data/brainsmall.den" "$work/brainsmall.den" || copy_ok=no
    chmod u+w "$work/brainsmall.den"
else
    echo "# $data/brainsmall.den is missing (\"make check\" unpacks it)"
fi
[ -f "$work/brainsmall.den" ] || copy_ok=no
if [ "$copy_ok" = yes ]; then
    ok "example sources copied from $exdir, brainsmall.den from $data"
else
    notok "copying example sources and brainsmall.den into $work"
    fail_rest "no work directory"
fi

# --- our library ----------------------------------------------------------
lib=
if [ -n "$VP_LIBVOLPACK" ]; then
    lib=$VP_LIBVOLPACK
else
    for cand in ${VP_LIBDIR:+"$VP_LIBDIR/libvolpack.so" "$VP_LIBDIR/libvolpack.a"} \
                "$builddir/.libs/libvolpack.so" "$builddir/src/.libs/libvolpack.so" \
                "$builddir/libvolpack.so" "$builddir/.libs/libvolpack.a" \
                "$builddir/src/.libs/libvolpack.a" "$builddir/libvolpack.a"; do
        if [ -f "$cand" ]; then lib=$cand; break; fi
    done
fi
if [ -z "$lib" ] || [ ! -f "$lib" ]; then
    echo "Bail out! our libvolpack.so/.a not found under $builddir (set TOP_BUILDDIR or VP_LIBVOLPACK)"
    exit 99
fi
libdir=$(cd "$(dirname "$lib")" && pwd)
lib=$libdir/$(basename "$lib")
case "$lib" in
    *.so) linkargs="$lib -Wl,-rpath,$libdir -lm"; shared_lib=yes ;;
    *)    linkargs="$lib -lm"; shared_lib=no ;;
esac
echo "# our library: $lib"
echo "# our header:  $srcdir/include/volpack.h"

cflags="-std=gnu89 -w -I$srcdir/include"

# --- 2. our header comes first -----------------------------------------------
hdrs=$(cd "$work" && $CC $cflags -E makevolume.c 2>/dev/null |
       sed -n 's/^# [0-9]* "\(.*volpack\.h\)".*/\1/p' | sort -u)
ourhdr=$(cd "$srcdir/include" && pwd)/volpack.h
hdr_ok=yes
[ -n "$hdrs" ] || hdr_ok=no
for h in $hdrs; do
    [ "$(cd "$(dirname "$h")" && pwd)/volpack.h" = "$ourhdr" ] || hdr_ok=no
done
(cd "$work" && $CC $cflags -E -dM makevolume.c 2>/dev/null) |
    grep -q '#define VP_STEREO_ANGLE' || hdr_ok=no
if [ "$hdr_ok" = yes ]; then
    ok "the examples include our volpack.h (VP_STEREO_ANGLE defined)"
else
    echo "# volpack.h files seen by the preprocessor: ${hdrs:-none}"
    notok "the examples include our volpack.h"
fi

# --- 3. helper tools ----------------------------------------------------------
cat > "$work/vp_psnr.c" <<'EOF'
/* vp_psnr ours.pgm ref.pgm min_db max_err: PSNR of two 8-bit P5 images;
   exit 0 if >= min_db and no byte is more than max_err off, 1 if not, 2
   on error */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
static unsigned char *rd(const char *p, int *w, int *h)
{
    FILE *f = fopen(p, "rb"); int m; unsigned char *d; size_t n;
    if (!f) return NULL;
    if (fscanf(f, "P5 %d %d %d", w, h, &m) != 3 || m != 255 ||
        fgetc(f) == EOF) { fclose(f); return NULL; }
    n = (size_t)*w * *h; d = malloc(n);
    if (!d || fread(d, 1, n, f) != n) { fclose(f); free(d); return NULL; }
    fclose(f); return d;
}
int main(int argc, char **argv)
{
    int w1, h1, w2, h2, mx = 0; size_t i, n, nd = 0; double s = 0, p;
    unsigned char *a, *b;
    if (argc != 5) return 2;
    a = rd(argv[1], &w1, &h1); b = rd(argv[2], &w2, &h2);
    if (!a || !b) { printf("cannot read %s\n", a ? argv[2] : argv[1]); return 2; }
    if (w1 != w2 || h1 != h2) { printf("size %dx%d != %dx%d\n", w1, h1, w2, h2); return 2; }
    n = (size_t)w1 * h1;
    for (i = 0; i < n; i++) { int d = abs(a[i] - b[i]); s += (double)d * d;
        if (d > mx) mx = d; nd += d != 0; }
    p = s == 0 ? INFINITY : 10 * log10(255.0 * 255.0 / (s / n));
    printf("PSNR %.2f dB, max err %d, differing px %lu\n", p, mx, (unsigned long)nd);
    return p >= atof(argv[3]) && mx <= atoi(argv[4]) ? 0 : 1;
}
EOF
if (cd "$work" && $CC -O2 -w vp_psnr.c -o vp_psnr -lm) > "$work/tools.log" 2>&1
then
    ok "helper tool vp_psnr built"
else
    comment < "$work/tools.log"
    notok "helper tool vp_psnr built"
fi

# --- 4-7. compile the examples unchanged ---------------------------------------
for prog in makevolume classifyvolume rendervolume makeoctree; do
    if (cd "$work" && $CC $cflags $prog.c -o $prog $linkargs) \
            > "$work/cc_$prog.log" 2>&1; then
        ok "compile $prog.c against our header and library"
    else
        comment < "$work/cc_$prog.log"
        notok "compile $prog.c against our header and library"
    fi
done

# --- 8. the binaries use our library ----------------------------------------------
ld_ok=yes
bins=
for prog in makevolume classifyvolume rendervolume makeoctree; do
    [ -x "$work/$prog" ] && bins="$bins $prog"
done
if [ -z "$bins" ]; then
    notok "binaries resolve libvolpack to our build (no binary was built)"
else
    for prog in $bins; do
        res=$(ldd "$work/$prog" 2>/dev/null | awk '/libvolpack/ {print $1, $3}')
        if [ "$shared_lib" = yes ]; then
            path=$(echo "$res" | awk '{print $2}')
            if [ -z "$path" ] || [ ! -e "$path" ] ||
               [ "$(readlink -f "$path")" != "$(readlink -f "$libdir/libvolpack.so.1" 2>/dev/null || echo none)" ]; then
                echo "# $prog: libvolpack resolves to '${res:-nothing}', expected $libdir/libvolpack.so.1"
                ld_ok=no
            fi
        elif [ -n "$res" ]; then
            echo "# $prog: linked statically but still needs '$res'"
            ld_ok=no
        fi
    done
    if [ "$shared_lib" = yes ]; then
        readelf -d "$work/rendervolume" 2>/dev/null |
            grep -E 'NEEDED|RUNPATH|RPATH' | comment
    fi
    if [ "$ld_ok" = yes ]; then
        ok "binaries resolve libvolpack to our build ($shared_lib = shared)"
    else
        notok "binaries resolve libvolpack to our build"
    fi
fi

# --- running the examples ------------------------------------------------------------
# xrun <output file> <program> [args]: runs the program in $work.  Returns
# 0 if it succeeded and wrote the output file; otherwise sets $why to the
# reason and returns 1.
xrun() {
    out=$1; shift
    why=
    log="$work/run_$(echo "$*" | tr ' -' '__').log"
    if [ ! -x "$work/$1" ]; then
        why="$1 was not built"
        return 1
    fi
    rm -f "$work/$out"
    (cd "$work" && timeout 600 $VP_VALGRIND "./$@") > "$log" 2>&1
    rc=$?
    [ $rc -eq 0 ] && [ -s "$work/$out" ] && return 0
    comment < "$log"
    rm -f "$work/$out"
    if [ $rc -eq 0 ]; then
        why="exit 0 but $out missing or empty"
    else
        why="exit status $rc: $(grep -m1 'VolPack error' "$log" || tail -n 1 "$log")"
    fi
    return 1
}

# tap_why <desc>: the TAP line for a failed xrun
tap_why() {
    notok "$1 ($why)"
}

# run <desc> <output file> <program> [args]: xrun plus one TAP line
run() {
    desc=$1; shift
    if xrun "$@"; then
        ok "$desc"
        return 0
    fi
    tap_why "$desc"
    return 1
}

# same <desc> <our file> <reference file>: byte-for-byte comparison
same() {
    if [ ! -s "$work/$2" ]; then
        notok "$1 ($2 was not produced)"
    elif [ ! -f "$3" ]; then
        notok "$1 (reference $3 missing)"
    elif cmp "$work/$2" "$3" > "$work/cmp.log" 2>&1; then
        ok "$1"
    else
        comment < "$work/cmp.log"
        echo "# sizes: ours $(wc -c < "$work/$2"), VolPack's $(wc -c < "$3")"
        notok "$1"
    fi
}

# render <desc> <needed input> <program args...>: runs rendervolume and
# compares brainsmall.ppm with VolPack's image
render() {
    desc=$1; need=$2; shift 2
    if [ ! -s "$work/$need" ]; then
        notok "$desc ($need was not produced)"
        return
    fi
    if [ ! -f "$refimg" ]; then
        notok "$desc (reference image $refimg missing)"
        return
    fi
    if xrun brainsmall.ppm "$@"; then
        res=$("$work/vp_psnr" "$work/brainsmall.ppm" "$refimg" $MIN_PSNR $MAX_ERR)
        prc=$?
        echo "# $res"
        if [ $prc -eq 0 ]; then
            ok "$desc: PSNR >= $MIN_PSNR dB, max error <= $MAX_ERR vs rendervolume-classified.pgm"
        else
            notok "$desc: $res vs rendervolume-classified.pgm (need >= $MIN_PSNR dB, max error <= $MAX_ERR)"
        fi
        mv "$work/brainsmall.ppm" "$work/brainsmall_$n.ppm"
    else
        tap_why "$desc"
    fi
}

# 9-10. makevolume
run "makevolume writes brainsmall.rv" brainsmall.rv makevolume
same "brainsmall.rv is byte-identical to VolPack's" brainsmall.rv \
    "$reffiles/brainsmall.rv"

# 11-12. classifyvolume (from brainsmall.rv)
if [ -s "$work/brainsmall.rv" ]; then
    run "classifyvolume writes brainsmall.cv" brainsmall.cv classifyvolume
else
    rm -f "$work/brainsmall.cv"
    notok "classifyvolume writes brainsmall.cv (brainsmall.rv was not produced)"
fi
same "brainsmall.cv is byte-identical to VolPack's" brainsmall.cv \
    "$reffiles/brainsmall.cv"

# 13. rendervolume -classified
render "rendervolume -classified" brainsmall.cv rendervolume -classified

# 14. rendervolume (raw volume, no octree: vpRenderRawVolume)
rm -f "$work/brainsmall.oct"
render "rendervolume (raw volume, no octree)" brainsmall.rv rendervolume

# 15-16. makeoctree
if [ -s "$work/brainsmall.rv" ]; then
    run "makeoctree writes brainsmall.oct" brainsmall.oct makeoctree
else
    notok "makeoctree writes brainsmall.oct (brainsmall.rv was not produced)"
fi
same "brainsmall.oct is byte-identical to VolPack's" brainsmall.oct \
    "$reffiles/brainsmall.oct"

# 17. rendervolume -octree
if [ -s "$work/brainsmall.oct" ]; then
    render "rendervolume -octree" brainsmall.rv rendervolume -octree
else
    notok "rendervolume -octree (brainsmall.oct was not produced)"
fi

# 18-19. classifyvolume -rawdata (vpClassifyScalars from brainsmall.den)
if run "classifyvolume -rawdata writes brainsmall.cv" brainsmall.cv \
        classifyvolume -rawdata; then
    if cmp -s "$work/brainsmall.cv" "$reffiles/brainsmall.cv"; then
        echo "# (this brainsmall.cv is byte-identical to VolPack's)"
    else
        echo "# (this brainsmall.cv differs from VolPack's)"
    fi
fi
render "rendervolume -classified after classifyvolume -rawdata" \
    brainsmall.cv rendervolume -classified

# 20-21. classifyvolume -octree
if [ -s "$work/brainsmall.rv" ] && [ -s "$work/brainsmall.oct" ]; then
    if run "classifyvolume -octree writes brainsmall.cv" brainsmall.cv \
            classifyvolume -octree; then
        if cmp -s "$work/brainsmall.cv" "$reffiles/brainsmall.cv"; then
            echo "# (this brainsmall.cv is byte-identical to VolPack's)"
        else
            echo "# (this brainsmall.cv differs from VolPack's)"
        fi
    fi
else
    rm -f "$work/brainsmall.cv"
    notok "classifyvolume -octree writes brainsmall.cv (brainsmall.rv or brainsmall.oct was not produced)"
fi
render "rendervolume -classified after classifyvolume -octree" \
    brainsmall.cv rendervolume -classified

# 22. rendervolume -classified reading VolPack's own brainsmall.cv
rm -f "$work/brainsmall.cv"
if [ -f "$reffiles/brainsmall.cv" ]; then
    cp "$reffiles/brainsmall.cv" "$work/brainsmall.cv"
    chmod u+w "$work/brainsmall.cv"
fi
render "rendervolume -classified on VolPack's own brainsmall.cv" \
    brainsmall.cv rendervolume -classified

if [ "$n" -ne "$NTESTS" ]; then
    echo "# internal error: $n results for a plan of $NTESTS"
fi
exit 0
