"""Shapes from Python: the queries over arrays of positions agree with the closed forms and
with the same query one position at a time."""

import math

import numpy as np
import pytest

import rollgrasp

# The perimeter of the ellipse a = 2, b = 1 (the complete elliptic integral 4 a E(e)).
ELLIPSE_2_1_PERIMETER = 9.688448220547675


def test_disk_has_the_closed_forms():
    disk = rollgrasp.Disk(0.4)
    assert isinstance(disk, rollgrasp.Shape)
    assert disk.radius == 0.4
    assert disk.perimeter == pytest.approx(2 * math.pi * 0.4, rel=1e-15)
    s = np.linspace(-3.0, 7.0, 11)
    np.testing.assert_allclose(disk.curvature(s), np.full(11, 2.5), rtol=1e-14)
    np.testing.assert_allclose(disk.tangent_angle(s), s / 0.4 + math.pi / 2, rtol=0, atol=1e-12)
    points = disk.point(s)
    assert points.shape == (11, 2)
    np.testing.assert_allclose(np.hypot(points[:, 0], points[:, 1]), 0.4, rtol=1e-14)


def test_ellipse_queries_keep_the_shape_of_the_positions():
    e = rollgrasp.Ellipse(2.0, 1.0)
    assert e.axes == (2.0, 1.0)
    assert e.perimeter == pytest.approx(ELLIPSE_2_1_PERIMETER, rel=1e-12)
    # At the end of the major axis the curvature is a / b^2, at the minor axis b / a^2.
    assert e.curvature(0.0) == pytest.approx(2.0, rel=1e-12)
    assert e.curvature(e.perimeter / 4) == pytest.approx(0.25, rel=1e-10)
    np.testing.assert_allclose(e.point(0.0), [2.0, 0.0], atol=1e-12)
    s = np.linspace(0.0, 20.0, 12).reshape(3, 4)
    for query in (e.curvature, e.tangent_angle):
        out = query(s)
        assert out.shape == (3, 4) and out.dtype == np.float64
        one_by_one = np.array([query(float(x)) for x in s.ravel()]).reshape(3, 4)
        np.testing.assert_array_equal(out, one_by_one)
    assert e.point(s).shape == (3, 4, 2)
    # Non-contiguous views are read as their values, not their memory.
    np.testing.assert_array_equal(e.curvature(s[:, ::2]), e.curvature(s[:, ::2].copy()))
    assert isinstance(e.curvature(1.0), float)
    assert e.curvature(1) == e.curvature(1.0)


def test_total_curvature_counts_laps_and_broadcasts_a_number():
    e = rollgrasp.Ellipse(2.0, 1.0)
    l = e.perimeter
    a = np.array([0.0, 0.3, -5.0])
    np.testing.assert_allclose(e.total_curvature(a, a + l), 2 * math.pi, atol=1e-12)
    np.testing.assert_allclose(e.total_curvature(a, a + 2 * l), 4 * math.pi, atol=1e-12)
    np.testing.assert_array_equal(
        e.total_curvature(0.3, a), e.tangent_angle(a) - e.tangent_angle(0.3)
    )
    with pytest.raises(rollgrasp.InputError, match="one shape"):
        e.total_curvature(np.zeros(3), np.zeros(4))


def test_antipodal_pairs_of_an_ellipse_are_its_axes():
    e = rollgrasp.Ellipse(2.0, 1.0)
    pairs = e.antipodal_pairs()
    assert pairs.shape == (2, 3)
    widths = sorted(pairs[:, 2])
    assert widths == pytest.approx([2.0, 4.0], rel=1e-10)
    for s, s_bar, _ in pairs:
        assert s_bar - s == pytest.approx(e.perimeter / 2, rel=1e-10)


def test_a_disks_continuum_of_pairs_is_a_geometry_error():
    with pytest.raises(rollgrasp.GeometryError) as raised:
        rollgrasp.Disk(0.4).antipodal_pairs()
    assert isinstance(raised.value, rollgrasp.RollgraspError)
    assert raised.value.code
    assert "disk" in str(raised.value).lower() or "constant" in str(raised.value).lower()


def test_closed_spline_from_an_array_keeps_its_points(figure6_scene_path):
    scene = rollgrasp.load_scene(figure6_scene_path)
    points = scene.object.points
    assert points.shape == (12, 2)
    spline = rollgrasp.ClosedSpline(points)
    assert spline.perimeter == scene.object.perimeter
    np.testing.assert_allclose(spline.point(0.0), points[0], atol=1e-12)
    assert isinstance(scene.finger, rollgrasp.Disk)
    assert isinstance(scene.object, rollgrasp.ClosedSpline)


def test_bad_shapes_are_refused_with_the_librarys_message():
    with pytest.raises(rollgrasp.GeometryError, match="Disk radius must be a finite positive number, got -1"):
        rollgrasp.Disk(-1.0)
    with pytest.raises(rollgrasp.GeometryError) as raised:
        rollgrasp.ClosedSpline(np.array([[0.0, 0.0], [1.0, 0.0]]))
    assert raised.value.code
    with pytest.raises(rollgrasp.InputError, match=r"points must be an \(n, 2\) array"):
        rollgrasp.ClosedSpline(np.zeros((5, 3)))
    with pytest.raises(rollgrasp.InputError, match="float64.*int64"):
        rollgrasp.ClosedSpline(np.array([[1, 0], [0, 1], [-1, 0]]))
    with pytest.raises(rollgrasp.InputError, match="not finite"):
        rollgrasp.Ellipse(2.0, 1.0).curvature(np.array([0.0, np.nan]))
