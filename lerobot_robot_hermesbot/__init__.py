"""LeRobot plugin name for HermesBot: importing it registers the robot ``hermesbot`` and the project's other
LeRobot types (:mod:`anywherevla.lerobot_types`).

LeRobot's command-line tools import every installed distribution whose name starts with
``lerobot_robot_`` (``register_third_party_plugins``) before they parse their arguments. This
distribution is that name, so tools that do not read ``--robot.discover_packages_path``, such as
``lerobot-calibrate``, know ``--robot.type=hermesbot`` too. Install it beside the project:

    pip install -e lerobot_robot_hermesbot --no-deps
"""

import anywherevla.lerobot_types  # noqa: F401  (registers the types)
from anywherevla.robots.hermesbot import HermesBot, HermesBotConfig, HermesBotTeleop, HermesBotTeleopConfig

__all__ = ["HermesBot", "HermesBotConfig", "HermesBotTeleop", "HermesBotTeleopConfig"]
