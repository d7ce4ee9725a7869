// Sharp-crested weir of Lodomez et al. (2014): the one source of geometry for the SPH and the OpenFOAM models.
// Coordinates [m]: origin at the crest (upstream edge of the plate top), x downstream, y up.
// Override any parameter with: gmsh -setnumber NAME VALUE (or gmsh.onelab.setNumber / -setnumber in the API).
// Physical names are the OpenFOAM patch names and the SPH boundary names:
//   inlet (upstream end), outlet (open bottom of the downstream region, the jet leaves through it),
//   atmosphere (top and downstream side, open to air), walls (reservoir floor), weir (the plate),
//   and in 3D frontAndBack (the two faces of the one-cell-thick slab) and the volume "fluid".
SetFactory("Built-in");

DefineConstant[
  P       = {2.8,   Name "Parameters/P weir height above the reservoir floor [m]"},
  L_res   = {5.0,   Name "Parameters/L_res reservoir length upstream of the plate [m]"},
  t_plate = {0.002, Name "Parameters/t_plate plate thickness at the crest [m] (0 in the 3D mesh: a baffle)"},
  x_down  = {1.6,   Name "Parameters/x_down downstream extent of the domain from the crest [m]"},
  y_top   = {0.9,   Name "Parameters/y_top top of the domain above the crest [m]"},
  x_gauge = {-1.5,  Name "Parameters/x_gauge head-gauge station (the paper: 1.5 m upstream) [m]"},
  width   = {0.2,   Name "Parameters/width flume width, the 3D slab thickness [m]"},
  lc      = {0.04,  Name "Parameters/lc target cell size [m]"},
  dim3    = {0,     Name "Parameters/dim3 0: 2D model (physical curves), 1: one-cell-thick 3D slab"}
];
DefineConstant[
  y_down  = {-P,    Name "Parameters/y_down level of the open downstream bottom (outlet) [m]; -P: the full fall"}
];

DefineConstant[
  lc_far   = {4*lc,   Name "Parameters/lc_far largest cell far from the free surface and the jet (3D mesh) [m]"},
  lc_plate = {lc/2,   Name "Parameters/lc_plate width of the cells beside the plate (3D mesh) [m]"},
  grow     = {1.15,   Name "Parameters/grow size ratio of neighbouring cells where the 3D mesh is graded [-]"}
];
DefineConstant[
  lc_jet   = {2*lc,   Name "Parameters/lc_jet largest cell downstream of the plate, where the nappe falls (3D mesh) [m]"}
];

If (dim3 == 0)
  // Outline, counter-clockwise, the plate being a notch of width t_plate between the two regions.
  If (t_plate <= 0)
    Error("weir.geo: the 2D outline needs t_plate > 0 (got %g); t_plate = 0 is the 3D mesh's baffle", t_plate);
  EndIf
  Point(1) = {-L_res, -P,     0, lc};
  Point(2) = {0,      -P,     0, lc};
  Point(3) = {0,       0,     0, lc};   // the crest
  Point(4) = {t_plate, 0,     0, lc};
  Point(5) = {t_plate, y_down, 0, lc};
  Point(6) = {x_down,  y_down, 0, lc};
  Point(7) = {x_down,  y_top,  0, lc};
  Point(8) = {-L_res,  y_top,  0, lc};

  Line(1) = {1, 2};   // reservoir floor        -> walls
  Line(2) = {2, 3};   // plate, upstream face   -> weir
  Line(3) = {3, 4};   // plate, crest           -> weir
  Line(4) = {4, 5};   // plate, downstream face -> weir
  Line(5) = {5, 6};   // open bottom downstream -> outlet
  Line(6) = {6, 7};   // downstream side        -> atmosphere
  Line(7) = {7, 8};   // top                    -> atmosphere
  Line(8) = {8, 1};   // upstream end           -> inlet
  Curve Loop(1) = {1, 2, 3, 4, 5, 6, 7, 8};
  Plane Surface(1) = {1};

  Physical Curve("walls") = {1};
  Physical Curve("weir") = {2, 3, 4};
  Physical Curve("outlet") = {5};
  Physical Curve("atmosphere") = {6, 7};
  Physical Curve("inlet") = {8};
  Physical Surface("fluid") = {1};
Else
  // One-cell-thick slab of hexahedra for OpenFOAM: 13 structured (transfinite, recombined) blocks whose
  // faces are all aligned with x and y. Cells are lc high in the band above the crest (y in [0, y_top]:
  // the free surface, the nappe, the crest), lc_plate wide beside the plate, and grow geometrically
  // (ratio grow) away from the crest, in x up to the inlet and down to x_down, in y down to the floor and
  // the outlet, up to lc_far (downstream of the plate, where the nappe falls, up to lc_jet). Blocks, x: [-L_res, -Gxu] uniform, [-Gxu, 0] graded, [0, t_plate] the crest
  // column (one cell), [t_plate, t_plate + Gxd] graded, [.., x_down] uniform;
  // y upstream: [-P, -Gyu] uniform, [-Gyu, 0] graded, [0, y_top] uniform lc; downstream the same with y_down.
  // t_plate = 0: a zero-thickness plate (a baffle): no crest column; above the crest the upstream and the
  // downstream blocks share the line x = 0, below it each side has its own (two coincident walls), so the
  // cells at the crest are lc_plate wide instead of t_plate.
  If (y_down >= 0 || lc_far < lc || lc_jet < lc || lc_plate <= 0 || grow < 1.0 || t_plate < 0)
    Error("weir.geo: need y_down < 0, lc_far >= lc, lc_jet >= lc, lc_plate > 0, grow >= 1, t_plate >= 0 (got y_down=%g lc_far=%g lc_jet=%g lc_plate=%g grow=%g t_plate=%g)", y_down, lc_far, lc_jet, lc_plate, grow, t_plate);
  EndIf
  baffle = (t_plate == 0);
  gr = grow; If (gr < 1.000001) gr = 1.000001; EndIf
  // graded run from size a to size lc_far: n cells, length a (gr^n - 1)/(gr - 1), at most 0.6 of the side
  nxg = Ceil(Log(lc_far/lc_plate)/Log(gr)); If (nxg < 1) nxg = 1; EndIf
  nyg = Ceil(Log(lc_far/lc)/Log(gr));       If (nyg < 1) nyg = 1; EndIf
  Gx = lc_plate*(gr^nxg - 1)/(gr - 1);
  Gy = lc*(gr^nyg - 1)/(gr - 1);
  // downstream of the plate (the nappe) the cells grow up to lc_jet instead of lc_far
  nxgd = Ceil(Log(lc_jet/lc_plate)/Log(gr)); If (nxgd < 1) nxgd = 1; EndIf
  nygd = Ceil(Log(lc_jet/lc)/Log(gr));       If (nygd < 1) nygd = 1; EndIf
  Gxj = lc_plate*(gr^nxgd - 1)/(gr - 1);
  Gyj = lc*(gr^nygd - 1)/(gr - 1);
  Gxu = Min(Gx, 0.6*L_res);  Gxd = Min(Gxj, 0.6*(x_down - t_plate));
  Gyu = Min(Gy, 0.6*P);      Gyd = Min(Gyj, 0.6*(-y_down));
  // the built-in kernel merges lines with the same ends (Geometry.AutoCoherence, which the extrusion needs):
  // the baffle's two faces stay apart only where the two sides are graded differently below the crest
  If (baffle && Gyu == Gyd)
    Error("weir.geo: a baffle (t_plate = 0) needs the cells below the crest graded differently on its two sides (lc_jet < lc_far; got lc_jet=%g lc_far=%g): else its two faces merge and the plate vanishes", lc_jet, lc_far);
  EndIf
  X0 = -L_res; X1 = -Gxu; X2 = 0; X3 = t_plate; X4 = t_plate + Gxd; X5 = x_down;
  Y0 = -P; Y1 = -Gyu; Y2 = 0; Y3 = y_top; D0 = y_down; D1 = -Gyd;
  // upstream points 100 + 10 i + j (x: X0 X1 X2, y: Y0 Y1 Y2 Y3); downstream 200 + 10 i + j (x: X3 X4 X5, y: D0 D1 Y2 Y3)
  xu[] = {X0, X1, X2}; yu[] = {Y0, Y1, Y2, Y3};
  xd[] = {X3, X4, X5}; yd[] = {D0, D1, Y2, Y3};
  For i In {0:2}
    For j In {0:3}
      Point(100 + 10*i + j) = {xu[i], yu[j], 0, lc};
      If (!baffle || i > 0 || j < 2)
        Point(200 + 10*i + j) = {xd[i], yd[j], 0, lc};
      EndIf
    EndFor
  EndFor
  // the downstream blocks' corners at the crest and above it: their own points, or (baffle) the upstream ones
  c2 = 202; c3 = 203;
  If (baffle) c2 = 122; c3 = 123; EndIf
  // horizontal lines: 1000 + 10 i + j upstream, 1020 + j crest, 2000 + 10 i + j downstream;
  // vertical lines: 1100 + 10 i + j upstream, 2100 + 10 i + j downstream (j: the row below).
  // Graded lines start at their fine end (Progression grows along the line).
  For j In {0:3}
    Line(1000 + j) = {100 + j, 110 + j};          // X0 -> X1, uniform
    Line(1010 + j) = {120 + j, 110 + j};          // X2 -> X1, graded (fine at the plate)
    If (j < 2) Line(2000 + j) = {200 + j, 210 + j}; EndIf // X3 -> X4, graded (fine at the plate)
    Line(2010 + j) = {210 + j, 220 + j};          // X4 -> X5, uniform
  EndFor
  Line(2002) = {c2, 212};
  Line(2003) = {c3, 213};
  If (!baffle)
    Line(1022) = {122, 202};                      // the crest (plate top)
    Line(1023) = {123, 203};                      // top of the crest column
  EndIf
  For i In {0:2}
    Line(1100 + 10*i) = {100 + 10*i, 101 + 10*i}; // Y0 -> Y1, uniform
    Line(1101 + 10*i) = {102 + 10*i, 101 + 10*i}; // Y2 -> Y1, graded (fine at crest level)
    Line(1102 + 10*i) = {102 + 10*i, 103 + 10*i}; // Y2 -> Y3, uniform lc
    Line(2100 + 10*i) = {200 + 10*i, 201 + 10*i}; // D0 -> D1, uniform
    If (i > 0)
      Line(2101 + 10*i) = {202 + 10*i, 201 + 10*i}; // Y2 -> D1, graded
      Line(2102 + 10*i) = {202 + 10*i, 203 + 10*i}; // Y2 -> Y3, uniform lc
    EndIf
  EndFor
  Line(2101) = {c2, 201};                         // the plate's downstream face, graded
  If (!baffle) Line(2102) = {202, 203}; EndIf     // baffle: the line 1122 is shared
  Transfinite Curve{1000:1003} = Ceil((L_res - Gxu)/lc_far) + 1;
  Transfinite Curve{1010:1013} = nxg + 1 Using Progression gr;
  Transfinite Curve{2000:2003} = nxgd + 1 Using Progression gr;
  Transfinite Curve{2010:2013} = Ceil((x_down - t_plate - Gxd)/lc_jet) + 1;
  If (!baffle) Transfinite Curve{1022, 1023} = 2; EndIf
  Transfinite Curve{1100, 1110, 1120} = Ceil((P - Gyu)/lc_far) + 1;
  Transfinite Curve{1101, 1111, 1121} = nyg + 1 Using Progression gr;
  Transfinite Curve{2101, 2111, 2121} = nygd + 1 Using Progression gr;
  Transfinite Curve{1102, 1112, 1122, 2112, 2122} = Ceil(y_top/lc) + 1;
  If (!baffle) Transfinite Curve{2102} = Ceil(y_top/lc) + 1; EndIf
  Transfinite Curve{2100, 2110, 2120} = Ceil((-y_down - Gyd)/lc_jet) + 1;
  // blocks, each loop starting with its bottom side (so the extruded laterals come bottom, right, top, left)
  // upstream (i, j): surface 10 + 3 i + j; crest: 16; downstream (i, j): 17 + 3 i + j
  sv[] = {1, -1, 1};                               // vertical line direction per row: up, down, up
  For j In {0:2}
    lft = 2100 + j; If (baffle && j == 2) lft = 1122; EndIf
    Curve Loop(10 + j) = {1000 + j, sv[j]*(1110 + j), -(1001 + j), -sv[j]*(1100 + j)};
    Curve Loop(13 + j) = {-(1010 + j), sv[j]*(1120 + j), 1011 + j, -sv[j]*(1110 + j)};
    Curve Loop(17 + j) = {2000 + j, sv[j]*(2110 + j), -(2001 + j), -sv[j]*lft};
    Curve Loop(20 + j) = {2010 + j, sv[j]*(2120 + j), -(2011 + j), -sv[j]*(2110 + j)};
  EndFor
  sf[] = {10:15};
  If (!baffle)
    Curve Loop(16) = {1022, 2102, -1023, -1122};
    sf[] += 16;
  EndIf
  sf[] += {17:22};
  For k In {0:#sf[]-1}
    Plane Surface(sf[k]) = {sf[k]};
    Transfinite Surface{sf[k]};
    Recombine Surface{sf[k]};
  EndFor
  ext[] = Extrude {0, 0, width} { Surface{sf[]}; Layers{1}; Recombine; };
  // ext[6 k]: the far face of surface sf[k], ext[6 k + 1]: its volume, ext[6 k + 2 .. 6 k + 5]: the
  // faces swept from its bottom, right, top, left sides; without the crest column (16) the downstream
  // surfaces 17-22 come one place earlier
  d = baffle;
  Physical Surface("walls") = {ext[2], ext[20]};
  weirs[] = {ext[21], ext[27]};
  If (!baffle) weirs[] += ext[38]; EndIf
  weirs[] += {ext[6*(7-d) + 5], ext[6*(8-d) + 5]};
  Physical Surface("weir") = {weirs[]};
  Physical Surface("outlet") = {ext[6*(7-d) + 2], ext[6*(10-d) + 2]};
  atm[] = {ext[16], ext[34]};
  If (!baffle) atm[] += ext[40]; EndIf
  atm[] += {ext[6*(9-d) + 4], ext[6*(12-d) + 4], ext[6*(10-d) + 3], ext[6*(11-d) + 3], ext[6*(12-d) + 3]};
  Physical Surface("atmosphere") = {atm[]};
  Physical Surface("inlet") = {ext[5], ext[11], ext[17]};
  fb[] = {sf[]};
  vol[] = {};
  For k In {0:#sf[]-1}
    fb[] += ext[6*k];
    vol[] += ext[6*k + 1];
  EndFor
  Physical Surface("frontAndBack") = {fb[]};
  Physical Volume("fluid") = {vol[]};
EndIf
