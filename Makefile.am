# Makefile.am for volpack-stereo: one non-recursive Makefile for the
# library, the examples, the tests and the man pages.

ACLOCAL_AMFLAGS = -I m4

AM_CPPFLAGS = -I$(top_srcdir)/include -I$(top_srcdir)/src $(CMOCKA_CFLAGS)
# -ffp-contract=off: no fused multiply-add, so results are the same on every
# architecture and with every -march (bit-exact tests, stereo == mono).
# A user's CFLAGS come after AM_CFLAGS and could undo it: src/fp_contract.h,
# included into every C file, sets it by pragma (configure also appends it
# to CFLAGS, and check-fp-contract tests the compile line).
AM_CFLAGS = -std=gnu11 -Wall -Wextra -ffp-contract=off \
	-include $(top_srcdir)/src/fp_contract.h
AM_CXXFLAGS = -Wall -Wextra $(OIIO_CFLAGS)

bin_PROGRAMS =
noinst_LTLIBRARIES =
noinst_PROGRAMS =
check_LTLIBRARIES =
check_PROGRAMS =
TESTS =
EXTRA_DIST =
CLEANFILES =

# ---------------------------------------------------------------------------
# The library.  All C sources go into a convenience library that the unit
# tests link directly (so they reach the internal vp_* calls); libvolpack.la
# is made from it and exports only the public API (src/libvolpack.map).
# libvolpack is pure C and links only libm: no OpenImageIO, no C++.

noinst_LTLIBRARIES += libvolpack_core.la
libvolpack_core_la_SOURCES = \
	include/volpack.h \
	src/vp_internal.h \
	src/fp_contract.h \
	src/context.c \
	src/volume.c \
	src/normals.c \
	src/classify.c \
	src/rle.c \
	src/matrix.c \
	src/view.c \
	src/shade.c \
	src/kernel.h \
	src/composite.c \
	src/composite_stereo.c \
	src/composite_body.h \
	src/warp.c \
	src/render.c \
	src/stereo.c \
	src/file.c \
	src/brute.c \
	src/extract.c \
	src/resample.c \
	src/octree.c \
	src/raw.c \
	src/raycast.c \
	src/shadow.c \
	src/threads.c
libvolpack_core_la_LIBADD = $(LIBM)

lib_LTLIBRARIES = libvolpack.la
include_HEADERS = include/volpack.h
libvolpack_la_SOURCES =
libvolpack_la_LIBADD = libvolpack_core.la $(LIBM)
# --no-undefined: every symbol resolved at link time;
# --no-undefined-version: every name in the map must be defined (so each
# public function of volpack.h exists).
libvolpack_la_LDFLAGS = -version-info $(VP_LT_VERSION) -no-undefined \
	-Wl,--no-undefined -Wl,--no-undefined-version \
	-Wl,--version-script=$(srcdir)/src/libvolpack.map
libvolpack_la_DEPENDENCIES = libvolpack_core.la $(srcdir)/src/libvolpack.map
EXTRA_DIST += src/libvolpack.map

pkgconfig_DATA = volpack.pc

# man pages: doc/volpack.3 and one page per public function
include doc/Makefile.inc
EXTRA_DIST += doc/Makefile.inc doc/stereo.md doc/speed.md

# ---------------------------------------------------------------------------
# The command vpstereo (installed) and the examples (built by "make", not
# installed).
#
# examples/libvpexample.la: the built-in phantom, the .den reader and the
#                           reference scene set-up (C).
# examples/libvpimage.la:   image files through OpenImageIO (C++); only the
#                           programs that write images link it.

noinst_LTLIBRARIES += examples/libvpexample.la
examples_libvpexample_la_SOURCES = examples/phantom.c examples/phantom.h \
	examples/scene.c examples/scene.h
examples_libvpexample_la_LIBADD = $(LIBM)

noinst_PROGRAMS += examples/bench_render examples/bench_stereo \
	examples/bench_raycast
noinst_PROGRAMS += examples/bench_scale
examples_bench_scale_SOURCES = examples/bench_scale.c
examples_bench_scale_LDADD = libvolpack.la $(LIBM)
examples_bench_scale_LDFLAGS = -no-install
examples_bench_render_SOURCES = examples/bench_render.c
examples_bench_render_LDADD = examples/libvpexample.la libvolpack.la $(LIBM)
examples_bench_render_LDFLAGS = -no-install
examples_bench_stereo_SOURCES = examples/bench_stereo.c examples/bench_metrics.h
examples_bench_stereo_LDADD = examples/libvpexample.la libvolpack.la $(LIBM)
examples_bench_stereo_LDFLAGS = -no-install
examples_bench_raycast_SOURCES = examples/bench_raycast.c examples/bench_metrics.h
examples_bench_raycast_LDADD = libvolpack.la $(LIBM)
examples_bench_raycast_LDFLAGS = -no-install
noinst_PROGRAMS += examples/bench_warp
examples_bench_warp_SOURCES = examples/bench_warp.c
examples_bench_warp_LDADD = examples/libvpexample.la libvolpack.la $(LIBM)
examples_bench_warp_LDFLAGS = -no-install

if HAVE_OIIO
noinst_LTLIBRARIES += examples/libvpimage.la
examples_libvpimage_la_SOURCES = examples/vp_image.cpp examples/vp_image.h
examples_libvpimage_la_LIBADD = $(OIIO_LIBS)

# vpstereo: a stereo pair of a volume file or of the built-in phantom
# (doc/vpstereo.1).  Installed: libtool relinks it against the installed
# libvolpack; the two convenience libraries are linked in.
bin_PROGRAMS += examples/vpstereo
examples_vpstereo_SOURCES = examples/vpstereo.c
examples_vpstereo_LDADD = examples/libvpexample.la examples/libvpimage.la \
	libvolpack.la $(LIBM)
# the installed library, not VolPack 1.0 (which has no vpRenderStereo) when
# both are on the loader's path
examples_vpstereo_LDFLAGS = -Wl,-rpath,'$(libdir)'
# Link with the C++ driver: libvpimage is C++ and libtool drops -lstdc++
# from convenience libraries.  The file never exists.
nodist_EXTRA_examples_vpstereo_SOURCES = examples/cxxlink-dummy.cxx
endif

# "make bench": build and run the benchmarks (BENCH_ARGS are passed on).
BENCH_ARGS =
# bench_scale takes -quick (a smoke run) and writes bench_scale.csv/.svg
BENCH_SCALE_ARGS =
bench: examples/bench_render$(EXEEXT) examples/bench_stereo$(EXEEXT) \
	examples/bench_raycast$(EXEEXT) \
	examples/bench_scale$(EXEEXT) examples/bench_warp$(EXEEXT) \
	test-data/brainsmall.den
	VP_TEST_DATA='$(abs_builddir)/test-data'; export VP_TEST_DATA; \
	./examples/bench_render$(EXEEXT) $(BENCH_ARGS) && \
	./examples/bench_stereo$(EXEEXT) $(BENCH_ARGS) && \
	./examples/bench_raycast$(EXEEXT) $(BENCH_ARGS) && \
	./examples/bench_warp$(EXEEXT) $(BENCH_ARGS) && \
	./examples/bench_scale$(EXEEXT) $(BENCH_SCALE_ARGS)

# "make demo": a stereo pair of the built-in phantom and one of brainsmall
# (unpacked from test/data) in the build directory, with the times and V.
if HAVE_OIIO
demo: examples/vpstereo$(EXEEXT) test-data/brainsmall.den
	./examples/vpstereo$(EXEEXT) -o '$(abs_builddir)/vpstereo.png'
	./examples/vpstereo$(EXEEXT) -yaw 130 \
	  -o '$(abs_builddir)/vpstereo-brain.png' test-data/brainsmall.den
else
demo:
	@echo "The demo needs OpenImageIO: install libopenimageio-dev and re-run configure." >&2; exit 1
endif

CLEANFILES += bench_scale.csv bench_scale.svg
CLEANFILES += vpstereo_left.png vpstereo_right.png vpstereo_sbs.png \
	vpstereo_anaglyph.png vpstereo-brain_left.png \
	vpstereo-brain_right.png vpstereo-brain_sbs.png \
	vpstereo-brain_anaglyph.png

# ---------------------------------------------------------------------------
# Tests: CMocka, one group per binary (each group prints its own TAP plan,
# so two in one binary break tap-driver), TAP output through
# test/cmocka-tap.sh; -no-install makes real ELF binaries (not libtool
# wrapper scripts), so valgrind runs the test itself.
# The tests get these environment variables:
#   VP_TEST_DATA     the test data folder test-data/ (see below)
#   VP_TEST_OUTDIR   a writable folder for output files (removed by make clean)
#   VP_TOP_SRCDIR, VP_TOP_BUILDDIR  absolute source and build directories
#   VP_LIBDIR        $(abs_top_builddir)/.libs (libvolpack.so / libvolpack.a)
#   VP_LIBTOOL       the libtool script, to link against libvolpack.la
#   VP_ENABLE_SHARED, VP_ENABLE_STATIC  yes/no
#   VP_HAVE_OIIO     yes/no (examples/vpstereo is built)
#   VP_VALGRIND      the VALGRIND command (empty unless make check-valgrind)
#   CC, VP_CFLAGS, VP_CPPFLAGS (-I.../include), VP_LIBM

if ENABLE_TESTS
check_LTLIBRARIES += test/libvptest.la
test_libvptest_la_SOURCES = test/testutil.c test/testutil.h

VP_TEST_LIBS = test/libvptest.la libvolpack_core.la $(CMOCKA_LIBS) $(LIBM)
VP_UNIT_TESTS = \
	test/test_context \
	test/test_matrix \
	test/test_normals \
	test/test_shade \
	test/test_classify \
	test/test_view \
	test/test_render \
	test/test_warp \
	test/test_reference \
	test/test_stereo \
	test/test_raycast \
	test/test_shadow \
	test/test_file \
	test/test_legacy \
	test/test_filediff \
	test/test_brute \
	test/test_utils \
	test/test_octree \
	test/test_misuse \
	test/test_extremes \
	test/test_soak \
	test/test_threads \
	test/test_corpus \
	test/test_scale \
	test/test_nomem \
	test/test_composite_stereo
check_PROGRAMS += $(VP_UNIT_TESTS)
TESTS += $(VP_UNIT_TESTS) test/test_examples.sh test/test_amide.sh \
	test/test_vpstereo.sh test/test_order.sh

test_test_context_SOURCES = test/test_context.c
test_test_context_LDADD = $(VP_TEST_LIBS)
test_test_context_LDFLAGS = -no-install
test_test_matrix_SOURCES = test/test_matrix.c
test_test_matrix_LDADD = $(VP_TEST_LIBS)
test_test_matrix_LDFLAGS = -no-install
test_test_normals_SOURCES = test/test_normals.c
test_test_normals_LDADD = $(VP_TEST_LIBS)
test_test_normals_LDFLAGS = -no-install
test_test_shade_SOURCES = test/test_shade.c
test_test_shade_LDADD = $(VP_TEST_LIBS)
test_test_shade_LDFLAGS = -no-install
test_test_classify_SOURCES = test/test_classify.c
test_test_classify_LDADD = $(VP_TEST_LIBS)
test_test_classify_LDFLAGS = -no-install
test_test_view_SOURCES = test/test_view.c
test_test_view_LDADD = $(VP_TEST_LIBS)
test_test_view_LDFLAGS = -no-install
test_test_render_SOURCES = test/test_render.c
test_test_render_LDADD = $(VP_TEST_LIBS)
test_test_render_LDFLAGS = -no-install
test_test_warp_SOURCES = test/test_warp.c
test_test_warp_LDADD = $(VP_TEST_LIBS)
test_test_warp_LDFLAGS = -no-install
test_test_reference_SOURCES = test/test_reference.c
test_test_reference_LDADD = $(VP_TEST_LIBS)
test_test_reference_LDFLAGS = -no-install
test_test_nomem_SOURCES = test/test_nomem.c
test_test_nomem_LDADD = $(VP_TEST_LIBS)
test_test_nomem_LDFLAGS = -no-install
test_test_composite_stereo_SOURCES = test/test_composite_stereo.c
test_test_composite_stereo_LDADD = $(VP_TEST_LIBS)
test_test_composite_stereo_LDFLAGS = -no-install
test_test_stereo_SOURCES = test/test_stereo.c
test_test_stereo_LDADD = $(VP_TEST_LIBS)
test_test_stereo_LDFLAGS = -no-install
test_test_raycast_SOURCES = test/test_raycast.c
test_test_raycast_LDADD = $(VP_TEST_LIBS)
test_test_raycast_LDFLAGS = -no-install
test_test_shadow_SOURCES = test/test_shadow.c
test_test_shadow_LDADD = $(VP_TEST_LIBS)
test_test_shadow_LDFLAGS = -no-install
test_test_file_SOURCES = test/test_file.c
test_test_file_LDADD = $(VP_TEST_LIBS)
test_test_file_LDFLAGS = -no-install
test_test_legacy_SOURCES = test/test_legacy.c
test_test_legacy_LDADD = $(VP_TEST_LIBS)
test_test_legacy_LDFLAGS = -no-install
# dlopen (of the real VolPack) is in libc on glibc >= 2.34: no -ldl
test_test_filediff_SOURCES = test/test_filediff.c
test_test_filediff_LDADD = $(VP_TEST_LIBS)
test_test_filediff_LDFLAGS = -no-install
test_test_brute_SOURCES = test/test_brute.c
test_test_brute_LDADD = $(VP_TEST_LIBS)
test_test_brute_LDFLAGS = -no-install
test_test_utils_SOURCES = test/test_utils.c
test_test_utils_LDADD = $(VP_TEST_LIBS)
test_test_utils_LDFLAGS = -no-install
test_test_octree_SOURCES = test/test_octree.c
test_test_octree_LDADD = $(VP_TEST_LIBS)
test_test_octree_LDFLAGS = -no-install
test_test_misuse_SOURCES = test/test_misuse.c
test_test_misuse_LDADD = $(VP_TEST_LIBS)
test_test_misuse_LDFLAGS = -no-install
test_test_extremes_SOURCES = test/test_extremes.c
test_test_extremes_LDADD = $(VP_TEST_LIBS)
test_test_extremes_LDFLAGS = -no-install
test_test_soak_SOURCES = test/test_soak.c
test_test_soak_LDADD = $(VP_TEST_LIBS) -lpthread
test_test_soak_LDFLAGS = -no-install
test_test_threads_SOURCES = test/test_threads.c
test_test_threads_LDADD = $(VP_TEST_LIBS) -lpthread
test_test_threads_LDFLAGS = -no-install
test_test_corpus_SOURCES = test/test_corpus.c examples/phantom.c
test_test_corpus_CPPFLAGS = $(AM_CPPFLAGS) -I$(top_srcdir)/examples
test_test_corpus_LDADD = $(VP_TEST_LIBS)
test_test_corpus_LDFLAGS = -no-install
test_test_scale_SOURCES = test/test_scale.c
test_test_scale_LDADD = $(VP_TEST_LIBS) -lpthread
test_test_scale_LDFLAGS = -no-install
if HAVE_OIIO
# the examples' image reader (C++, so linked with the C++ driver as vpstereo)
check_PROGRAMS += test/test_vp_image
TESTS += test/test_vp_image
test_test_vp_image_SOURCES = test/test_vp_image.c
test_test_vp_image_CPPFLAGS = $(AM_CPPFLAGS) -I$(top_srcdir)/examples
test_test_vp_image_LDADD = examples/libvpimage.la $(VP_TEST_LIBS)
test_test_vp_image_LDFLAGS = -no-install
nodist_EXTRA_test_test_vp_image_SOURCES = examples/cxxlink-dummy.cxx
endif
endif
EXTRA_DIST += doc/raycast.md
EXTRA_DIST += test/cmocka-tap.sh test/test_examples.sh test/test_amide.sh \
	test/test_vpstereo.sh test/test_order.sh \
	test/fuzz test/cmocka-filter.c

# ---------------------------------------------------------------------------
# Test data: test-data/ in the build tree, made before the tests run.
#   test-data/brainsmall.den   unpacked from test/data/brainsmall.den.gz
#   test-data/volpack-files/   brainsmall.rv, .oct, .cv of the original
#   test-data/volpack-images/  rendervolume-classified.pgm and the stereo
#                              references of the original
# The last two are made by test/mkref, built here against the installed
# original VolPack 1.0 (its volpack.h alone in test/orig-include, its
# libvolpack.a by full path; configure finds them), never against
# include/volpack.h.  test/data/README says what each file is.
#   test-data/stereo-before.raw  unpacked from test/data/stereo-before.raw.gz
EXTRA_DIST += test/data/README test/data/brainsmall.den.gz test/mkref.c \
	test/data/stereo-before.raw.gz test/mkbefore.c
if ENABLE_TESTS
check_DATA = test-data/stamp
endif

test-data/brainsmall.den: $(srcdir)/test/data/brainsmall.den.gz
	@$(MKDIR_P) test-data
	gzip -dc '$(srcdir)/test/data/brainsmall.den.gz' >$@.tmp
	@mv -f $@.tmp $@

test/mkref$(EXEEXT): $(srcdir)/test/mkref.c $(srcdir)/test/testutil.c \
		$(srcdir)/test/testutil.h
	@if test '$(VP_ORIG_OK)' != yes; then \
	  echo "make check needs the original VolPack 1.0 (header and libvolpack.a) to make the reference data in test-data/:" >&2; \
	  echo "  apt-get install libvolpack1-dev, then re-run configure (or set VP_ORIG_HEADER and VP_ORIG_LIB)." >&2; \
	  exit 1; fi
	@rm -rf test/orig-include && $(MKDIR_P) test/orig-include
	cp '$(VP_ORIG_HEADER)' test/orig-include/volpack.h
	$(CC) -std=gnu11 -O1 -ffp-contract=off -Itest/orig-include \
	  -I$(srcdir)/test -o $@ $(srcdir)/test/mkref.c \
	  $(srcdir)/test/testutil.c '$(VP_ORIG_LIB)' $(LIBM)

test-data/stereo-before.raw: $(srcdir)/test/data/stereo-before.raw.gz
	@$(MKDIR_P) test-data
	gzip -dc '$(srcdir)/test/data/stereo-before.raw.gz' >$@.tmp
	@mv -f $@.tmp $@

test-data/stamp: test-data/brainsmall.den test-data/stereo-before.raw \
		test/mkref$(EXEEXT)
	@rm -rf test-data/volpack-files test-data/volpack-images $@
	./test/mkref$(EXEEXT) test-data/brainsmall.den test-data
	@touch $@

TEST_EXTENSIONS = .sh
VALGRIND =
LOG_DRIVER = env AM_TAP_AWK='$(AWK)' $(SHELL) $(top_srcdir)/build-aux/tap-driver.sh
LOG_COMPILER = $(SHELL) $(top_srcdir)/test/cmocka-tap.sh $(VALGRIND)
# the shell test prints TAP itself
SH_LOG_DRIVER = $(LOG_DRIVER)
SH_LOG_COMPILER = $(SHELL)
AM_TESTS_ENVIRONMENT = \
	VP_TEST_DATA='$(abs_builddir)/test-data'; export VP_TEST_DATA; \
	VP_TEST_OUTDIR='$(abs_builddir)/test-output'; export VP_TEST_OUTDIR; \
	$(MKDIR_P) "$$VP_TEST_OUTDIR"; \
	VP_TOP_SRCDIR='$(abs_top_srcdir)'; export VP_TOP_SRCDIR; \
	VP_TOP_BUILDDIR='$(abs_top_builddir)'; export VP_TOP_BUILDDIR; \
	VP_LIBDIR='$(abs_top_builddir)/.libs'; export VP_LIBDIR; \
	VP_LIBTOOL='$(abs_top_builddir)/libtool'; export VP_LIBTOOL; \
	VP_ENABLE_SHARED='$(VP_ENABLE_SHARED)'; export VP_ENABLE_SHARED; \
	VP_ENABLE_STATIC='$(VP_ENABLE_STATIC)'; export VP_ENABLE_STATIC; \
	VP_HAVE_OIIO='$(VP_HAVE_OIIO)'; export VP_HAVE_OIIO; \
	VP_VALGRIND='$(VALGRIND)'; export VP_VALGRIND; \
	CC='$(CC)'; export CC; \
	VP_CFLAGS='$(CFLAGS)'; export VP_CFLAGS; \
	VP_CPPFLAGS='-I$(abs_top_srcdir)/include'; export VP_CPPFLAGS; \
	VP_LIBM='$(LIBM)'; export VP_LIBM;
if HAVE_OIIO
VP_HAVE_OIIO = yes
else
VP_HAVE_OIIO = no
endif

# "make check-order": every CMocka test program with its tests in reverse
# order (test/test_order.sh; "make check" does so for test_stereo only).
VP_ORDER_LIST = $(VP_UNIT_TESTS)
if HAVE_OIIO
VP_ORDER_LIST += test/test_vp_image
endif
check-order: $(check_PROGRAMS) $(check_DATA)
	@$(AM_TESTS_ENVIRONMENT) VP_ORDER_TESTS='$(VP_ORDER_LIST)'; \
	export VP_ORDER_TESTS; $(SHELL) $(srcdir)/test/test_order.sh | \
	  tee test-order.log; ! grep -q '^not ok' test-order.log
CLEANFILES += test-order.log

# "make check-valgrind": the tests under memcheck (definite leaks only: OIIO
# and its dependencies leave "possibly lost" blocks at exit).
check-valgrind:
	$(MAKE) $(AM_MAKEFLAGS) check \
	  VALGRIND='valgrind -q --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite'

# "make check" ends by saying how many test cases were skipped and why
# (check-skips, after the tests and check-api): each SKIP result line of
# the test logs, with the comment line the test printed before it.  Only
# what the README names as optional may skip (amide not installed, no
# shared library to load).
check-skips: check-TESTS check-api
	@$(AWK) 'FNR == 1 { why = "" } \
	  /^# / { why = $$0 } \
	  /^SKIP: / { n++; line[n] = $$0; reason[n] = why } \
	  /^(PASS|FAIL|SKIP|XFAIL|XPASS|ERROR): / { why = "" } \
	  END { printf "check-skips: %d test case%s skipped\n", n, n == 1 ? "" : "s"; \
	    for (i = 1; i <= n; i++) { print "  " line[i]; \
	      if (reason[i] != "") print "    " reason[i] } }' \
	  /dev/null $(TEST_LOGS)

# "make check" also checks the API contract (check-api):
#  - src/libvolpack.map and doc/Makefile.inc list exactly the functions of
#    include/volpack.h;
#  - the built libvolpack.so exports exactly those, has SONAME
#    libvolpack.so.1 and needs only libm and libc.
check-local: check-api check-skips check-fp-contract

# "make check" also checks that C files compiled as the library's are (the
# same compile line, CFLAGS included) round a * b before adding c: with
# a = 1 + 2^-27, b = 1 - 2^-27, c = -1, a * b rounds to 1 and the sum is 0;
# a fused multiply-add gives -2^-54.  The bit-exact tests need the former.
check-fp-contract:
	@rm -f fp-contract-check$(EXEEXT); \
	printf '%s\n' '#include <stdio.h>' \
	  'volatile double a = 1.0 + 0x1p-27, b = 1.0 - 0x1p-27, c = -1.0;' \
	  'double f(double x, double y, double z) { return x * y + z; }' \
	  'int main(void) { double r = f(a, b, c); volatile double s = a * b; s += c;' \
	  '  if (r != 0.0 || s != 0.0) { printf("%a %a\n", r, s); return 1; } return 0; }' \
	  >fp-contract-check.c; \
	if $(CC) $(DEFS) $(DEFAULT_INCLUDES) $(AM_CPPFLAGS) $(CPPFLAGS) \
	     $(AM_CFLAGS) $(CFLAGS) $(LDFLAGS) -o fp-contract-check$(EXEEXT) \
	     fp-contract-check.c $(LIBM) && ./fp-contract-check$(EXEEXT); then \
	  echo "check-fp-contract: OK (no fused multiply-add with these CFLAGS)"; \
	  rm -f fp-contract-check.c fp-contract-check$(EXEEXT); \
	else \
	  echo "check-fp-contract: the compiler fuses a * b + c with CFLAGS='$(CFLAGS)':" >&2; \
	  echo "  the bit-exact tests need -ffp-contract=off (drop -ffp-contract=fast from CFLAGS)." >&2; \
	  rm -f fp-contract-check.c fp-contract-check$(EXEEXT); exit 1; \
	fi
check-api: $(lib_LTLIBRARIES)
	@set -e; fail=0; tmp=api-check.tmp; rm -rf $$tmp; mkdir $$tmp; \
	$(SED) -n 's/^.*[^A-Za-z0-9_]\(vp[A-Za-z0-9_]*\) ANSI_ARGS.*$$/\1/p' \
	  $(srcdir)/include/volpack.h | LC_ALL=C sort -u >$$tmp/header; \
	$(SED) -n 's/^ *\(vp[A-Za-z0-9_]*\);.*$$/\1/p' \
	  $(srcdir)/src/libvolpack.map | LC_ALL=C sort -u >$$tmp/map; \
	$(SED) -n 's/^.*doc\/\(vp[A-Za-z0-9_]*\)\.3.*$$/\1/p' \
	  $(srcdir)/doc/Makefile.inc | LC_ALL=C sort -u >$$tmp/man; \
	n=`wc -l <$$tmp/header`; \
	if ! cmp -s $$tmp/header $$tmp/map; then \
	  echo "check-api: src/libvolpack.map differs from include/volpack.h:"; \
	  diff $$tmp/header $$tmp/map || :; fail=1; fi; \
	if ! cmp -s $$tmp/header $$tmp/man; then \
	  echo "check-api: doc/Makefile.inc differs from include/volpack.h:"; \
	  diff $$tmp/header $$tmp/man || :; fail=1; fi; \
	so=.libs/libvolpack.so.1; \
	if test -f $$so; then \
	  $(NM) -D --defined-only $$so | \
	    $(AWK) '$$2 ~ /^[A-Z]$$/ {print $$3}' | LC_ALL=C sort -u >$$tmp/so; \
	  if ! cmp -s $$tmp/header $$tmp/so; then \
	    echo "check-api: $$so exports other symbols than include/volpack.h declares:"; \
	    diff $$tmp/header $$tmp/so || :; fail=1; fi; \
	  $(OBJDUMP) -p $$so >$$tmp/dyn; \
	  if ! grep -q 'SONAME *libvolpack\.so\.1$$' $$tmp/dyn; then \
	    echo "check-api: $$so has no SONAME libvolpack.so.1"; fail=1; fi; \
	  bad=`$(AWK) '$$1 == "NEEDED" && $$2 !~ /^lib[mc]\.so\./ && $$2 !~ /^lib(a|ub|l|t)san\.so\./ {print $$2}' $$tmp/dyn`; \
	  if test -n "$$bad"; then \
	    echo "check-api: $$so needs more than libm and libc:" $$bad; fail=1; fi; \
	fi; \
	rm -rf $$tmp; \
	if test $$fail = 0; then echo "check-api: OK ($$n public functions)"; fi; \
	exit $$fail

clean-local:
	-rm -rf test-output api-check.tmp test-data test/orig-include test/mkref$(EXEEXT)

# Files and folders other people may add; distributed when present.
dist-hook:
	@for d in test/corpus test/data test/ref; do \
	  if test -d '$(srcdir)/'$$d; then \
	    $(MKDIR_P) '$(distdir)/'$$d && \
	    cp -pR '$(srcdir)/'$$d/. '$(distdir)/'$$d/ || exit 1; \
	  fi; \
	done; \
	for f in '$(srcdir)'/doc/*.md '$(srcdir)'/examples/README*; do \
	  if test -f "$$f"; then \
	    d=`echo "$$f" | $(SED) 's|^.*/\([^/]*\)/[^/]*$$|\1|'`; \
	    $(MKDIR_P) '$(distdir)/'$$d && cp -p "$$f" '$(distdir)/'$$d/ || exit 1; \
	  fi; \
	done

EXTRA_DIST += README.md autogen.sh

.PHONY: bench demo check-api check-skips check-valgrind check-order \
	check-fp-contract
