dnl configure.ac for volpack-stereo: a drop-in replacement for VolPack 1.0
dnl plus He-Kaufman stereo rendering.  See README.md.
AC_PREREQ([2.69])
AC_INIT([volpack-stereo], [1.1.0], [], [volpack-stereo])
dnl Fail at autoreconf time (not with a shell syntax error at configure
dnl time) if autoconf-archive or pkg.m4 is missing: an unexpanded AX_ or
dnl PKG_ macro would otherwise be left in configure as plain text.
m4_pattern_forbid([^AX_])
m4_pattern_forbid([^_?PKG_[A-Z_]+$])
AC_CONFIG_SRCDIR([include/volpack.h])
AC_CONFIG_AUX_DIR([build-aux])
AC_CONFIG_MACRO_DIRS([m4])
AC_CONFIG_HEADERS([config.h])
AC_REQUIRE_AUX_FILE([tap-driver.sh])
AM_INIT_AUTOMAKE([1.16 foreign subdir-objects -Wall -Werror])
AM_SILENT_RULES([yes])

AC_PROG_CC
dnl No fused multiply-add in the library (the bit-exact tests): after the
dnl user's CFLAGS, so that none of them undoes it (src/fp_contract.h does
dnl the same by pragma, for CFLAGS given to make).
AC_MSG_CHECKING([whether $CC accepts -ffp-contract=off])
vp_save_CFLAGS=$CFLAGS
CFLAGS="$CFLAGS -ffp-contract=off"
AC_COMPILE_IFELSE([AC_LANG_PROGRAM([], [])],
  [AC_MSG_RESULT([yes])],
  [AC_MSG_RESULT([no])
   CFLAGS=$vp_save_CFLAGS])
AC_PROG_CXX
AC_PROG_AWK
AC_PROG_SED
AM_PROG_AR
LT_INIT
LT_LIB_M
# POSIX threads (VP_NUM_THREADS); in libc itself on glibc 2.34 and later
AC_SEARCH_LIBS([pthread_create], [pthread], [],
  [AC_MSG_ERROR([POSIX threads (pthread_create) are required])])
PKG_PROG_PKG_CONFIG
PKG_INSTALLDIR

dnl libtool version of libvolpack: current:revision:age = 1:1:0 gives the
dnl file libvolpack.so.1.0.1 with SONAME libvolpack.so.1, as Debian's
dnl VolPack 1.0b3 (drop-in: existing binaries load this library).
AC_SUBST([VP_LT_VERSION], [1:1:0])

dnl ------------------------------------------------------------------
dnl OpenImageIO: only for the example programs (examples/vp_image.cpp),
dnl never for libvolpack itself (the library links only libm, and OIIO's
dnl dependencies would bring C++ and their own leaks into every user).
AC_ARG_WITH([oiio],
  [AS_HELP_STRING([--without-oiio],
     [do not build the example programs that write images through
      OpenImageIO (default: required)])],
  [], [with_oiio=yes])
have_oiio=no
AS_IF([test "x$with_oiio" != xno],
  [PKG_CHECK_MODULES([OIIO], [OpenImageIO >= 2.0], [have_oiio=yes],
     [AC_MSG_ERROR([OpenImageIO (pkg-config OpenImageIO) not found: $OIIO_PKG_ERRORS
On Debian: apt-get install libopenimageio-dev.  Or configure --without-oiio
to skip the demo program.])])])
AS_IF([test "x$have_oiio" = xyes],
  [AC_DEFINE([HAVE_OIIO], [1], [Define if OpenImageIO is available])
   AX_CXX_COMPILE_STDCXX([17], [noext], [mandatory])])
AM_CONDITIONAL([HAVE_OIIO], [test "x$have_oiio" = xyes])

dnl ------------------------------------------------------------------
dnl Tests: CMocka is required unless --disable-tests, so that "make check"
dnl can never pass having run nothing (a missing CMocka must not quietly
dnl leave the test binaries out).
AC_ARG_ENABLE([tests],
  [AS_HELP_STRING([--disable-tests],
     [do not build the CMocka unit tests (default: enabled, cmocka required)])],
  [], [enable_tests=yes])
AS_IF([test "x$enable_tests" != xno],
  [PKG_CHECK_MODULES([CMOCKA], [cmocka >= 1.1], [],
     [AC_MSG_ERROR([cmocka (pkg-config cmocka) not found: $CMOCKA_PKG_ERRORS
On Debian: apt-get install libcmocka-dev.  Or configure --disable-tests.])])])
AM_CONDITIONAL([ENABLE_TESTS], [test "x$enable_tests" != xno])

dnl ------------------------------------------------------------------
dnl The original VolPack 1.0 (Debian package libvolpack1-dev): "make
dnl check" builds test/mkref against its header and static library to make
dnl the reference files and images the tests compare against.  Not needed
dnl to build; "make check" stops with a message when it is missing.
AC_ARG_VAR([VP_ORIG_HEADER],
  [volpack.h of the original VolPack 1.0 (default: /usr/include/volpack.h)])
AC_ARG_VAR([VP_ORIG_LIB],
  [libvolpack.a of the original VolPack 1.0 (default: searched in
   /usr/lib/MULTIARCH and /usr/lib)])
AC_MSG_CHECKING([for the original VolPack 1.0 (for make check)])
AS_IF([test "x$VP_ORIG_HEADER" = x],
  [VP_ORIG_HEADER=/usr/include/volpack.h])
AS_IF([test "x$VP_ORIG_LIB" = x],
  [vp_multiarch=`$CC -print-multiarch 2>/dev/null`
   for vp_lib in ${vp_multiarch:+/usr/lib/$vp_multiarch/libvolpack.a} \
                 /usr/lib64/libvolpack.a /usr/lib/libvolpack.a; do
     AS_IF([test -f "$vp_lib"], [VP_ORIG_LIB=$vp_lib; break])
   done])
vp_orig_ok=no
AS_IF([test -f "$VP_ORIG_HEADER" && test -f "$VP_ORIG_LIB"],
  [AS_IF([grep -q vpRenderStereo "$VP_ORIG_HEADER"],
     [AC_MSG_RESULT([no ($VP_ORIG_HEADER is this library's header)])],
     [vp_orig_ok=yes
      AC_MSG_RESULT([$VP_ORIG_HEADER, $VP_ORIG_LIB])])],
  [AC_MSG_RESULT([no (make check needs it: apt-get install libvolpack1-dev)])])
AS_IF([test "x$vp_orig_ok" = xno], [VP_ORIG_LIB=])
AC_SUBST([VP_ORIG_OK], [$vp_orig_ok])

dnl for test/test_examples.sh: is there a shared libvolpack to link against?
AC_SUBST([VP_ENABLE_SHARED], [$enable_shared])
AC_SUBST([VP_ENABLE_STATIC], [$enable_static])

AC_CONFIG_FILES([Makefile volpack.pc])
AC_OUTPUT

AC_MSG_NOTICE([
  volpack-stereo $PACKAGE_VERSION
    prefix:         $prefix
    shared, static: $enable_shared, $enable_static
    C compiler:     $CC $CFLAGS
    OpenImageIO:    $have_oiio (examples only)
    tests:          $enable_tests
    VolPack 1.0:    $vp_orig_ok (for make check)
])
