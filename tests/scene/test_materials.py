"""Storm's UsdPreviewSurface mapping (clshade/scene/materials.py): the constant mapping, and
every textured slot's k v + c equal to the constant mapping of the value v."""
import numpy as np
import pytest

from clshade.scene.materials import preview_surface, shininess, textured_slots
from clshade.scene.textures import TextureSlot


def test_storms_mapping():
    assert shininess(0) == 128 and shininess(1) == 8 and shininess(0.5) == 68 and shininess(-3) == 128
    s = preview_surface((0.5, 0.2, 0.1), metallic=0.25, roughness=0.5)
    assert s.diffuse == pytest.approx((0.375, 0.15, 0.075))                       # d (1 - m)
    assert s.specular == pytest.approx((0.04 * 0.75 + 0.125, 0.03 + 0.05, 0.03 + 0.025))
    spec = preview_surface((0.5, 0.2, 0.1), specular=(0.3, 0.3, 0.3), metallic=0.9, specular_workflow=True)
    assert spec.diffuse == (0.5, 0.2, 0.1) and spec.specular == (0.3, 0.3, 0.3) and spec.diffuse_scale == 1


@pytest.mark.parametrize("name", ["diffuseColor", "metallic", "roughness", "emissiveColor"])
@pytest.mark.parametrize("v", [0.0, 0.3, 1.0])
def test_a_textured_slot_is_the_constant_mapping_of_its_value(name, v):
    const = {"diffuseColor": (0.6, 0.4, 0.2), "metallic": 0.3, "roughness": 0.4, "emissiveColor": (0.1, 0.1, 0.1)}
    slots = textured_slots({name}, const, specular_workflow=False)
    value = dict(const, **{name: (v, v, v) if name.endswith("Color") else v})
    surface = preview_surface(value["diffuseColor"], value["emissiveColor"], metallic=value["metallic"],
                              roughness=value["roughness"])
    want = {TextureSlot.DIFFUSE: surface.diffuse, TextureSlot.SPECULAR: surface.specular,
            TextureSlot.SHININESS: (surface.shininess,) * 3, TextureSlot.EMISSIVE: surface.emissive}
    assert slots, name
    for slot, f in slots.items():
        assert f.input == name
        assert np.asarray(f.k) * v + np.asarray(f.c) == pytest.approx(np.asarray(want[slot])), (name, slot)
