"""AnywhereVLA: language-conditioned exploration and mobile manipulation on LeRobot.

Importing the package registers its LeRobot types (robot ``hermesbot_sim``, ...), so stock LeRobot
tools find them with ``--robot.discover_packages_path=anywherevla``.
"""

import os

# Headless rendering for the simulator's cameras (read by MuJoCo when it is first imported).
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

from anywherevla import sim  # noqa: E402, F401  (registers the `hermesbot_sim` robot)
from anywherevla.robots import hermesbot  # noqa: E402, F401  (registers `hermesbot`, `hermesbot_teleop`, the `pattern` camera)

__version__ = "0.1.0"
