"""The leg: the MJCF scenes (the only code that knows their names), the angle conventions, the mounting geometry."""
