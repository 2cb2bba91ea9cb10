"""Level-0: the 2D shallow-water solver (TUNAMI-N2 style finite differences) and its inputs and outputs."""
