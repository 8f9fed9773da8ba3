"""Model extensions: the ``Effect`` base class and the effects that ship with hyq_mj."""

from hyq_mj.effects.base import Effect, Readings

__all__ = ["Effect", "Readings"]
