/* forces_table.h: one row of forces.c's table of pair loops, for the combination forces_instance.h
 * instantiated (the includer defines FL_K, FL_V, FL_B, FL_D and the enums FL_KE, FL_VE, FL_BE, FL_DE) */
#define FL_ROW_(k, v, b, d)                                                                                    \
    {FL_KE, FL_VE, FL_BE, FL_DE, sym_##k##_##v##_##b##_##d, forces_##k##_##v##_##b##_##d,                     \
     symvh_##k##_##v##_##b##_##d, forcesvh_##k##_##v##_##b##_##d},
#define FL_ROW(k, v, b, d) FL_ROW_(k, v, b, d)
FL_ROW(FL_K, FL_V, FL_B, FL_D)
#undef FL_ROW
#undef FL_ROW_
