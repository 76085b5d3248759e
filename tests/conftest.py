"""Test-wide settings: headless MuJoCo rendering, no network for model hubs."""

import os
import tempfile

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
os.environ["HF_HUB_OFFLINE"] = "1"
os.environ["HF_DATASETS_OFFLINE"] = "1"
os.environ.setdefault("WANDB_MODE", "disabled")
# The arm's reach tables (IK scans keyed by the arm and the code) shared by the test workers and runs, apart
# from a user's own
os.environ.setdefault("ANYWHEREVLA_CACHE_DIR", os.path.join(tempfile.gettempdir(), f"anywherevla-tests-{os.getuid()}"))
