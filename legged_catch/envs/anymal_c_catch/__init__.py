"""ANYmal C with a landing net learns to put the net at a target point (paper Sec. IV-B)."""

from legged_catch.envs.anymal_c_catch.config import (AnymalCCatchCfg, AnymalCCatchFlatCfg, AnymalCCatchPPOCfg,
                                                     AnymalCCatchThrowsCfg)
from legged_catch.envs.anymal_c_catch.task import AnymalCCatch
from legged_catch.envs.anymal_c_catch.throws import AnymalCCatchThrows

__all__ = ["AnymalCCatch", "AnymalCCatchCfg", "AnymalCCatchFlatCfg", "AnymalCCatchPPOCfg", "AnymalCCatchThrows",
           "AnymalCCatchThrowsCfg"]
