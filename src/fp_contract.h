/*
 * fp_contract.h: no contraction of a * b + c into a fused multiply-add in
 * the library, whatever the compiler's flags.  The bit-exact tests (stereo
 * eyes equal to mono renders, the same image on every architecture and
 * with every -march) need every product rounded before it is added.
 *
 * Makefile.am puts -ffp-contract=off into AM_CFLAGS, but a user's CFLAGS
 * come after it on the compile line, so CFLAGS='-ffp-contract=fast' (or a
 * GNU C default) would undo it; this header is force-included into every C
 * file (-include, AM_CFLAGS), and GCC's pragma outranks the command line.
 * Clang obeys its pragma unless -ffp-contract=fast is given; configure
 * appends -ffp-contract=off to CFLAGS for that, and "make check"
 * (check-fp-contract) fails if the compile line still fuses.
 */
#ifndef VP_FP_CONTRACT_H
#define VP_FP_CONTRACT_H

#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#pragma clang fp contract(off)
#elif defined(__GNUC__)
#pragma GCC optimize ("fp-contract=off")
#endif

#endif /* VP_FP_CONTRACT_H */
