#!/bin/sh
# autogen.sh: generate configure and Makefile.in from a git checkout.
# Needs autoconf, automake, libtool, autoconf-archive and pkgconf
# (Debian: apt-get install autoconf automake libtool autoconf-archive pkgconf).
set -e
cd "$(dirname "$0")"
for tool in autoreconf libtoolize pkg-config; do
    if ! command -v "$tool" >/dev/null 2>&1; then
        echo "autogen.sh: $tool not found; install autoconf, automake, libtool, autoconf-archive and pkgconf" >&2
        exit 1
    fi
done
mkdir -p m4
exec autoreconf -fi "$@"
