/* forces_instance.h: instantiate the two pair loops for one scheme combination (included by forces.c only).
 * The includer defines FL_SUFFIX, FL_LAMINAR (0/1), FL_DELTA (0/1) and the kernel's FL_F; this file derives the
 * function names forces_<suffix> (gather, forces_loop.h), sym_<suffix> (each pair once, forces_pairs.h) and their
 * pair functions, includes both loops, and undefines everything but FL_F. */
#define FL_CAT2_(a, b) a##b
#define FL_CAT_(a, b) FL_CAT2_(a, b)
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
#undef FL_CAT_
#undef FL_CAT2_
#undef FL_SUFFIX
#undef FL_LAMINAR
#undef FL_DELTA
