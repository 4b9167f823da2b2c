"""Small .usda scenes written from text, for the loader's tests."""
import textwrap

from clshade import usd

QUAD = """
def Mesh "Quad" {
    point3f[] points = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]
    int[] faceVertexCounts = [4]
    int[] faceVertexIndices = [0, 1, 2, 3]
    uniform token subdivisionScheme = "none"
    %s
}
"""


def load(tmp_path, body, header="", name="s.usda", **kw):
    p = tmp_path / name
    # one-line prims in the tests: "{ a  b }" stands for a and b on lines of their own
    body = textwrap.dedent(body).replace("{ ", "{\n").replace(" }", "\n}").replace("  ", "\n")
    p.write_text(f'#usda 1.0\n(\n{header}\n)\n' + body)
    return usd.load(str(p), **kw)


def quad(extra=""):
    return QUAD % extra

def light(body):
    return body + quad()
