"""The camera's fast shader pack, derived at run time from SAPIEN's installed ``minimal`` pack.

SAPIEN's ``minimal`` pack shades with lights plus image-based lighting (IBL) from the
scene's environment map, then a composite pass puts the picture over that map. SAPIEN's
default environment map is black, so for our opaque scenes both only add zero, yet on lavapipe
they took ~40 % of a 640x480 frame, and setting the IBL up (a BRDF look-up table, a filtered
cube map) made the first frame take 4–7 s (0.12–0.15 s without). The pack built here is
SAPIEN's, with its G-buffer fragment shader edited to write the lit colour straight to
``Color``: no IBL samplers, no IBL terms, no PositionSegmentation output, and no composite
pass. The pictures are the same bytes (`tests/sim/test_camera_render.py`).

It is built from the files of the installed ``sapien`` package, not kept in this repository;
each edit must apply exactly once, so a SAPIEN whose shader differs fails here, loudly.
"""

from __future__ import annotations

import atexit
import functools
import re
import shutil
from pathlib import Path

import sapien

from sim.assets import new_asset_folder
from sim.errors import SimError

SAPIEN_SHADERS = Path(sapien.__file__).resolve().parent / "vulkan_shader"
PACK_NAME = "minimal_opaque"
_COPIED = ("gbuffer.vert", "shadow.vert")  # unchanged; the composite pass is left out
_IBL_FUNCTIONS = ("getBackgroundColor", "diffuseIBL", "specularIBL")


@functools.cache
def opaque_minimal_pack() -> Path:
    """The pack's folder (built once per process, removed at exit)."""
    root = new_asset_folder()
    atexit.register(shutil.rmtree, root, True)
    pack = root / PACK_NAME
    pack.mkdir()
    source = SAPIEN_SHADERS / "minimal"
    for name in _COPIED:
        shutil.copyfile(source / name, pack / name)
    shutil.copytree(SAPIEN_SHADERS / "common", root / "common")  # the pack includes ../common
    fragment = (source / "gbuffer.frag").read_text()
    (pack / "gbuffer.frag").write_text(opaque_fragment_shader(fragment))
    return pack


def opaque_fragment_shader(text: str) -> str:
    """SAPIEN's minimal G-buffer fragment shader without IBL, writing ``Color`` directly.

    Raises:
        SimError: If an edit does not find what it removes or replaces exactly once.
    """
    for sampler in ("samplerEnvironment", "samplerBRDFLUT"):
        text = _edit(text, rf"\n[^\n]*uniform sampler\w+ {sampler};", "", sampler)
    text = _edit(text, r"\n\s*vec3 wnormal = [^;]*;", "", "the IBL normal")
    for term in ("diffuseIBL", "specularIBL"):
        text = _edit(text, rf"\n\s*color \+= {term}\([^;]*\);", "", f"the {term} term")
    for function in _IBL_FUNCTIONS:  # now called nowhere
        text = _remove_function(text, function)
    text = _edit(
        text,
        r"layout\(location = 0\) out vec4 outColorRaw;",
        "layout(location = 0) out vec4 outColor;",
        "the colour output",
    )
    text = _edit(text, r"\n[^\n]*out ivec4 outPositionSegmentation;", "", "the position output")
    text = _edit(text, r"\boutColorRaw = ", "outColor = ", "the colour write")
    return _edit(text, r"\n\s*outPositionSegmentation = [^;]*;", "", "the position write")


def _edit(text: str, pattern: str, replacement: str, what: str) -> str:
    new, count = re.subn(pattern, replacement, text)
    if count != 1:
        raise SimError(
            f"SAPIEN's minimal gbuffer.frag: {what} found {count} times, expected once "
            f"(a SAPIEN other than 3.0.3?)"
        )
    return new


def _remove_function(text: str, name: str) -> str:
    """Remove the definition of the GLSL function `name` (signature through its closing
    brace, and the blank line after it)."""
    match = re.search(rf"\n[\w ]+\b{name}\([^)]*\)\s*{{", text)
    if match is None or text.count(f"{name}(") != 1:
        raise SimError(f"SAPIEN's minimal gbuffer.frag: function {name} not found once")
    depth, end = 1, match.end()
    while depth:
        depth += {"{": 1, "}": -1}.get(text[end], 0)
        end += 1
    # from the signature's line (the newline before it stays) through the blank line after
    return text[: match.start() + 1] + text[end:].removeprefix("\n").removeprefix("\n")
