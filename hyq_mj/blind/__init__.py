"""The blind benchmark of the diagnosis (``python -m hyq_mj.blind``): recordings with concealed physics, diagnosed
without being told, scored against the truth."""
