#!/bin/sh
# test_vpstereo.sh: the installed command vpstereo (examples/vpstereo.c,
# doc/vpstereo.1): options, image formats and sizes, every input kind
# (built-in phantom, .den, raw 8 and 16 bits, .rv, .cv, .vpc), and bad
# input (missing, corrupt or truncated files, absurd sizes, bad option
# values, unknown options) with the documented exit status and never a
# signal.  Emits TAP.
#
# brainsmall.den is taken from the source tree (test/data/brainsmall.den.gz,
# unpacked into a temporary folder) or from libvolpack1-dev
# (/usr/share/doc/libvolpack1-dev/examples/brainsmall.den); without either
# the brainsmall steps fail.
#
# Environment (set by "make check"):
#   VP_TOP_SRCDIR, VP_TOP_BUILDDIR  source and build trees (default: the
#                    parent of this script's directory)
#   VP_HAVE_OIIO     "no" when the build has no OpenImageIO: vpstereo is
#                    not built and every step is skipped
#   VP_VALGRIND      if set, vpstereo runs under it (through libtool)
#   VP_BRAINSMALL    a brainsmall.den to use instead of the above
#   VP_TEST_KEEP     if set (not 0), the work directory is kept

LC_ALL=C; export LC_ALL
here=$(cd "$(dirname "$0")" && pwd)
srcdir=${VP_TOP_SRCDIR:-$(cd "$here/.." && pwd)}
builddir=${VP_TOP_BUILDDIR:-$srcdir}
prog=$builddir/examples/vpstereo
sysden=/usr/share/doc/libvolpack1-dev/examples/brainsmall.den
gzden=$srcdir/test/data/brainsmall.den.gz

n=0
failed=0
ok()    { n=$((n + 1)); echo "ok $n - $1"; }
notok() { n=$((n + 1)); echo "not ok $n - $1"; failed=$((failed + 1)); }
check() { if [ "$1" = 0 ]; then ok "$2"; else notok "$2"; fi; }
comment() { sed -e 's/^/# /' -e 's/[[:space:]]*$//'; }

if [ "${VP_HAVE_OIIO:-yes}" = no ]; then
    echo "1..1"
    echo "ok 1 # SKIP built without OpenImageIO: vpstereo is not built"
    exit 0
fi
if [ ! -x "$prog" ]; then
    echo "1..1"
    echo "not ok 1 - $prog has not been built"
    exit 1
fi

work=$(mktemp -d "${TMPDIR:-/tmp}/vp-vpstereo.XXXXXX") || {
    echo "Bail out! cannot create a temporary directory"; exit 99; }
if [ -n "$VP_TEST_KEEP" ] && [ "$VP_TEST_KEEP" != 0 ]; then
    echo "# work directory kept: $work"
else
    trap 'rm -rf "$work"' EXIT INT TERM
fi
cd "$work" || exit 99

# valgrind cannot run every OpenImageIO build: where a library's
# constructor uses an instruction valgrind does not know, every program
# linked with OIIO dies with SIGILL before main (doc/hardening.md).
if [ -n "$VP_VALGRIND" ]; then
    "$builddir/libtool" --mode=execute $VP_VALGRIND "$prog" -version \
        >/dev/null 2>&1
    if [ $? -ne 0 ]; then
        echo "# vpstereo does not start under '$VP_VALGRIND' here: it runs without it"
        VP_VALGRIND=
    fi
fi

# vp ARGS...: runs vpstereo; stdout in out.txt, stderr in err.txt, the exit
# status in $rc.  Under valgrind its error exit (99) counts as a crash.
vp() {
    if [ -n "$VP_VALGRIND" ]; then
        "$builddir/libtool" --mode=execute $VP_VALGRIND "$prog" "$@" \
            >out.txt 2>err.txt
    else
        "$prog" "$@" >out.txt 2>err.txt
    fi
    rc=$?
}
crashed() { [ "$rc" -ge 128 ] || { [ -n "$VP_VALGRIND" ] && [ "$rc" = 99 ]; }; }

# img_info FILE: "FORMAT WIDTH HEIGHT CHANNELS" of a PNG, PGM or PPM file
img_info() {
    magic=$(od -An -c -N4 "$1" 2>/dev/null | tr -d ' ')
    case "$magic" in
        211PNG)
            set -- $(od -An -tu1 -j16 -N10 "$1")
            w=$(( ($1 << 24) | ($2 << 16) | ($3 << 8) | $4 ))
            h=$(( ($5 << 24) | ($6 << 16) | ($7 << 8) | $8 ))
            case "${10}" in 0) c=1 ;; 2) c=3 ;; 4) c=2 ;; 6) c=4 ;; *) c=? ;; esac
            echo "png $w $h $c" ;;
        P5*|P6*)
            # the header: magic, width, height, maxval (no comments here)
            set -- $(head -c 64 "$1" | tr -s ' \t\n\r' '    ' | cut -d' ' -f1-4)
            case "$1" in P5) c=1 ;; P6) c=3 ;; esac
            echo "pnm $2 $3 $c" ;;
        II\*\\0|MM\\0\*) echo "tif" ;;
        *) echo "unknown" ;;
    esac
}
# expect_img FILE "FORMAT W H C" what
expect_img() {
    got=$(img_info "$1")
    if [ "$got" = "$2" ]; then ok "$3: $1 is $2"
    else notok "$3: $1 is '$got', not '$2'"; fi
}
# nonzero FILE: bytes that are not 0 (an image that is not black)
nonzero() { tr -d '\000' <"$1" | wc -c | tr -d ' '; }

# --- the command line -------------------------------------------------
vp -h
check $(( rc != 0 )) "-h exits 0"
missing=
for o in -o -yaw -pitch -size -opacity -ramp -gramp -angle -mode -reproj \
         -threads -frames -raw -bits -endian -offset -window -field -n \
         -write -save -v -q -version; do
    grep -Eq -- "(^|[ ,])$o[ ,]" out.txt || missing="$missing $o"
done
if [ -z "$missing" ]; then ok "-h lists every option"
else notok "-h does not list:$missing"; fi
# the man page documents every option -h lists
opts=$(sed -n 's/^ *\(-[a-z]*\)[ ,].*/\1/p' out.txt | sort -u)
missing=
for o in $opts -version; do
    grep -q -- "^\.B[IR]* \\\\$o\\b" "$srcdir/doc/vpstereo.1" || missing="$missing $o"
done
if [ -n "$opts" ] && [ -z "$missing" ]; then ok "doc/vpstereo.1 documents every option"
else notok "doc/vpstereo.1 does not document:$missing"; fi
vp -version
if [ "$rc" = 0 ] && grep -q '^vpstereo (volpack-stereo) [0-9]' out.txt
then ok "-version"; else notok "-version (rc $rc)"; fi

# --- the built-in phantom: the four images, their sizes and formats -----
vp -frames 1 -o ph.png
if [ "$rc" = 0 ]; then ok "the built-in phantom renders"
else notok "the built-in phantom renders (rc $rc)"; comment <err.txt; fi
expect_img ph_left.png "png 256 256 1" "left eye"
expect_img ph_right.png "png 256 256 1" "right eye"
expect_img ph_sbs.png "png 512 256 1" "side by side"
expect_img ph_anaglyph.png "png 256 256 3" "anaglyph"
# the report: times and V
if grep -q '^pair: .* ms (median of 1' out.txt &&
   grep -q '^eyes: .*left alone .* ms, right alone .* ms' out.txt &&
   grep -Eq '^V: .* = -?[0-9]+\.[0-9]+$' out.txt &&
   grep -q '^normals: ' out.txt && grep -q '^classify: ' out.txt
then ok "the report has the times and V"
else notok "the report has the times and V"; comment <out.txt; fi
vp -frames 0 -n 32 -size 64 -o nf.png
if [ "$rc" = 0 ] && grep -q '^pair: .*(one render)' out.txt &&
   ! grep -q '^V:' out.txt
then ok "-frames 0: one render, no V"; else notok "-frames 0 (rc $rc)"; fi

# formats: one image of -write goes to -o itself
vp -frames 0 -n 32 -size 64 -write left -o one.pgm
expect_img one.pgm "pnm 64 64 1" "-write left to .pgm"
vp -frames 0 -n 32 -size 64 -write anaglyph -o one.ppm
expect_img one.ppm "pnm 64 64 3" "-write anaglyph to .ppm"
vp -frames 0 -n 32 -size 64 -write sbs -o one.png
expect_img one.png "png 128 64 1" "-write sbs to .png"
vp -frames 0 -n 32 -size 64 -write left,right -o two.pgm
if [ "$rc" = 0 ] && [ -f two_left.pgm ] && [ -f two_right.pgm ] &&
   [ ! -f two.pgm ] && [ ! -f two_sbs.pgm ] && [ ! -f two_anaglyph.pgm ]
then ok "-write left,right writes those two"; else notok "-write left,right"; fi
vp -frames 0 -n 32 -size 64 -write left -o one.tif
if [ "$rc" = 0 ] && [ "$(img_info one.tif)" = tif ]; then ok "TIFF output"
else notok "TIFF output (rc $rc)"; comment <err.txt; fi
vp -frames 0 -n 32 -size 64 -write left -o one.jpg
if [ "$rc" = 0 ] && [ -s one.jpg ]; then ok "JPEG output"
else notok "JPEG output (rc $rc)"; comment <err.txt; fi
# a non-square image
vp -frames 0 -n 32 -size 96x40 -o rect.png
expect_img rect_left.png "png 96 40 1" "-size 96x40 left"
expect_img rect_sbs.png "png 192 40 1" "-size 96x40 side by side"
expect_img rect_anaglyph.png "png 96 40 3" "-size 96x40 anaglyph"

# --- options change what they should -----------------------------------
small="-frames 0 -n 40 -size 64 -write left,right"
vp $small -o base.pgm;                      r0=$rc
vp $small -yaw 60 -o yaw.pgm;               r1=$rc
vp $small -pitch 20 -o pitch.pgm;           r2=$rc
vp $small -opacity 0.3 -o op.pgm;           r3=$rc
vp $small -ramp 0:0,100:0,200:1 -o ramp.pgm; r4=$rc
vp $small -gramp 0:1 -o gramp.pgm;          r5=$rc
vp $small -angle 6 -o ang.pgm;              r6=$rc
check $((r0 | r1 | r2 | r3 | r4 | r5 | r6)) "view, opacity, ramp and angle options run"
d=0
for f in yaw pitch op ramp gramp; do
    cmp -s base_left.pgm ${f}_left.pgm && { d=1; echo "# -$f left the image as it was"; }
done
cmp -s base_right.pgm ang_right.pgm && { d=1; echo "# -angle left the right eye as it was"; }
check $d "each of them changes the images"
# modes and re-projections
d=0
for m in separate left middle; do
    for r in nearest linear subpixel; do
        vp $small -mode $m -reproj $r -o m-$m-$r.pgm
        if [ "$rc" != 0 ]; then d=1; echo "# -mode $m -reproj $r: rc $rc"; fi
    done
done
check $d "every -mode and -reproj runs"
# linear re-projection is exact: the pair of two separate renders
if cmp -s m-separate-nearest_left.pgm m-left-linear_left.pgm &&
   cmp -s m-separate-nearest_right.pgm m-left-linear_right.pgm
then ok "-mode left -reproj linear gives the separate renders"
else notok "-mode left -reproj linear differs from -mode separate"; fi
if ! cmp -s m-separate-nearest_right.pgm m-left-nearest_right.pgm
then ok "-reproj nearest re-projects the right eye"
else notok "-reproj nearest gives the exact right eye"; fi
# threads: the same bytes
vp $small -threads 2 -o thr.pgm
if [ "$rc" = 0 ] && cmp -s base_left.pgm thr_left.pgm &&
   cmp -s base_right.pgm thr_right.pgm
then ok "-threads 2 gives the same images"; else notok "-threads 2 (rc $rc)"; fi
# -q and -v
vp $small -q -o q.pgm
if [ "$rc" = 0 ] && [ ! -s out.txt ] && [ -f q_left.pgm ]; then ok "-q prints nothing"
else notok "-q (rc $rc)"; comment <out.txt; fi
vp $small -v -o v.pgm
if [ "$rc" = 0 ] && grep -q '^vpstereo: normals 100%' err.txt &&
   grep -q '^vpstereo: classify 100%' err.txt
then ok "-v shows the progress of normals and classification"
else notok "-v progress (rc $rc)"; comment <err.txt; fi
vp $small -o nov.pgm
if [ "$rc" = 0 ] && [ ! -s err.txt ]; then ok "no progress without -v on a pipe"
else notok "stderr is not empty without -v"; comment <err.txt; fi

# --- brainsmall.den -----------------------------------------------------
den=
if [ -n "$VP_BRAINSMALL" ]; then
    den=$VP_BRAINSMALL
elif [ -f "$gzden" ]; then
    gzip -dc "$gzden" >brainsmall.den && den=$work/brainsmall.den
elif [ -f "$sysden" ]; then
    den=$sysden
fi
if [ -n "$den" ] && [ -f "$den" ]; then
    ok "brainsmall.den found: $den"
else
    notok "brainsmall.den: neither $gzden nor $sysden exists (install libvolpack1-dev or restore test/data)"
    den=$work/missing-brainsmall.den
fi
brain="-frames 0 -yaw 130 -write left,right"
vp $brain -o den.pgm "$den"
if [ "$rc" = 0 ] && grep -q '128x128x84' out.txt; then
    ok "brainsmall.den renders (128x128x84)"
else
    notok "brainsmall.den renders (rc $rc)"; comment <err.txt
fi
expect_img den_left.pgm "pnm 256 256 1" "brainsmall left eye"
if [ -f den_left.pgm ] && [ "$(nonzero den_left.pgm)" -gt 20000 ]
then ok "the brainsmall image is not empty"
else notok "the brainsmall image is empty"; fi
vp -frames 1 -yaw 130 -mode middle -reproj subpixel -threads 2 -write anaglyph -o den-a.png "$den"
if [ "$rc" = 0 ] && grep -Eq '^V: ' out.txt; then ok "brainsmall, middle eye, sub-pixel, 2 threads, with V"
else notok "brainsmall, middle eye (rc $rc)"; comment <err.txt; fi
expect_img den-a.png "png 256 256 3" "brainsmall anaglyph"

# raw volumes: the bytes of the .den after its 62-byte header
if [ -f "$den" ]; then
    tail -c +63 "$den" >brain.raw
    perl -e 'binmode STDIN; binmode STDOUT; $/ = \65536;
             while (<STDIN>) { print pack("v*", map { $_ * 257 } unpack("C*", $_)) }' \
        <brain.raw >brain16le.raw
    perl -e 'binmode STDIN; binmode STDOUT; $/ = \65536;
             while (<STDIN>) { print pack("n*", map { $_ * 257 } unpack("C*", $_)) }' \
        <brain.raw >brain16be.raw
fi
vp $brain -raw 128x128x84 -o raw8.pgm brain.raw
if [ "$rc" = 0 ] && cmp -s den_left.pgm raw8_left.pgm && cmp -s den_right.pgm raw8_right.pgm
then ok "-raw 8 bits: the images of the .den"; else notok "-raw 8 bits (rc $rc)"; comment <err.txt; fi
vp $brain -raw 128x128x84 -offset 62 -o rawoff.pgm "$den"
if [ "$rc" = 0 ] && cmp -s den_left.pgm rawoff_left.pgm
then ok "-raw -offset 62 on the .den itself"; else notok "-raw -offset (rc $rc)"; comment <err.txt; fi
vp $brain -raw 128x128x84 -bits 16 -window 0,65535 -o raw16.pgm brain16le.raw
if [ "$rc" = 0 ] && cmp -s den_left.pgm raw16_left.pgm && cmp -s den_right.pgm raw16_right.pgm
then ok "-raw 16 bits little-endian"; else notok "-raw 16 bits little-endian (rc $rc)"; comment <err.txt; fi
vp $brain -raw 128x128x84 -bits 16 -endian big -window 0,65535 -o raw16b.pgm brain16be.raw
if [ "$rc" = 0 ] && cmp -s den_left.pgm raw16b_left.pgm
then ok "-raw 16 bits big-endian"; else notok "-raw 16 bits big-endian (rc $rc)"; comment <err.txt; fi
vp $brain -raw 128x128x84 -bits 16 -o raw16r.pgm brain16le.raw
if [ "$rc" = 0 ] && grep -q '16-bit values [0-9]*\.\.[0-9]* mapped' out.txt
then ok "-raw 16 bits, the data's range"; else notok "-raw 16 bits, data range (rc $rc)"; comment <err.txt; fi

# VolPack's files: stored by -save, read back, the same images
vp $brain -save b.rv -save b.cv -save b.vpc -o save.pgm "$den"
if [ "$rc" = 0 ] && [ -s b.rv ] && [ -s b.cv ] && [ -s b.vpc ]
then ok "-save .rv, .cv and .vpc"; else notok "-save (rc $rc)"; comment <err.txt; fi
for in in "b.rv" "b.cv" "b.vpc b.cv" "b.rv b.vpc"; do
    tag=$(echo "$in" | tr ' .' '__')
    vp $brain -o f$tag.pgm $in
    if [ "$rc" = 0 ] && cmp -s den_left.pgm f${tag}_left.pgm &&
       cmp -s den_right.pgm f${tag}_right.pgm
    then ok "reads $in: the images of the .den"
    else notok "reads $in (rc $rc)"; comment <err.txt; fi
done

# --- bad input: a message, the documented status, never a signal -------
printf 'not a volume\n' >junk.txt
head -c 30 "$den" >trunc.den 2>/dev/null
head -c 1000 b.cv >trunc.cv 2>/dev/null
head -c 100000 b.rv >trunc.rv 2>/dev/null
head -c 200 b.vpc >trunc.vpc 2>/dev/null
: >empty.den
mkdir adir
# expect STATUS ARGS...: the status, a "vpstereo:" message, no signal
expect() {
    want=$1; shift
    vp -frames 0 "$@"
    if crashed; then
        notok "'$*': crashed (status $rc)"; comment <err.txt
    elif [ "$rc" = "$want" ] && grep -q '^vpstereo: ' err.txt; then
        ok "'$*': status $want, $(head -n 1 err.txt)"
    else
        notok "'$*': status $rc, not $want"; comment <err.txt
    fi
}
expect 1 missing.den
expect 1 junk.txt
expect 1 empty.den
expect 1 trunc.den
expect 1 trunc.cv
expect 1 trunc.rv
expect 1 trunc.vpc b.cv
expect 1 adir
expect 2 b.vpc
expect 2 b.vpc "$den"
expect 2 b.rv b.cv
expect 2 a b c
expect 1 -raw 100x100x100 brain.raw
expect 1 -raw 128x128x84 -bits 16 brain.raw
expect 2 -raw 100000x1x1 brain.raw
expect 2 -raw 1024x1024x1024 brain.raw
expect 2 -raw 0x10x10 brain.raw
expect 2 -raw 10x10 brain.raw
expect 2 -raw 128x128x84
expect 2 -bits 12 -raw 128x128x84 brain.raw
expect 2 -bits 16 "$den"
expect 2 -endian middle
expect 2 -window 10,5 -raw 128x128x84 -bits 16 brain16le.raw
expect 2 -size 0
expect 2 -size 100000
expect 2 -size 64x
expect 2 -size 99999999999999999999
expect 2 -n 3
expect 2 -n 100000
expect 2 -yaw abc
expect 2 -pitch inf
expect 2 -yaw
expect 2 -angle 45
expect 2 -angle -1
expect 2 -opacity 0
expect 2 -opacity 1.5
expect 2 -opacity nan
expect 2 -ramp 10:0,5:1
expect 2 -ramp 0:2
expect 2 -ramp nonsense
expect 2 -gramp 0:0,300:1
expect 2 -mode sideways
expect 2 -reproj cubic
expect 2 -threads 0
expect 2 -threads 1000
expect 2 -frames -1
expect 2 -write front
expect 2 -save out.png
expect 2 -field 99 b.rv
expect 2 -unknown
expect 2 --nonsense
expect 1 -o "$work/no/such/dir/x.png"
expect 1 -o x.not-an-image-format
expect 1 -save "$work/no/such/dir/x.cv"

# corrupt files: bytes of the headers changed; any status but a signal
bad=0
for f in b.rv b.cv b.vpc; do
    [ -f "$f" ] || { bad=1; break; }
    for off in 4 12 24 40 100 1000; do
        for val in 377 000; do
            cp "$f" "c-$f"
            printf "\\$val" | dd of="c-$f" bs=1 seek=$off conv=notrunc 2>/dev/null
            if [ "$f" = b.vpc ]; then vp -frames 0 -size 32 -write left -o c.pgm "c-$f" b.cv
            else vp -frames 0 -size 32 -write left -o c.pgm "c-$f"; fi
            if crashed || { [ "$rc" != 0 ] && [ "$rc" != 1 ]; }; then
                bad=1; echo "# $f, byte $off = \\$val: status $rc"
            fi
        done
    done
done
check $bad "corrupt .rv, .cv and .vpc headers: status 0 or 1, never a signal"

echo "1..$n"
[ "$failed" = 0 ]
