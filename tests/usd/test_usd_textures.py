"""The loader's textures (docs/spec.md §7): UsdUVTexture and its st, transform, wraps, scale and
bias, colour space, each image once, cut-outs, and the warnings."""
import numpy as np
import pytest
from PIL import Image

from clshade.scene.textures import BindingRecord as R
from clshade.scene.textures import Channel, TextureFilter, TextureSlot, Wrap


ST = ('texCoord2f[] primvars:st = [(0, 0), (2, 0), (2, 2), (0, 2)] (interpolation = "faceVarying")\n'
      'rel material:binding = </M>')


def textured(file="./checker.png", output="rgb", input_name="diffuseColor", extra_tex="", extra_surface="",
             transform=False, varname='"st"'):
    st_source = "</M/Xf.outputs:result>" if transform else "</M/St.outputs:result>"
    xf = """
    def Shader "Xf" {
        uniform token info:id = "UsdTransform2d"
        float2 inputs:in.connect = </M/St.outputs:result>
        float2 inputs:scale = (2, 1)
        float inputs:rotation = 90
        float2 inputs:translation = (0.5, 0)
        float2 outputs:result
    }""" if transform else ""
    kind = "float3" if output == "rgb" else "float"
    return f"""
def Material "M" {{
    token outputs:surface.connect = </M/S.outputs:surface>
    string inputs:coords = {varname}
    def Shader "S" {{
        uniform token info:id = "UsdPreviewSurface"
        {'color3f' if output == 'rgb' else 'float'} inputs:{input_name}.connect = </M/Tex.outputs:{output}>
        {extra_surface}
        token outputs:surface
    }}
    def Shader "St" {{
        uniform token info:id = "UsdPrimvarReader_float2"
        string inputs:varname.connect = </M.inputs:coords>
        float2 outputs:result
    }}{xf}
    def Shader "Tex" {{
        uniform token info:id = "UsdUVTexture"
        asset inputs:file = @{file}@
        float2 inputs:st.connect = {st_source}
        {extra_tex}
        {kind} outputs:{output}
    }}
}}
"""


def quad_with(extra):
    return f"""
def Mesh "Quad" (prepend apiSchemas = ["MaterialBindingAPI"]) {{
    point3f[] points = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]
    int[] faceVertexCounts = [4]
    int[] faceVertexIndices = [0, 1, 2, 3]
    uniform token subdivisionScheme = "none"
    {extra}
}}
"""


@pytest.fixture
def checker(tmp_path):
    img = np.zeros((8, 8, 3), np.uint8)
    img[:4, :4] = img[4:, 4:] = (255, 0, 0)                   # red top-left and bottom-right
    img[:4, 4:] = img[4:, :4] = (0, 0, 255)
    Image.fromarray(img).save(tmp_path / "checker.png")
    Image.fromarray(img[..., 0]).save(tmp_path / "grey.png")  # one channel: raw under auto
    return tmp_path


def _write(tmp_path, text):
    p = tmp_path / "s.usda"
    p.write_text("#usda 1.0\n" + text)
    from clshade import usd
    return usd.load(str(p))


def test_a_texture_is_a_binding_with_its_st_per_corner(checker):
    s = _write(checker, textured(extra_tex='token inputs:wrapS = "mirror"\ntoken inputs:wrapT = "clamp"\n'
                                          'float4 inputs:scale = (0.5, 0.5, 0.5, 1)\nfloat4 inputs:bias = (0.1, 0, 0, 0)')
               + quad_with(ST))
    tex = s.textures
    assert tex is not None and tex.num_bindings == 1 and s.warnings == ()
    b = tex.bindings[0]
    assert b[R.CHANNEL] == Channel.RGB and b[R.DECODE] == 1                 # auto: 8-bit RGB is sRGB
    assert (b[R.WRAP_S], b[R.WRAP_T]) == (Wrap.MIRROR, Wrap.CLAMP)
    assert np.allclose(b[R.SCALE:R.SCALE + 3], 0.5) and np.allclose(b[R.BIAS:R.BIAS + 3], (0.1, 0, 0))
    assert tex.mat_slots[s.tri_material[0], TextureSlot.DIFFUSE] == 0
    assert tex.levels[int(b[R.LEVEL0])][1:3].tolist() == [8, 8] and b[R.LEVELS] == 4
    assert sorted(map(tuple, s.uv.tolist())) == [(0, 0), (0, 2), (2, 0), (2, 2)]
    # stored bottom row first: st (0, 0) is the image's lower-left texel, blue
    assert tuple(tex.texels[0][:3]) == (0, 0, 255)


def test_usd_transform2d_and_an_interface_varname(checker):
    s = _write(checker, textured(transform=True, varname='"uvs"') + quad_with(ST.replace("primvars:st", "primvars:uvs")))
    b = s.textures.bindings[0]
    A = b[R.XFORM:R.XFORM + 6].reshape(2, 3)
    # scale (2, 1), then 90 degrees, then (0.5, 0): (s, t) -> (-t + 0.5, 2 s)
    assert np.allclose(A, [[0, -1, 0.5], [2, 0, 0]], atol=1e-12)
    assert len(s.uv) == 4


def test_a_single_channel_output_and_roughness(checker):
    s = _write(checker, textured("./grey.png", output="r", input_name="roughness") + quad_with(ST))
    b = s.textures.bindings[0]
    assert b[R.CHANNEL] == Channel.R and b[R.DECODE] == 0                   # auto: a grey image is raw
    # shininess = (1 - r) 120 + 8 = 128 - 120 r
    assert np.allclose(b[R.SCALE:R.SCALE + 3], -120) and np.allclose(b[R.BIAS:R.BIAS + 3], 128)
    assert s.textures.mat_slots[0, TextureSlot.SHININESS] == 0


def test_metallic_texture_drives_diffuse_and_specular(checker):
    s = _write(checker, textured("./grey.png", output="r", input_name="metallic",
                                 extra_surface="color3f inputs:diffuseColor = (0.5, 0.4, 0.3)") + quad_with(ST))
    slots = s.textures.mat_slots[0]
    d, sp = s.textures.bindings[slots[TextureSlot.DIFFUSE]], s.textures.bindings[slots[TextureSlot.SPECULAR]]
    assert np.allclose(d[R.SCALE:R.SCALE + 3], [-0.5, -0.4, -0.3]) and np.allclose(d[R.BIAS:R.BIAS + 3], [0.5, 0.4, 0.3])
    assert np.allclose(sp[R.SCALE:R.SCALE + 3], [0.46, 0.36, 0.26]) and np.allclose(sp[R.BIAS:R.BIAS + 3], 0.04)
    assert len(s.textures.levels) == 4                          # one image for both slots


def test_one_image_for_many_materials_and_instances(checker):
    mats = "".join(textured().replace('"M"', f'"M{i}"').replace("</M/", f"</M{i}/").replace("</M.", f"</M{i}.")
                   .replace("diffuseColor.connect", "diffuseColor.connect").replace(
                       "token outputs:surface\n", f"float inputs:roughness = {0.1 * i}\ntoken outputs:surface\n", 1)
                   for i in range(3))
    meshes = "".join(quad_with(ST.replace("</M>", f"</M{i}>")).replace('"Quad"', f'"Q{i}"') for i in range(3))
    s = _write(checker, mats + meshes)
    assert s.textures.num_bindings == 3 and len(s.textures.levels) == 4      # three bindings, one image
    assert s.textures.texels.shape[0] == 64 + 16 + 4 + 1


def test_renders_the_checks(checker, renderer):
    s = _write(checker, textured() + quad_with(ST)).with_settings(width=64, height=48)
    img = renderer.render(s).image[..., :3].astype(int)
    red = (img[..., 0] > 2 * img[..., 2] + 20).sum()
    blue = (img[..., 2] > 2 * img[..., 0] + 20).sum()
    assert red > 200 and blue > 200                                          # both colours, not a mean


def test_opacity_threshold_cut_outs(checker):
    alpha = np.zeros((4, 4, 4), np.uint8)
    alpha[..., 3] = 255
    alpha[:2, :, 3] = 0
    Image.fromarray(alpha).save(checker / "alpha.png")
    s = _write(checker, textured("./alpha.png", output="a", input_name="opacity",
                                 extra_surface="float inputs:opacityThreshold = 0.5") + quad_with(ST))
    b = s.textures.bindings[s.textures.mat_slots[0, TextureSlot.OPACITY]]
    assert b[R.CHANNEL] == Channel.A and b[R.THRESHOLD] == 0.5
    # a constant opacity below the threshold: the material is not drawn at all
    const = textured(extra_surface="float inputs:opacity = 0.2\nfloat inputs:opacityThreshold = 0.5")
    assert _write(checker, const + quad_with(ST)).num_triangles == 0


def test_normal_maps_warn_once_and_a_missing_st_says_so(checker):
    s = _write(checker, textured(extra_surface="normal3f inputs:normal.connect = </M/Tex.outputs:rgb>")
               + quad_with("rel material:binding = </M>"))
    assert any("normal maps" in w for w in s.warnings)
    assert any("st primvar" in w for w in s.warnings)
    assert len(s.warnings) == 2


def test_an_unconnected_st_is_a_constant_point(checker):
    """A UsdUVTexture whose st is not connected (the car kit's colour swatches) is sampled at
    its inputs:st, (0, 0) by default: no primvar is read and nothing is warned of."""
    text = textured().replace('float2 inputs:st.connect = </M/St.outputs:result>', 'float2 inputs:st = (0.75, 0.25)')
    s = _write(checker, text + quad_with("rel material:binding = </M>"))
    b = s.textures.bindings[0]
    assert np.allclose(b[R.XFORM:R.XFORM + 6], [0, 0, 0.75, 0, 0, 0.25])
    assert s.warnings == ()


def test_the_file_connected_to_the_material_interface_wins(checker):
    """Storm's testPreviewSurfaceTexture: a UsdUVTexture's file connected to the Material's
    interface reads the interface's asset; its own authored value is ignored."""
    img = np.zeros((2, 2, 3), np.uint8)
    img[..., 1] = 255
    Image.fromarray(img).save(checker / "green.png")
    text = textured().replace('    string inputs:coords = "st"',
                              '    string inputs:coords = "st"\n    asset inputs:tex = @./green.png@').replace(
        'asset inputs:file = @./checker.png@', 'asset inputs:file = @./checker.png@\n        asset inputs:file.connect = </M.inputs:tex>')
    s = _write(checker, text + quad_with(ST))
    assert s.textures.levels[0][1:3].tolist() == [2, 2]                     # green.png, not the checker
    assert tuple(s.textures.texels[0][:3]) == (0, 255, 0)


def test_images_are_decoded_once_across_loads(checker, monkeypatch):
    """--frames loads the stage once a frame: its images (and mip chains) are decoded once."""
    from clshade.usd import images
    calls = []
    decode = images._pixels
    monkeypatch.setattr(images, "_cache", type(images._cache)())
    monkeypatch.setattr(images, "_pixels", lambda path: calls.append(path) or decode(path))
    for _ in range(3):
        s = _write(checker, textured() + quad_with(ST))
        assert s.textures.num_bindings == 1
    assert len(calls) == 1


def test_mip_chains_are_kept_on_disk_by_the_images_bytes(checker, monkeypatch):
    """A new process reads an image's mip chain and histogram back from clshade's cache folder
    (keyed by the file's bytes: a changed image is a new key); a damaged entry is built again."""
    from clshade.usd import images
    monkeypatch.setenv("CLSHADE_CACHE_DIR", str(checker / "cache"))
    Image.fromarray(np.random.default_rng(0).integers(0, 256, (37, 64, 3), np.uint8)).save(checker / "checker.png")

    def fresh_load():
        monkeypatch.setattr(images, "_cache", type(images._cache)())      # as a new process starts
        return _write(checker, textured() + quad_with(ST)).textures
    built = fresh_load()
    kept = sorted((checker / "cache" / "mips").glob("*.npy"))
    assert [p.name.split(".", 1)[1] for p in kept] == ["1.37x64.npy", "hist.npy"]
    monkeypatch.setattr(images, "mip_chain", lambda *a: pytest.fail("built again"))
    read = fresh_load()
    assert np.array_equal(read.texels, built.texels) and np.array_equal(read.levels, built.levels)
    monkeypatch.undo()
    monkeypatch.setenv("CLSHADE_CACHE_DIR", str(checker / "cache"))
    chain = next(p for p in kept if "x64" in p.name)
    chain.write_bytes(chain.read_bytes()[:50])                              # damaged
    assert np.array_equal(fresh_load().texels, built.texels)


def test_a_mean_kept_on_disk_needs_no_decoding(checker, monkeypatch):
    """A new process takes an image's mean from its histogram in clshade's cache folder and its
    header: the pixels are not decoded (the OpenChessSet's metallic textures are read for their
    means only)."""
    from pxr import Usd
    from clshade.usd import images
    from clshade.usd.reader import Reader
    monkeypatch.setenv("CLSHADE_CACHE_DIR", str(checker / "cache"))
    path = str(checker / "checker.png")

    def mean():
        monkeypatch.setattr(images, "_cache", type(images._cache)())      # as a new process starts
        return images.image_mean(Reader(path, Usd.TimeCode.Default()), None, path, "checker.png", "sRGB")
    first = mean()
    assert np.allclose(first[:3], [0.5, 0, 0.5])                         # half red, half blue
    monkeypatch.setattr(images, "_pixels", lambda p: pytest.fail("decoded"))
    assert np.array_equal(mean(), first)


def test_the_memory_budget_refuses_the_image_that_would_pass_it(tmp_path, monkeypatch):
    """Images are charged to the budget from their headers, in the order the load meets them:
    the first fits, the second (which would pass the budget with it) falls back, with a warning."""
    from pxr import Usd
    from clshade.scene import limits
    from clshade.usd import images
    from clshade.usd.reader import Reader
    paths = []
    for k in range(2):
        paths.append(str(tmp_path / f"t{k}.png"))
        Image.fromarray(np.full((256, 256, 3), 40 * k, np.uint8)).save(paths[-1])
    one = 256 * 256 * limits.BYTES_PER_TEXEL
    monkeypatch.setenv("CLSHADE_MEMORY_GB", str(1.5 * one / limits.GIB))
    rd = Reader(paths[0], Usd.TimeCode.Default())
    assert images.image_header(rd, None, paths[0], "t0.png") == (256, 256, True)
    assert images.image_mean(rd, None, paths[1], "t1.png") is None
    assert images.read_image(rd, None, paths[0], "t0.png")[0].shape == (256, 256, 4)
    budget = [entry for kind, entry in rd.kinds.items() if "budget" in kind]    # [count, prim, detail]
    assert len(budget) == 1 and budget[0][2].startswith("t1.png")


def test_a_textured_opacity_without_threshold_blends_with_the_texture(checker, renderer):
    """Half the texture opaque, half at alpha 0.25: the quad shows its colour where opaque and a
    quarter of it over the black background elsewhere (docs/spec.md §8), against the exact image."""
    from clshade.reference.coverage import exact_image
    alpha = np.full((4, 4, 4), 255, np.uint8)
    alpha[:2, :, 3] = 64
    Image.fromarray(alpha).save(checker / "alpha.png")
    s = _write(checker, textured("./alpha.png", output="a", input_name="opacity") + quad_with(ST))
    s = s.with_settings(width=48, height=36, texture_filter=TextureFilter.NEAREST)
    assert s.translucent_triangles().all() and not s.warnings
    frame = renderer.render(s, read_back=True)
    a = frame.color[..., 3][frame.color[..., 3] > 0]           # (the opaque plane, vis_tri, is empty)
    assert np.isclose(a, 64 / 255, atol=1 / 255).any() and np.isclose(a, 1.0).any()
    exact, ex_alpha, edge = exact_image(s)
    inside = ~edge & (ex_alpha > 0)
    assert np.abs(frame.color[..., 3] - ex_alpha)[inside].max() <= 1 / 255
    assert np.abs(frame.color[..., :3] - exact)[inside].max() <= 1 / 255


def test_mip_chains_built_side_by_side_are_the_ones_built_alone(tmp_path, monkeypatch):
    """usd/images.py LevelBuilder: several images' chains on threads, into the cache that
    mip_levels reads; each equal to its chain built alone, in one thread."""
    from clshade.scene.textures import mip_chain
    from clshade.usd import images
    monkeypatch.setenv("CLSHADE_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(images, "_cache", images.OrderedDict())
    monkeypatch.setattr(images.os, "cpu_count", lambda: 4)
    rng = np.random.default_rng(3)
    pictures = [rng.integers(0, 256, (64 + 8 * k, 32, 4), dtype=np.uint8) for k in range(5)]
    items = [(str(tmp_path / f"t{k}.png"), p, k % 2 == 0) for k, p in enumerate(pictures)]
    for path, rgba, _ in items:
        Image.fromarray(rgba).save(path)
    with images.LevelBuilder() as levels:
        for path, _, decode in items:
            levels.start(path, decode)
        levels.finish()
    assert sum(1 for key in images._cache if key[0] == "levels") == len(items)
    for path, rgba, decode in items:
        kept = images.mip_levels(path, rgba, decode)
        alone = [rgba[::-1]] + mip_chain(rgba[::-1], decode)[1:]
        assert len(kept) == len(alone) and all(np.array_equal(a, b) for a, b in zip(kept, alone))


def test_a_load_that_fails_cancels_the_mip_chains_not_begun(tmp_path, monkeypatch):
    """Leaving a LevelBuilder (the load's context) on an error waits only for the chains begun."""
    import threading
    import time
    from clshade.usd import images
    monkeypatch.setattr(images.os, "cpu_count", lambda: 2)
    built, gate = [], threading.Event()

    def slow(path, rgba, decode):
        gate.wait(5)
        built.append(path)
    monkeypatch.setattr(images, "mip_levels", slow)
    monkeypatch.setattr(images, "_pixels", lambda path: np.zeros((4, 4, 4), np.uint8))
    with pytest.raises(RuntimeError):
        with images.LevelBuilder() as levels:
            for k in range(20):
                levels.start(str(tmp_path / f"t{k}.png"), False)
            time.sleep(0.05)                       # the two threads have each begun one
            gate.set()
            raise RuntimeError("a bad mesh")
    assert 2 <= len(built) < 20


def test_textured_materials_start_their_mip_chains_as_they_are_met(monkeypatch):
    """Each textured binding's chain is begun by the material that binds it, while the meshes are
    still being read (before the textures are assembled)."""
    from pathlib import Path
    from clshade import usd
    from clshade.usd import images, loader
    order = []
    monkeypatch.setattr(images.LevelBuilder, "start", lambda self, path, decode: order.append(Path(path).name))
    real = loader.build_textures
    monkeypatch.setattr(loader, "build_textures", lambda *a: (order.append(None), real(*a))[1])
    scene = usd.load(Path(__file__).resolve().parents[2] / "scenes_usd" / "textured.usda")
    begun = order[:order.index(None)]
    assert begun and set(begun) == {Path(n.rsplit("(", 1)[1].rstrip(")")).name for n in scene.textures.names}


def test_the_histograms_of_the_mean_colours_count_each_channel():
    """images.count_codes counts the channels two at a time (their byte pairs as 16-bit codes):
    the counts of one bincount per channel, on an odd-sized image."""
    from clshade.usd import images
    rgba = np.random.default_rng(3).integers(0, 256, (37, 51, 4), dtype=np.uint8)
    rgba[0, :, 2] = 255                                   # a code only one channel has much of
    want = np.stack([np.bincount(rgba[..., ch].ravel(), minlength=256) for ch in range(4)])
    got = images.count_codes(rgba)
    assert got.dtype == np.int64 and np.array_equal(got, want)
