import math

import pytest

from lumitree.core.intrinsics import check_pixel_aspect, intrinsics_from_blender


def test_auto_fit_landscape_uses_width():
    # 50 mm on a 36 mm sensor across 640 px: f = 50 / 36 * 640
    k = intrinsics_from_blender(50.0, 36.0, 24.0, "AUTO", 640, 480)
    assert k.fl_x == pytest.approx(50.0 / 36.0 * 640.0)
    assert k.fl_y == k.fl_x
    assert (k.cx, k.cy) == (320.0, 240.0)
    assert k.camera_angle_x == pytest.approx(2 * math.atan(18.0 / 50.0))


def test_auto_fit_portrait_puts_sensor_width_on_the_height():
    k = intrinsics_from_blender(50.0, 36.0, 24.0, "AUTO", 480, 640)
    assert k.fl_y == pytest.approx(50.0 / 36.0 * 640.0)


def test_vertical_fit_uses_sensor_height():
    k = intrinsics_from_blender(35.0, 36.0, 24.0, "VERTICAL", 640, 480)
    assert k.fl_x == pytest.approx(35.0 / 24.0 * 480.0)


def test_horizontal_fit_on_portrait_uses_width():
    k = intrinsics_from_blender(35.0, 36.0, 24.0, "HORIZONTAL", 480, 640)
    assert k.fl_x == pytest.approx(35.0 / 36.0 * 480.0)


def test_shift_is_a_fraction_of_the_fitted_dimension():
    # Shift right/up by 0.1 of the 640 px width: the optical axis moves left/down by 64 px.
    k = intrinsics_from_blender(50.0, 36.0, 24.0, "AUTO", 640, 480, shift_x=0.1, shift_y=0.1)
    assert (k.cx, k.cy) == pytest.approx((320.0 - 64.0, 240.0 + 64.0))
    k = intrinsics_from_blender(50.0, 36.0, 24.0, "VERTICAL", 640, 480, shift_x=0.1)
    assert k.cx == pytest.approx(320.0 - 48.0)


@pytest.mark.parametrize("args", [(50, 36, 24, "AUTO", 0, 10), (0, 36, 24, "AUTO", 10, 10),
                                  (50, 36, 24, "DIAGONAL", 10, 10), (50, 0, 24, "AUTO", 10, 10)])
def test_bad_parameters_raise(args):
    with pytest.raises(ValueError):
        intrinsics_from_blender(*args)


def test_non_square_pixels_are_refused():
    check_pixel_aspect(1.0, 1.0)
    with pytest.raises(ValueError):
        check_pixel_aspect(1.0, 2.0)
