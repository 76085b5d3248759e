"""The simulated HermesBot: world files, the MuJoCo model, sensor models, the `hermesbot_sim` robot and the
`hermesbot_expert` teleoperator.

Importing the package registers its LeRobot types: the robot ``hermesbot_sim``, the teleoperator
``hermesbot_expert`` and the environment ``hermesbot_pickplace``. Only this package and the evaluation may
read the simulator's truth.
"""

from anywherevla.sim.config_hermesbot_expert import HermesBotExpertConfig
from anywherevla.sim.config_hermesbot_sim import HermesBotSimConfig
from anywherevla.sim.hermesbot_expert import HermesBotExpert
from anywherevla.sim.hermesbot_sim import HermesBotSim
from anywherevla.sim.pickplace_env import HermesBotPickPlaceEnvConfig  # registers env hermesbot_pickplace

__all__ = [
    "HermesBotExpert",
    "HermesBotExpertConfig",
    "HermesBotPickPlaceEnvConfig",
    "HermesBotSim",
    "HermesBotSimConfig",
]
