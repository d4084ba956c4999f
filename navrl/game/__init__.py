"""The Markov game as a torchrl EnvBase: groups, specs, observations, rewards, aggressiveness."""

from navrl.game.aggressiveness import Capabilities, aggressiveness
from navrl.game.env import NavigationGame

__all__ = ["Capabilities", "NavigationGame", "aggressiveness"]
