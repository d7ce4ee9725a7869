"""OpenFOAM (interFoam, v1912) reference model of the sharp-crested weir; see foam_cases/README.md.

foam_cases.parameters (the typed `system/parameters`), foam_cases.post (the run's records read, its summary
written), foam_cases.case (the driver: run directory, Allrun, stopping once settled)."""
from foam_cases.case import prepare, run
from foam_cases.parameters import CASES, SETTLE, ParameterError, Parameters, parameters_text, rehbock_head, rehbock_start
from foam_cases.post import read_fluxes, read_head, summarize

__all__ = ["CASES", "SETTLE", "Parameters", "ParameterError", "parameters_text", "prepare", "read_fluxes",
           "read_head", "rehbock_head", "rehbock_start", "run", "summarize"]
