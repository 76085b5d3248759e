"""AnywhereVLA: language-conditioned exploration and mobile manipulation on LeRobot.

Importing the package registers its LeRobot types (robot ``hermesbot_sim``, ...), so stock LeRobot
tools find them with ``--robot.discover_packages_path=anywherevla``.
"""

from anywherevla import sim  # noqa: F401  (registers the `hermesbot_sim` robot)
from anywherevla.robots import hermesbot  # noqa: F401  (registers `hermesbot`, `hermesbot_teleop`, the `pattern` camera)

__version__ = "0.1.0"
