"""Rigid variable-mass rocket (Cornelisse, Schoyer & Wakker, ch. 4): frames, equations of
motion, kinematics, simulation and optimal ascent."""
