"""Level-0: the 2D shallow-water solver (TUNAMI-N2 style finite differences) and its inputs and outputs.

Modules: ``model`` (state and Taichi kernels), ``simulation`` (run policy, outputs), ``case`` (the Level-0 case
contract), ``bathymetry`` (grid readers), ``sources`` (boundary series, solitary wave, Okada), ``inflow`` (the
inflow-line record and its reader for the virtual wave maker), ``bench`` (throughput).
"""
