"""OpenFOAM (interFoam, v1912) reference model of the sharp-crested weir; see foam_cases/README.md."""
from foam_cases.case import (CASES, MEASURED_HEAD, SETTLE, Parameters, ParameterError, parameters_text,
                             prepare, read_fluxes, read_head, rehbock_head, rehbock_start, run, summarize)

__all__ = ["CASES", "MEASURED_HEAD", "SETTLE", "Parameters", "ParameterError", "parameters_text", "prepare",
           "read_fluxes", "read_head", "rehbock_head", "rehbock_start", "run", "summarize"]
