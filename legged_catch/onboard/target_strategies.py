"""How the runner turns the frontend's estimates into the net target: a registry of named strategies.

Each strategy is a setting of the target selector's switches (net_target.py), so that the command
line (``--strategy``) and the evaluation name one choice instead of combining flags:

- ``latch``: the nominal net until the latch, then the latched point until after the impact.
- ``preview``: as ``latch``, but a settled median that may not latch yet (outside the latch window)
  is already the target, so a slow policy starts moving earlier.
- ``refine``: as ``preview``, and after the latch every median that settles again moves the target,
  until the predicted impact is ``refine_until_s`` away (then it stays).
- ``refine_fast``: as ``latch``, but a throw latched less than 0.35 s before its impact (a fast one,
  latched on few detections) is refined as ``refine`` refines; a slow lob latched early keeps its point.

``refine_fast`` is the runner's default since session 25: ``refine`` (the default from session 14, for a
policy that reaches in 0.2 s) lost slow lobs, whose refined targets ended farther from the truth than their
latched points, and ``latch`` lost fast throws latched on few detections (docs/experiments/closed_loop.md; latch.md says
what each caught before).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from legged_catch.onboard.net_target import NetTargetConfig


@dataclass(frozen=True)
class TargetStrategy:
    summary: str
    preview_before_latch: bool
    refine_while_latched: bool
    refine_latched_within_s: float | None = None  # refine only throws latched this near their impact (None: all)

    def configure(self, config: NetTargetConfig) -> NetTargetConfig:
        """``config`` with this strategy's switches (its other settings, e.g. the latch window, kept)."""
        return replace(config, preview_before_latch=self.preview_before_latch,
                       refine_while_latched=self.refine_while_latched, refine_latched_within_s=self.refine_latched_within_s)


# refine_fast refines only throws latched this near their impact: a settled median latches inside the 0.4 s
# window, so a slow lob latches just under 0.4 s; fast throws are first estimated 0.25-0.28 s before.
FAST_THROW_LATCHED_WITHIN_S = 0.35

TARGET_STRATEGIES: dict[str, TargetStrategy] = {
    "latch": TargetStrategy("the nominal net until the latch, then the latched point", False, False),
    "preview": TargetStrategy("a settled median is the target before the latch window opens", True, False),
    "refine": TargetStrategy("preview, then each median that settles again moves the latched target until "
                             "--refine-until-s before the impact", True, True),
    "refine_fast": TargetStrategy(f"latch; a throw latched less than {FAST_THROW_LATCHED_WITHIN_S:g} s before its impact is "
                                  "then refined as by refine", False, True, FAST_THROW_LATCHED_WITHIN_S),
}


DEFAULT_STRATEGY = "refine_fast"


def default_target_config() -> NetTargetConfig:
    """The runner's net target settings when nothing is set: the latch rule's defaults, the default strategy."""
    return TARGET_STRATEGIES[DEFAULT_STRATEGY].configure(NetTargetConfig())


def strategy_of(config: NetTargetConfig) -> str | None:
    """The name of the strategy whose switches ``config`` has (None: a combination no strategy names)."""
    for name, strategy in TARGET_STRATEGIES.items():
        if strategy.configure(config) == config:
            return name
    return None
