"""The MJCF models, installed with the package as ``hyq_mj.models`` (see ``hyq_mj.model``)."""
