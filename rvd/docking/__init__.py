"""Docking: the last tens of metres, from a hold point in front of the target's port to capture.

* :mod:`rvd.docking.vehicles`: vehicle files (``models/vehicles/*.toml``: mass properties,
  docking ports, thrusters, aerodynamics) -> validated :class:`~rvd.docking.vehicles.Vehicle`
  objects, the thrust (wrench) matrix, the controllability check and the propellant-optimal
  allocation table of the thruster layout.
* :mod:`rvd.docking.scenario`: docking-scenario files (``models/scenarios/*.toml``: orbit,
  target attitude mode, chaser initial port-relative state, guidance and capture settings) ->
  a validated :class:`~rvd.docking.scenario.Scenario`.
* :mod:`rvd.docking.guidance`: the port-relative translation and attitude guidance
  (henderson_1992_nasa_cr185676 §5-6).
* :mod:`rvd.docking.simulate`: the closed-loop two-vehicle 6-DOF simulation of a scenario.
"""
