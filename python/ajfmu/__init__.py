"""Python side of adaptive-jacobian-fmu.

Independent Python models of the paper's 2-DOF arm (`arm`) and of the adaptive
inverse-Jacobian controller (`controller`), written from control-law.md; an fmpy
co-simulation driver (`cosim`); the paper's cases (`cases`); the reproduction of Table 1
and Figures 1-4 (`reproduce`); and the studies of issue #3 (`studies`).
"""
