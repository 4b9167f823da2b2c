"""Coverage against Storm's own baselines (storm_cases.py): every case is rendered, the table
is printed (`pytest tests/storm -s -n0`: in one process, where -s shows it), and the cases
listed in passing.txt must keep an IoU of at least 0.95; at least 90 % of the cases in scope
must pass. Colours are compared too where both cover (edges aside), each case lit as the test
driver lights it: the mean absolute sRGB difference in 8-bit steps, and that difference without
either image's brightest tenth (Storm's GGX highlights against Blinn's); the cases listed in
colour_passing.txt must stay within COLOUR_STEPS."""
from pathlib import Path

import pytest

import storm_cases as S

PASSING = Path(__file__).with_name("passing.txt")
COLOUR_PASSING = Path(__file__).with_name("colour_passing.txt")
THRESHOLD = 0.95
COLOUR_STEPS = 12

pytestmark = pytest.mark.skipif(not (S.STORM / "CMakeLists.txt").is_file(),
                                reason="../shared/storm_tests is not beside the project")


@pytest.fixture(scope="module")
def results(renderer):
    return {c.name: S.run(renderer, c) for c in S.cases()}


def table(results) -> str:
    lines = [f"{'case':64s} {'IoU':>6s} {'ours':>6s} {'Storm':>6s} {'bright':>6s} {'colour':>6s} {'no-hl':>6s} "
             f"{'alpha':>6s}  note   (ours, Storm: covered fraction; bright: our mean sRGB value over Storm's; colour: "
             "mean absolute sRGB difference in steps; no-hl: the same without either image's brightest tenth; alpha: "
             "where the baseline has alpha, the mean difference of fractional coverage at the edges, in steps)"]
    for r in results.values():
        note = (S.OUT_OF_SCOPE.get(r["scope"], "") if r["scope"] else
                "" if r["iou"] >= THRESHOLD else "MISS: " + (S.known_miss(r["case"]) or "?"))
        lines.append(f"{r['case'][:64]:64s} {r['iou']:6.3f} {r['ours']:6.3f} {r['storm']:6.3f} {r['brightness']:6.2f} "
                     f"{r['colour']:6.1f} {r['specular']:6.1f} {r['alpha']:6.1f}  {note}")
    in_scope = [r for r in results.values() if not r["scope"]]
    passed = sum(r["iou"] >= THRESHOLD for r in in_scope)
    coloured = [r for r in in_scope if r["colour"] == r["colour"]]
    close = sum(r["colour"] <= COLOUR_STEPS for r in coloured)
    lines.append(f"{passed} of {len(in_scope)} cases in scope reach IoU {THRESHOLD} "
                 f"({100 * passed / max(1, len(in_scope)):.1f} %); {len(results) - len(in_scope)} out of scope")
    lines.append(f"{close} of {len(coloured)} cases in scope with pixels both cover are within {COLOUR_STEPS} steps "
                 f"of Storm's colours ({100 * close / max(1, len(coloured)):.1f} %)")
    return "\n".join(lines)


def test_cases_found():
    assert len(S.cases()) > 150


def test_listed_cases_keep_passing(results):
    print("\n" + table(results))
    listed = [n for n in PASSING.read_text().split() if n]
    missing = [n for n in listed if n not in results]
    assert not missing, f"cases gone from the suite: {missing[:5]}"
    failing = {n: round(results[n]["iou"], 3) for n in listed if results[n]["iou"] < THRESHOLD}
    assert not failing, f"cases below IoU {THRESHOLD}: {failing}"


def test_listed_cases_keep_their_colours(results):
    listed = [n for n in COLOUR_PASSING.read_text().split() if n] if COLOUR_PASSING.exists() else []
    far = {n: round(results[n]["colour"], 1) for n in listed if n in results and not results[n]["colour"] <= COLOUR_STEPS}
    assert not far, f"cases more than {COLOUR_STEPS} steps from Storm's colours: {far}"


def test_ninety_percent_of_the_cases_in_scope(results):
    in_scope = [r for r in results.values() if not r["scope"]]
    passed = sum(r["iou"] >= THRESHOLD for r in in_scope)
    assert passed >= 0.9 * len(in_scope), f"{passed} of {len(in_scope)}"
