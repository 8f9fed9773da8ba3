"""The linear model and the design on it: operating points, PID tuning, the valve bench, linear against non-linear."""
