"""Our shader pack is SAPIEN's minimal pack edited at run time; an unexpected SAPIEN shader is
refused with the edit that did not apply."""

from __future__ import annotations

import pytest

from sim.errors import SimError
from sim.shader_pack import SAPIEN_SHADERS, opaque_fragment_shader, opaque_minimal_pack

pytestmark = pytest.mark.sim


def _sapien_fragment() -> str:
    return (SAPIEN_SHADERS / "minimal" / "gbuffer.frag").read_text()


def test_the_pack_has_no_ibl_no_composite_pass_and_writes_color() -> None:
    pack = opaque_minimal_pack()
    assert sorted(p.name for p in pack.iterdir()) == ["gbuffer.frag", "gbuffer.vert", "shadow.vert"]
    assert (pack.parent / "common" / "lights.glsl").is_file()  # included as ../common
    fragment = (pack / "gbuffer.frag").read_text()
    for gone in ("samplerEnvironment", "samplerBRDFLUT", "IBL", "outColorRaw",
                 "outPositionSegmentation", "wnormal"):  # fmt: skip
        assert gone not in fragment, gone
    assert "layout(location = 0) out vec4 outColor;" in fragment
    assert fragment.count("outColor = ") == 1


def test_a_sapien_shader_that_differs_is_refused_naming_the_edit() -> None:
    changed = _sapien_fragment().replace("color += specularIBL(", "color += otherIBL(")
    with pytest.raises(SimError, match="the specularIBL term found 0 times"):
        opaque_fragment_shader(changed)
