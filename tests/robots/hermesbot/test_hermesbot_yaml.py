"""configs/hermesbot.yaml: the full robot description loads into the config and, but for what is the
robot's own (its id, the cameras' serial numbers), equals the defaults; LeRobot's record takes it whole."""

import dataclasses
from pathlib import Path

import draccus
from lerobot.scripts.lerobot_record import RecordConfig

import anywherevla.lerobot_types  # noqa: F401  (registers the types)
from anywherevla.robots.hermesbot import HermesBotConfig, HermesBotTeleopConfig

YAML = Path(__file__).resolve().parents[3] / "configs" / "hermesbot.yaml"


def test_the_description_is_the_defaults_plus_the_robots_own():
    config = HermesBotConfig.from_yaml(YAML)
    serials = {name: cam.serial_number_or_name for name, cam in config.cameras.items()}
    assert list(serials) == ["wrist", "base", "third_person"]
    assert len(set(serials.values())) == 3 and all(s.isdigit() for s in serials.values())
    defaults = HermesBotConfig(id="hermesbot")
    own = {
        name: dataclasses.replace(cam, serial_number_or_name=serials[name]) for name, cam in defaults.cameras.items()
    }
    assert config == dataclasses.replace(defaults, cameras=own)
    assert config.base.type == "modbus" and config.lidar.sensor_ip == "192.168.3.201"


def test_overrides_and_the_wrong_robot_type_say_so(tmp_path):
    assert HermesBotConfig.from_yaml(YAML, use_base=False).use_base is False
    other = tmp_path / "other.yaml"
    other.write_text("robot:\n  type: so101_follower\n  port: /dev/ttyACM0\n")
    try:
        HermesBotConfig.from_yaml(other)
    except ValueError as e:
        assert "so101_follower" in str(e) and "hermesbot" in str(e)
    else:
        raise AssertionError("a description of another robot type was accepted")


def test_lerobot_record_takes_it_as_config_path():
    cfg = draccus.parse(
        RecordConfig,
        config_path=str(YAML),
        args=["--dataset.repo_id=local/x", "--dataset.single_task=t", "--robot.use_base=false"],
    )
    assert cfg.robot == dataclasses.replace(HermesBotConfig.from_yaml(YAML), use_base=False)
    assert cfg.teleop == HermesBotTeleopConfig(id="leader")


def test_it_is_complete():
    import yaml

    robot = yaml.safe_load(YAML.read_text())["robot"]
    fields = {f.name for f in dataclasses.fields(HermesBotConfig)} - {"discover_packages_path"}
    assert fields - set(robot) == set()
    config = HermesBotConfig.from_yaml(YAML)
    for section in ("base", "lidar"):
        assert {f.name for f in dataclasses.fields(getattr(config, section))} - set(robot[section]) == set(), section
