"""Rigid variable-mass rocket (Cornelisse, Schoyer & Wakker, ch. 4): frames, equations of
motion, kinematics, simulation and optimal ascent.

* :mod:`rvd.rocket.frames`: A_G, A_HG, A_VH, A_V, Euler angles (singularity reported), the
  orthogonality monitor (4.1-17), latitude and longitude (4.3-12);
* :mod:`rvd.rocket.eom`: the 19-state model (the book's 18 and the mass), direction cosines or
  quaternion, central + J2 or homogeneous gravity; Euler-angle rates, horizon rate;
* :mod:`rvd.rocket.vehicle`, :mod:`rvd.rocket.scenario`: the TOML files (``models/vehicles/
  rocket_*.toml``, ``models/scenarios/rocket_*.toml``);
* :mod:`rvd.rocket.simulate`, :mod:`rvd.rocket.report`: ``rvd simulate`` of a rocket scenario;
* :mod:`rvd.rocket.ascent`: ``rvd solve ocp/rocket_*.toml``, the optimal ascent;
* :mod:`rvd.rocket.model`: the registry hook; :mod:`rvd.rocket.cli`: the command branches.
"""
