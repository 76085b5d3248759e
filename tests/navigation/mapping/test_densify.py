import numpy as np
import pytest

from anywherevla.navigation.mapping.confidence import ConfidenceConfig, angular_coverage, confidence
from anywherevla.navigation.mapping.densify import densify_rings, voxel_centroids


def test_eq1_inserts_m_points_between_adjacent_rings():
    points = np.array([[2.0, 0.0, -0.1], [2.0, 0.0, 0.1]], dtype=np.float32)
    out = densify_rings(points, ring=np.array([3, 4]), azimuth_deg=np.array([0.0, 0.0]), interpolants=4)
    assert len(out) == 2 + 4
    assert np.allclose(out[2:, 2], [-0.06, -0.02, 0.02, 0.06], atol=1e-6)
    assert np.allclose(out[2:, :2], [[2.0, 0.0]] * 4)


def test_range_ratio_gate_and_gap_gate():
    # a near return (object edge) and a far one (wall behind): ratio 2.0 > 1.31, no interpolants
    points = np.array([[1.0, 0.0, 0.0], [2.0, 0.0, 0.07]], dtype=np.float32)
    assert len(densify_rings(points, np.array([0, 1]), np.array([10.0, 10.0]))) == 2
    close = np.array([[2.0, 0.0, 0.0], [2.3, 0.0, 0.07]], dtype=np.float32)  # ratio 1.15
    assert len(densify_rings(close, np.array([0, 1]), np.array([10.0, 10.0]))) == 6
    assert len(densify_rings(close, np.array([0, 1]), np.array([10.0, 10.0]), max_gap_m=0.1)) == 2


def test_rings_two_apart_or_other_bins_are_not_joined():
    points = np.array([[2.0, 0.0, 0.0], [2.0, 0.0, 0.14], [2.0, 0.5, 0.0]], dtype=np.float32)
    out = densify_rings(points, np.array([0, 2, 1]), np.array([0.0, 0.0, 14.0]))
    assert len(out) == 3


def test_voxel_centroids():
    pts = np.array([[0.01, 0.01, 0.01], [0.03, 0.03, 0.03], [0.5, 0.5, 0.5]])
    centers, counts = voxel_centroids(pts, 0.07)
    order = np.argsort(counts)
    assert counts[order].tolist() == [1, 2]
    assert np.allclose(centers[order][1], [0.02, 0.02, 0.02])


def test_angular_coverage_union_of_arcs():
    assert angular_coverage(np.array([0.0])) == pytest.approx(140 / 360, abs=0.01)
    assert angular_coverage(np.array([0.0, 0.1])) == pytest.approx((140 + np.degrees(0.1)) / 360, abs=0.01)
    assert angular_coverage(np.array([0.0, np.pi])) == pytest.approx(280 / 360, abs=0.01)
    assert angular_coverage(np.array([0.0, 2 * np.pi / 3, 4 * np.pi / 3])) == pytest.approx(1.0)
    assert angular_coverage(np.array([])) == 0.0


def test_confidence_eq2_values():
    c = ConfidenceConfig()
    # all terms saturated: sigmoid(3.5 + 1.5 + 0.5 - 3.0)
    assert confidence(1e12, 1.0, 1e9, 0.9, c) == pytest.approx(1 / (1 + np.exp(-2.5)), abs=1e-6)
    assert confidence(0.0, 0.0, 0.0, 0.0, c) == pytest.approx(1 / (1 + np.exp(3.0)), abs=1e-6)
    assert confidence(7e5, 0.5, 300, 0.5, c) > confidence(3e5, 0.5, 300, 0.5, c)
