"""Model extensions: the ``Effect`` base class and the effects that ship with hyq_mj."""

from hyq_mj.effects.base import Effect, Readings
from hyq_mj.effects.delay import SensorDelay
from hyq_mj.effects.leak import ChamberLeak
from hyq_mj.effects.payload import Payload

__all__ = ["ChamberLeak", "Effect", "Payload", "Readings", "SensorDelay"]
