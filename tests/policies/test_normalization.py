"""check_normalization refuses processors that would pass a normalised feature through untouched."""

import numpy as np
import pytest

from anywherevla.policies.normalization import NormalizationError, check_normalization

JOINTS = 6


def _act_processors(stats):
    from lerobot.configs.types import FeatureType, PolicyFeature
    from lerobot.policies import make_pre_post_processors
    from lerobot.policies.act.configuration_act import ACTConfig

    cfg = ACTConfig(device="cpu", pretrained_backbone_weights=None)
    cfg.input_features = {
        "observation.state": PolicyFeature(FeatureType.STATE, (JOINTS,)),
        "observation.images.third_person": PolicyFeature(FeatureType.VISUAL, (3, 48, 64)),
    }
    cfg.output_features = {"action": PolicyFeature(FeatureType.ACTION, (JOINTS,))}
    return make_pre_post_processors(cfg, dataset_stats=stats)


def _stats(size=JOINTS, keys=("observation.state", "action")):
    one = {"mean": np.zeros(size, np.float32), "std": np.ones(size, np.float32)}
    image = {"mean": np.full(3, 0.5, np.float32), "std": np.full(3, 0.2, np.float32)}
    return {**{k: dict(one) for k in keys}, "observation.images.third_person": image}


def test_processors_with_the_features_stats_pass():
    check_normalization(*_act_processors(_stats()))


def test_processors_without_stats_are_refused_naming_each_feature():
    with pytest.raises(NormalizationError) as error:
        check_normalization(*_act_processors(None), source="the checkpoint X")
    text = str(error.value)
    assert text.startswith("the checkpoint X's processors would not normalise")
    for key in ("observation.state", "action", "observation.images.third_person"):
        assert f"no statistics for {key}" in text
    assert "unnormaliser has no statistics for action" in text  # the outputs would go to the motors unscaled


def test_stats_keyed_to_other_names_or_of_another_size_are_refused():
    with pytest.raises(NormalizationError, match=r"no statistics for observation\.state .*observation\.joints"):
        check_normalization(*_act_processors(_stats(keys=("observation.joints", "action"))))
    with pytest.raises(NormalizationError, match=r"mean for observation\.state has 8 values, the feature has 6"):
        check_normalization(*_act_processors(_stats(size=8)))
