"""The assembled system: residual and Jacobians of structure and aerodynamics, compiled kernels."""
