"""Equation sets, one per module (Henderson §2 relative motion first; attitude, two-vehicle
6-DOF, docking ports, rigid rocket and flat-Earth SINS follow in later issues)."""
