"""The command line of substitution by properties: the reason in the printed plan, ``pragmata why`` on a scene."""

from __future__ import annotations

from pathlib import Path

from cli_run import run

ROOT = Path(__file__).resolve().parent.parent.parent
STONE = str(ROOT / "scenes" / "knock_nail_stone.yaml")
SPONGE = str(ROOT / "tests" / "fixtures" / "reasoner" / "substitution" / "sponge_only.yaml")


def test_plan_prints_the_substitutes_reason_as_a_comment() -> None:
    out, _ = run("plan", STONE)
    assert out.splitlines() == [
        "_object.pick stone right_arm table", "_hammer.knock stone nail right_arm",
        "; no _hammer in the world: _hammer.knock ?h: stone substitutes for _hammer (pc:elasticModulus 50000 MPa "
        ">= 1000 MPa, pc:flatFaceWidth 0.06 m >= 0.02 m, pc:mass 0.73 kg >= 0.3 kg)"]


def test_no_plan_and_why_name_the_sponges_failing_properties() -> None:
    _, err = run("plan", SPONGE, code=1)
    assert "sponge (sponge) refused: pc:elasticModulus 0.1 MPa < 1000 MPa; pc:mass 0.02 kg < 0.3 kg" in err
    out, _ = run("why", SPONGE, "sponge")
    text = (ROOT / "ontology" / "substitution.ttl").read_text().splitlines()

    def at(prop: str) -> str:  # the line of the knock's need of ``prop`` (the first such need in the file)
        return f"[substitution.ttl:{next(i for i, x in enumerate(text, 1) if f'pc:property pc:{prop} ' in x)}]"

    assert out.splitlines()[1:] == [
        "  sponge (sponge): refused",
        f"    FAIL pc:elasticModulus 0.1 MPa < 1000 MPa {at('elasticModulus')}",
        f"    ok   pc:flatFaceWidth 0.07 m >= 0.02 m {at('flatFaceWidth')}",
        f"    FAIL pc:mass 0.02 kg < 0.3 kg {at('mass')}"]
    _, err = run("why", SPONGE, "--attempt", "knock_1", code=2)
    assert "--attempt is for a trace (.json)" in err
