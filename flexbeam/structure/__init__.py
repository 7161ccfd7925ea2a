"""Structure: intrinsic beam elements, junctions, gravity, rotations, mesh and state layout."""
