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
  t_plate = {0.002, Name "Parameters/t_plate plate thickness at the crest [m]"},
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

// Outline, counter-clockwise, the plate being a notch of width t_plate between the two regions.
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

If (dim3 == 0)
  Physical Curve("walls") = {1};
  Physical Curve("weir") = {2, 3, 4};
  Physical Curve("outlet") = {5};
  Physical Curve("atmosphere") = {6, 7};
  Physical Curve("inlet") = {8};
  Physical Surface("fluid") = {1};
Else
  ext[] = Extrude {0, 0, width} { Surface{1}; Layers{1}; Recombine; };
  // ext[0]: back face, ext[1]: volume, ext[2..9]: the faces swept from lines 1..8
  Physical Surface("walls") = {ext[2]};
  Physical Surface("weir") = {ext[3], ext[4], ext[5]};
  Physical Surface("outlet") = {ext[6]};
  Physical Surface("atmosphere") = {ext[7], ext[8]};
  Physical Surface("inlet") = {ext[9]};
  Physical Surface("frontAndBack") = {1, ext[0]};
  Physical Volume("fluid") = {ext[1]};
EndIf
