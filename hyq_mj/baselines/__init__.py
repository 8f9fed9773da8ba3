"""What a user would pick instead of the diagnosis's named physics, side by side with it (issue 11).

``actuator_net`` trains a learned actuator network in the style of Hwangbo et al. 2019 (a small MLP from the
valve-command and joint-state history to the cylinder force) and runs it inside MuJoCo in place of the hydraulics;
``compare`` builds the four models (nominal, the diagnosis's named physics, every candidate fitted at once, the
network) from training recordings and measures their open-loop angle error over fixed horizons on test recordings.
``scripts/baselines.py`` runs the comparison and prints the table.
"""
