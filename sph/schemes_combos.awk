# schemes_combos.awk: the pair-loop instantiations, one block per kernel x viscosity x boundary x density of
# sph/schemes.def (the Makefile writes build/gen/schemes_combos.h with it; forces.c includes that file twice,
# with FL_TEMPLATE the loops' template and the table row's).
/^SCHEME\(/ {
    line = $0
    sub(/^SCHEME\(/, "", line)
    sub(/\).*$/, "", line)
    split(line, f, /[ ,]+/) # f[1] group, f[2] enum, f[3] "scene name", f[4] prefix
    g = f[1]
    n[g]++
    E[g, n[g]] = f[2]
    P[g, n[g]] = f[4]
}
END {
    print "/* schemes_combos.h: generated from sph/schemes.def by sph/schemes_combos.awk (make); not committed */"
    if (!n["KERNEL"] || !n["VISCOSITY"] || !n["BOUNDARY"] || !n["DENSITY"]) {
        print "schemes_combos.awk: sph/schemes.def lacks a KERNEL, VISCOSITY, BOUNDARY or DENSITY entry" > "/dev/stderr"
        exit 1
    }
    for (a = 1; a <= n["KERNEL"]; a++)
        for (b = 1; b <= n["VISCOSITY"]; b++)
            for (c = 1; c <= n["BOUNDARY"]; c++)
                for (d = 1; d <= n["DENSITY"]; d++) {
                    printf "#define FL_K %s\n#define FL_KE %s\n", P["KERNEL", a], E["KERNEL", a]
                    printf "#define FL_V %s\n#define FL_VE %s\n", P["VISCOSITY", b], E["VISCOSITY", b]
                    printf "#define FL_B %s\n#define FL_BE %s\n", P["BOUNDARY", c], E["BOUNDARY", c]
                    printf "#define FL_D %s\n#define FL_DE %s\n", P["DENSITY", d], E["DENSITY", d]
                    print "#include FL_TEMPLATE"
                    print "#undef FL_K\n#undef FL_KE\n#undef FL_V\n#undef FL_VE\n#undef FL_B\n#undef FL_BE\n#undef FL_D\n#undef FL_DE"
                }
}
