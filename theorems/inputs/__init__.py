"""Input generators: Hypothesis strategies and hard-case families, built to satisfy exactly the hypotheses asked.

* :mod:`theorems.inputs.vectors`: log-uniform magnitudes, unit vectors, orthonormal bases;
* :mod:`theorems.inputs.scenes`: valid scenes (any number of spheres and lights),
  scenes with a boundary through a chosen pixel, and large layouts (ring, grid, field);
* :mod:`theorems.inputs.segments`: a receiver point, a light and k blockers;
* :mod:`theorems.inputs.families`: the hard-case families of the shadow and hit tests.

Theorem modules, tests and the report draw from here; the runtime never does.
"""
