import math

import pytest

from lumitree.core.rings import (RingSettings, framing_radius, look_at, ring_poses,
                                 spherical_to_world, subject_bounds, held_out_poses)


def column(m, k):
    return [m[r][k] for r in range(3)]


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def assert_rotation(m):
    cols = [column(m, k) for k in range(3)]
    for i in range(3):
        for j in range(3):
            assert dot(cols[i], cols[j]) == pytest.approx(1.0 if i == j else 0.0, abs=1e-12)
    # right-handed: right x up = back
    r, u, b = cols
    cross = (r[1] * u[2] - r[2] * u[1], r[2] * u[0] - r[0] * u[2], r[0] * u[1] - r[1] * u[0])
    assert cross == pytest.approx(b, abs=1e-12)


def test_ring_count_radius_and_elevations():
    s = RingSettings(rings=3, per_ring=5, elevation_min_deg=0.0, elevation_max_deg=60.0)
    target = (1.0, -2.0, 0.5)
    poses = ring_poses(s, target, 4.0)
    assert len(poses) == 15
    assert sorted({p.elevation_deg for p in poses}) == [0.0, 30.0, 60.0]
    for p in poses:
        eye = [p.cam_to_world[r][3] for r in range(3)]
        assert math.dist(eye, target) == pytest.approx(4.0)
        assert eye[2] - target[2] == pytest.approx(4.0 * math.sin(math.radians(p.elevation_deg)))
        assert_rotation(p.cam_to_world)
        forward = [-x for x in column(p.cam_to_world, 2)]
        to_target = [(t - e) / 4.0 for t, e in zip(target, eye)]
        assert forward == pytest.approx(to_target, abs=1e-12)


def test_stagger_rotates_each_ring():
    s = RingSettings(rings=3, per_ring=4, stagger_deg=10.0)
    poses = ring_poses(s, (0, 0, 0), 1.0)
    first = [p.azimuth_deg for p in poses if p.ring_index == 0][0]
    second = [p.azimuth_deg for p in poses if p.ring_index == 1][0]
    third = [p.azimuth_deg for p in poses if p.ring_index == 2][0]
    assert (first, second, third) == (0.0, 10.0, 20.0)
    # the default stagger is half a camera step
    assert RingSettings(per_ring=8).stagger == 22.5


@pytest.mark.parametrize("elevation", [90.0, -90.0, 89.9999999])
def test_look_at_is_well_defined_at_the_poles(elevation):
    for azimuth in (0.0, 45.0, 180.0, 300.0):
        s = RingSettings(rings=1, per_ring=1, elevation_min_deg=elevation,
                         elevation_max_deg=elevation)
        m = ring_poses(s, (0, 0, 0), 2.0)[0].cam_to_world
        assert all(math.isfinite(v) for row in m for v in row)
        assert_rotation(m)
        forward = [-x for x in column(m, 2)]
        assert forward[2] == pytest.approx(-math.copysign(1.0, elevation), abs=1e-6)


def test_look_at_falls_back_when_view_is_parallel_to_the_hint():
    m = look_at((0, 0, 5), (0, 0, 0), up_hint=(0, 0, 1))
    assert_rotation(m)
    assert column(m, 2) == pytest.approx([0, 0, 1])


def test_test_views_split_interpolation_and_extrapolation():
    s = RingSettings(rings=4, per_ring=8, elevation_min_deg=10.0, elevation_max_deg=70.0,
                     test_views=6)
    poses = held_out_poses(s, (0, 0, 0), 3.0)
    interp = [p for p in poses if p.kind == "interpolation"]
    extrap = [p for p in poses if p.kind == "extrapolation"]
    assert len(interp) == 3 and len(extrap) == 3
    ring_elevations = {10.0, 30.0, 50.0, 70.0}
    ring_azimuths = {p.azimuth_deg for p in ring_poses(s, (0, 0, 0), 3.0)}
    for p in interp:
        assert 10.0 < p.elevation_deg < 70.0 and p.elevation_deg not in ring_elevations
        assert p.azimuth_deg not in ring_azimuths
    assert any(p.elevation_deg > 70.0 for p in extrap)
    assert any(p.elevation_deg < 10.0 for p in extrap)
    assert len({(p.elevation_deg, p.azimuth_deg) for p in poses}) == len(poses)


def test_subject_bounds_ignore_a_ground_plane():
    sphere = ((-1.0, -1.0, 0.0), (1.0, 1.0, 2.0))
    ground = ((-50.0, -50.0, 0.0), (50.0, 50.0, 0.0))
    assert subject_bounds([sphere, ground]) == sphere
    assert subject_bounds([ground]) == ground  # a scene of only a plane still gets bounds
    assert subject_bounds([]) is None


def test_framing_keeps_the_bounding_sphere_in_view():
    centre, dist = framing_radius((-1, -1, -1), (1, 1, 1), math.radians(40.0), margin=1.0)
    assert centre == (0.0, 0.0, 0.0)
    assert math.sqrt(3.0) / dist == pytest.approx(math.sin(math.radians(20.0)))


def test_spherical_to_world_axes():
    assert spherical_to_world((0, 0, 0), 2.0, 0.0, 90.0) == pytest.approx((0.0, 2.0, 0.0))
    assert spherical_to_world((0, 0, 0), 2.0, 90.0, 0.0) == pytest.approx((0.0, 0.0, 2.0))


def test_settings_check_reports_each_bad_field():
    errors = RingSettings(rings=0, per_ring=-1, elevation_min_deg=50, elevation_max_deg=10,
                          test_views=-2).check()
    assert len(errors) == 4
