#!/bin/sh
# test_amide.sh: Debian's amide binary (linked against libvolpack.so.1)
# must resolve every dynamic symbol against OUR library.  Emits TAP.
# Skips when amide is not installed (the README names it as optional) or
# the library is not built shared (configure --disable-shared).
#
# Environment: VP_LIBDIR (folder of our libvolpack.so.1), AMIDE (path of
# the amide binary, default: the one on PATH).
LC_ALL=C; export LC_ALL
echo "1..3"
amide=${AMIDE:-$(command -v amide 2>/dev/null)}
libdir=${VP_LIBDIR:-}
if [ -z "$amide" ] || [ ! -x "$amide" ]; then
    for n in 1 2 3; do echo "ok $n # SKIP amide is not installed (optional: apt-get install amide)"; done
    exit 0
fi
if [ -z "$libdir" ] || [ ! -f "$libdir/libvolpack.so.1" ]; then
    for n in 1 2 3; do echo "ok $n # SKIP no shared libvolpack.so.1 in '$libdir'"; done
    exit 0
fi
out=$(LD_LIBRARY_PATH="$libdir" ldd -r "$amide" 2>&1)
# 1: libvolpack.so.1 resolves to our build
line=$(printf '%s\n' "$out" | grep 'libvolpack\.so\.1')
case "$line" in
    *"$libdir"*) echo "ok 1 - amide loads our libvolpack.so.1 ($line)" ;;
    *) echo "not ok 1 - amide does not load our library: $line" ;;
esac
# 2: no undefined vp* symbol (ldd -r reports every unresolved symbol)
undef=$(printf '%s\n' "$out" | grep -i 'undefined symbol' | grep -E '\bvp[A-Z]' )
if [ -z "$undef" ]; then
    n=$(nm -D --undefined-only "$amide" 2>/dev/null | grep -cE ' vp[A-Z]')
    echo "ok 2 - all $n vp* symbols amide imports resolve"
else
    echo "not ok 2 - unresolved:"; printf '%s\n' "$undef" | sed 's/^/# /'
fi
# 3: every vp* symbol amide imports is exported by our library
missing=""
for s in $(nm -D --undefined-only "$amide" 2>/dev/null | awk '$2 ~ /^vp[A-Z]/ {print $2}'); do
    nm -D --defined-only "$libdir/libvolpack.so.1" | awk '{print $3}' | grep -qx "$s" || missing="$missing $s"
done
if [ -z "$missing" ]; then
    echo "ok 3 - our library exports every vp* symbol amide imports"
else
    echo "not ok 3 - missing:$missing"
fi
exit 0
