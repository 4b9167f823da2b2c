"""docs/spec.md §5: UsdLux lights (clshade/usd/lights.py)."""
import math

import numpy as np
import pytest

from clshade.scene import LightType

from usd_scenes import load, quad, light


# --- lights -------------------------------------------------------------------------------------



def test_distant_light_direction_and_solid_angle(tmp_path):
    s = load(tmp_path, light("""
    def DistantLight "Sun" {
        float inputs:intensity = 2
        float inputs:angle = 10
        color3f inputs:color = (1, 0.5, 0.25)
        float3 xformOp:rotateXYZ = (-90, 0, 0)
        uniform token[] xformOpOrder = ["xformOp:rotateXYZ"]
    }"""))
    assert s.light_type.tolist() == [LightType.DIRECTIONAL]
    assert np.allclose(s.light_direction[0], (0, -1, 0), atol=1e-6)    # -Z turned down
    area = 2 * math.pi * (1 - math.cos(math.radians(5)))
    assert np.allclose(s.light_diffuse[0], np.array([1, 0.5, 0.25]) * 2 * area / math.pi)   # Storm's Lambert 1/pi
    assert np.allclose(s.light_specular[0], s.light_diffuse[0]) and np.all(s.light_ambient[0] == 0)


def test_sphere_light_is_point_with_inverse_square(tmp_path):
    s = load(tmp_path, light("""
    def SphereLight "L" {
        float inputs:radius = 2
        float inputs:exposure = 1
        double3 xformOp:translate = (1, 2, 3)
        uniform token[] xformOpOrder = ["xformOp:translate"]
    }"""))
    assert s.light_type.tolist() == [LightType.POINT]
    assert np.allclose(s.light_position[0], (1, 2, 3))
    assert np.allclose(s.light_diffuse[0], 2 * math.pi * 4 / math.pi)   # 2^1 * pi r^2 / pi
    assert np.allclose(s.light_attenuation[0], (0, 0, 1))


def test_normalize_and_treat_as_point(tmp_path):
    s = load(tmp_path, light("""
    def SphereLight "A" { bool inputs:normalize = 1  float inputs:radius = 3 }
    def SphereLight "B" { bool treatAsPoint = 1  float inputs:radius = 3 }
    def SphereLight "C" { float inputs:radius = 0 }"""))
    assert np.allclose(s.light_diffuse, 1.0 / math.pi)


@pytest.mark.parametrize("kind, area", [("DiskLight", math.pi * 0.25), ("RectLight", 2 * 3)])
def test_disk_and_rect_lights_emit_from_one_side(tmp_path, kind, area):
    """UsdLux: along -Z only. As Storm draws them (hdSt/light.cpp): a spot light along -Z whose
    cone is the shaping cone angle, 90 degrees (the half-space) where none is authored."""
    s = load(tmp_path, light(f'def {kind} "L" {{ float inputs:width = 2  float inputs:height = 3 }}'))
    assert s.light_type.tolist() == [LightType.SPOT]
    assert s.light_spot_cutoff[0] == 90 and s.light_spot_exponent[0] == 0
    assert np.allclose(s.light_direction[0], (0, 0, -1)) and np.allclose(s.light_diffuse[0], area / math.pi)
    s = load(tmp_path, light(f'def {kind} "L" (prepend apiSchemas = ["ShapingAPI"]) {{ float inputs:shaping:cone:angle = 120'
                             '  float inputs:shaping:focus = 2 }'))
    assert s.light_spot_cutoff[0] == 120 and s.light_spot_exponent[0] == 2


@pytest.mark.parametrize("kind", ["SphereLight", "DiskLight", "RectLight"])
def test_shaping_api_makes_spot(tmp_path, kind):
    s = load(tmp_path, light(f"""
    def {kind} "L" (prepend apiSchemas = ["ShapingAPI"]) {{
        float inputs:shaping:cone:angle = 30
        float inputs:shaping:focus = 5
        bool inputs:normalize = 1
    }}"""))
    assert s.light_type.tolist() == [LightType.SPOT]
    assert s.light_spot_cutoff[0] == 30 and s.light_spot_exponent[0] == 5
    assert np.allclose(s.light_direction[0], (0, 0, -1))


def test_cone_180_is_not_a_spot(tmp_path):
    s = load(tmp_path, light('def SphereLight "L" (prepend apiSchemas = ["ShapingAPI"]) { float inputs:shaping:cone:angle = 180 }'))
    assert s.light_type.tolist() == [LightType.POINT]


def test_dome_light_adds_to_global_ambient(tmp_path):
    s = load(tmp_path, light('def DomeLight "D" { float inputs:intensity = 0.5  float inputs:exposure = 1  color3f inputs:color = (1, 0.5, 0) }'))
    assert s.settings.global_ambient == pytest.approx((1.0, 0.5, 0.0))          # nothing invented beside it
    assert s.num_lights == 0                     # the dome is the stage's light: no camera light


def test_unsupported_light_skipped_with_warning(tmp_path):
    s = load(tmp_path, light('def CylinderLight "Tube" {}  def SphereLight "S" {}'))
    assert s.light_paths == ("/S",)
    assert any("/Tube" in w for w in s.warnings)


def test_pre_2021_names(tmp_path):
    s = load(tmp_path, light('def SphereLight "L" { float intensity = 3  color3f color = (1, 0, 0)  bool normalize = 1 }'))
    assert np.allclose(s.light_diffuse[0], (3 / math.pi, 0, 0))


def test_light_overrides(tmp_path):
    s = load(tmp_path, light("""
    def SphereLight "L" {
        color3f clshade:ambient = (0.1, 0.2, 0.3)
        color3f clshade:diffuse = (0.4, 0.5, 0.6)
        color3f clshade:specular = (0.7, 0.8, 0.9)
        float3 clshade:attenuation = (1, 0.5, 0.25)
        float clshade:spotCutoff = 40
        float clshade:spotExponent = 3
    }"""))
    assert s.light_type.tolist() == [LightType.SPOT]
    assert np.allclose(s.light_ambient[0], (0.1, 0.2, 0.3)) and np.allclose(s.light_diffuse[0], (0.4, 0.5, 0.6))
    assert np.allclose(s.light_specular[0], (0.7, 0.8, 0.9)) and np.allclose(s.light_attenuation[0], (1, 0.5, 0.25))
    assert s.light_spot_cutoff[0] == 40 and s.light_spot_exponent[0] == 3


def test_invisible_light_and_headlight(tmp_path):
    s = load(tmp_path, light('def SphereLight "L" { token visibility = "invisible" }'))
    assert s.light_paths == ("<headlight>",)
    assert np.allclose(s.light_position[0], s.camera.eye) and np.allclose(s.light_attenuation[0], (1, 0, 0))
    assert np.allclose(s.light_diffuse[0], 1 / math.pi) and np.allclose(s.light_ambient[0], 0)   # usdview's
    s = load(tmp_path, quad(), camera_light="off")
    assert s.num_lights == 0


def test_color_temperature_and_huge_values_saturate(tmp_path):
    """enableColorTemperature multiplies the colour by the blackbody colour (as Storm); finite
    inputs too large for float32 saturate instead of becoming Inf."""
    from pxr import UsdLux
    s = load(tmp_path, light('def SphereLight "L" { bool inputs:normalize = 1  bool inputs:enableColorTemperature = 1  '
                             'float inputs:colorTemperature = 3000 }'))
    assert np.allclose(s.light_diffuse[0], np.array(UsdLux.BlackbodyTemperatureAsRgb(3000)) / math.pi, rtol=1e-6)
    s = load(tmp_path, light('def SphereLight "L" { float inputs:exposure = 1e6  float inputs:radius = 1e30 }'))
    assert np.all(np.isfinite(s.light_diffuse)) and s.light_diffuse.max() == np.finfo(np.float32).max
