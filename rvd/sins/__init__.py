"""Flat-Earth strapdown INS and rigid-aircraft model (Lovren & Pieper 1997): the nonlinear
model, trim, automatic and hand-derived linearizations (``rvd linearize``)."""
