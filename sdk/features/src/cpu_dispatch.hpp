#pragma once
// Run-time choice of an AVX2 build of the hot functions: GCC function multi-versioning on x86-64
// Linux (an ifunc, resolved once by the dynamic loader); the library itself stays baseline x86-64
// (SSE2), and other compilers and targets get the baseline code only. The clones differ only in
// instruction encoding (3-operand VEX, fewer register copies) and in the width of the loops the
// compiler vectorises: "avx2" does not enable FMA and nothing is reassociated, so both clones give
// bit-identical results.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define GRIDLIGHT_SURF_CLONES __attribute__((target_clones("avx2", "default")))
// The same, with everything the function calls inlined into each clone (flatten), so that the
// callees, which are not cloned themselves, get the AVX2 encoding too.
#define GRIDLIGHT_SURF_CLONES_FLATTEN __attribute__((target_clones("avx2", "default"), flatten))
#else
#define GRIDLIGHT_SURF_CLONES
#define GRIDLIGHT_SURF_CLONES_FLATTEN
#endif
