dnl configure.ac for volpack-stereo: a drop-in replacement for VolPack 1.0
dnl plus He-Kaufman stereo rendering.  See README.md and
dnl ../shared/reference/build-notes.md (pitfalls P1-P17) for the reasons
dnl behind the choices below.
AC_PREREQ([2.69])
AC_INIT([volpack-stereo], [1.1.0], [], [volpack-stereo])
dnl Fail at autoreconf time (not with a shell syntax error at configure
dnl time) if autoconf-archive or pkg.m4 is missing (P12).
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
dnl never for libvolpack itself (P17).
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
dnl can never pass having run nothing (P14).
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
dnl Shared test data (brainsmall.den and the VolPack reference images):
dnl the folder "shared" beside the source tree, unless VOLPACK_SHARED says
dnl otherwise.  Made absolute here so VPATH builds and distcheck find it.
AC_ARG_VAR([VOLPACK_SHARED],
  [folder with data/brainsmall.den and reference/ (default: SRCDIR/../shared)])
AS_IF([test "x$VOLPACK_SHARED" = x],
  [vp_abs_srcdir=`cd "$srcdir" && pwd`
   VOLPACK_SHARED="$vp_abs_srcdir/../shared"
   AS_IF([test -d "$VOLPACK_SHARED"],
     [VOLPACK_SHARED=`cd "$VOLPACK_SHARED" && pwd`])])
AC_MSG_CHECKING([for the shared test data])
AS_IF([test -f "$VOLPACK_SHARED/data/brainsmall.den"],
  [AC_MSG_RESULT([$VOLPACK_SHARED])],
  [AC_MSG_RESULT([not found in $VOLPACK_SHARED (tests that need it will skip)])])

dnl for test/test_examples.sh: is there a shared libvolpack to link against?
AC_SUBST([VP_ENABLE_SHARED], [$enable_shared])
AC_SUBST([VP_ENABLE_STATIC], [$enable_static])

AC_CONFIG_FILES([Makefile volpack.pc])
AC_OUTPUT

AC_MSG_NOTICE([
  volpack-stereo $PACKAGE_VERSION
    prefix:         $prefix
    shared/static:  $enable_shared/$enable_static
    C compiler:     $CC $CFLAGS
    OpenImageIO:    $have_oiio (examples only)
    tests:          $enable_tests
    shared data:    $VOLPACK_SHARED
])
