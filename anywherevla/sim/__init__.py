"""The simulated HermesBot: world files, the MuJoCo model, sensor models and the `hermesbot_sim` robot.

Only this package and the evaluation may read the simulator's truth.
"""

from anywherevla.sim.config_hermesbot_sim import HermesBotSimConfig
from anywherevla.sim.hermesbot_sim import HermesBotSim

__all__ = ["HermesBotSim", "HermesBotSimConfig"]
