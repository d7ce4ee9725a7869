/* forces_instance.h: instantiate the two pair loops for one scheme combination (included by forces.c only,
 * once per combination of schemes.def through the Makefile's build/gen/schemes_combos.h).
 * The includer defines the prefixes FL_K (kernel), FL_V (viscosity), FL_B (boundary), FL_D (density); this
 * file derives the names forces_<K>_<V>_<B>_<D> (gather, forces_loop.h), sym_<...> (each pair once,
 * forces_pairs.h) and their per-particle functions, and includes both loops, which call the hooks of the
 * four parts (schemes.h) through FL_KERN, FL_VISC, FL_BOUND, FL_DENS. */
#define FL_CAT2_(a, b) a##b
#define FL_CAT_(a, b) FL_CAT2_(a, b)
#define FL_COMBO_(k, v, b, d) k##_##v##_##b##_##d
#define FL_COMBO(k, v, b, d) FL_COMBO_(k, v, b, d)
#define FL_SUFFIX FL_COMBO(FL_K, FL_V, FL_B, FL_D)
#define FL_KERN(hook) SCHEME_HOOK(FL_K, hook)
#define FL_VISC(hook) SCHEME_HOOK(FL_V, hook)
#define FL_BOUND(hook) SCHEME_HOOK(FL_B, hook)
#define FL_DENS(hook) SCHEME_HOOK(FL_D, hook)
/* one smoothing length (FL_VARH 0): the pair's h is the evaluation's, kc.h */
#define FL_VARH 0
#define FL_PAIR_H(hj) const double hij = h, invhij = invh, eta2ij = eta2
#define FL_NAME FL_CAT_(forces_, FL_SUFFIX)
#define FL_NAME_I FL_CAT_(pair_, FL_SUFFIX)
#define FL_SYM FL_CAT_(sym_, FL_SUFFIX)
#define FL_SYM_I FL_CAT_(sympair_, FL_SUFFIX)
#include "forces_loop.h"
#include "forces_pairs.h"
#undef FL_SYM
#undef FL_SYM_I
#undef FL_NAME
#undef FL_NAME_I
#undef FL_PAIR_H
#undef FL_VARH
/* per-particle smoothing lengths (FL_VARH 1, refine.c): h_ij = (h_i + h_j) / 2 per pair, which the hooks that
 * scale with h take as their h argument (the support, Eq. 14's mu, the delta-SPH coefficient) */
#define FL_VARH 1
#define FL_PAIR_H(hj)                                                                                          \
    const double hij = 0.5 * (hi + (hj)), invhij = 1.0 / hij, eta2ij = 0.01 * hij * hij
#define FL_NAME FL_CAT_(forcesvh_, FL_SUFFIX)
#define FL_NAME_I FL_CAT_(pairvh_, FL_SUFFIX)
#define FL_SYM FL_CAT_(symvh_, FL_SUFFIX)
#define FL_SYM_I FL_CAT_(sympairvh_, FL_SUFFIX)
#include "forces_loop.h"
#include "forces_pairs.h"
#undef FL_PAIR_H
#undef FL_VARH
#undef FL_KERN
#undef FL_VISC
#undef FL_BOUND
#undef FL_DENS
#undef FL_SYM
#undef FL_SYM_I
#undef FL_NAME
#undef FL_NAME_I
#undef FL_SUFFIX
#undef FL_COMBO
#undef FL_COMBO_
#undef FL_CAT_
#undef FL_CAT2_
