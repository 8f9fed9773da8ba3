"""The paper's experiments: the walking gait, closed-loop tracking, IE/IAE/ISE, the accuracy scenarios, run outputs."""
