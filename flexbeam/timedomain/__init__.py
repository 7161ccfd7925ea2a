"""Time marching: integrator, simulation, named signals, outputs and validity monitoring."""
