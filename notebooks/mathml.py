"""TeX math in the notebooks' markdown as MathML, for the offline HTML (``make notebooks``).

Browsers render MathML Core themselves, so the HTML needs no MathJax (remote, or some
megabytes embedded). The math is found by nbconvert's own markdown parser (mistune with
nbconvert's math rules: ``$...$``, ``$$...$$``, ``\\(...\\)``, ``\\[...\\]`` and
``\\begin{env}...\\end{env}``), the parser that leaves code spans and code blocks alone,
and converted by latex2mathml. TeX latex2mathml cannot convert faithfully stays as its
source, as nbconvert writes it for MathJax, rather than becoming wrong math or an error.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from typing import Any

from jinja2 import pass_context
from latex2mathml.commands import MATRICES
from latex2mathml.converter import convert
from nbconvert import HTMLExporter
from nbconvert.filters.markdown_mistune import IPythonRenderer, MarkdownWithMath

MATHML_NS = "{http://www.w3.org/1998/Math/MathML}"
#: the elements latex2mathml writes that are MathML presentation markup; anything else
#: (``\text{<b>..</b>}`` passes its text through unescaped) is not turned into markup
ELEMENTS = frozenset(
    "math mrow mi mn mo ms mtext mspace msub msup msubsup mfrac msqrt mroot mover munder "
    "munderover mtable mtr mtd mlabeledtr mstyle mpadded mphantom menclose merror "
    "mmultiscripts mprescripts none semantics annotation".split()
)
#: the environments latex2mathml lays out; it drops the others' \begin and \end silently
ENVIRONMENTS = frozenset(m.removeprefix("\\") for m in MATRICES)
_BEGIN = re.compile(r"\\begin\s*\{([^}]*)\}")
_BRACE = re.compile(r"(?<!\\)[{}]")


def _balanced(tex: str) -> bool:
    depth = 0
    for m in _BRACE.finditer(tex):
        depth += 1 if m.group() == "{" else -1
        if depth < 0:
            return False
    return depth == 0


def _faithful(mathml: str) -> bool:
    """Well-formed MathML only, no links; an unknown command comes back as ``<mi>\\cmd``."""
    try:
        root = ET.fromstring(mathml)
    except ET.ParseError:
        return False
    for el in root.iter():
        if not el.tag.startswith(MATHML_NS) or el.tag[len(MATHML_NS) :] not in ELEMENTS:
            return False
        if "href" in el.attrib or any(a.lower().startswith("on") for a in el.attrib):
            return False
        if el.tag == MATHML_NS + "mi" and (el.text or "").startswith("\\"):
            return False
    return True


def tex_to_mathml(tex: str, display: bool) -> str | None:
    """``tex`` (the math without its delimiters) as a ``<math>`` element, block if
    ``display``; None where latex2mathml fails on it or would render it wrongly."""
    if not tex.strip() or not _balanced(tex):
        return None
    if any(name.strip() not in ENVIRONMENTS for name in _BEGIN.findall(tex)):
        return None
    try:
        mathml = convert(tex, display="block" if display else "inline")
    except Exception:  # latex2mathml's errors have no common base class
        return None
    return mathml if _faithful(mathml) else None


class MathMLRenderer(IPythonRenderer):
    """nbconvert's markdown renderer, writing math as MathML where it converts."""

    def block_math(self, body: str) -> str:
        mathml = tex_to_mathml(body, display=True)
        return super().block_math(body) if mathml is None else mathml

    def inline_math(self, body: str) -> str:
        mathml = tex_to_mathml(body, display=False)
        return super().inline_math(body) if mathml is None else mathml

    def latex_environment(self, name: str, body: str) -> str:
        # equation is display math around its body; the others are latex2mathml's own
        tex = rf"\begin{{{name}}}{body}\end{{{name}}}"
        if name in ("equation", "equation*"):
            tex = body
        mathml = tex_to_mathml(tex, display=True)
        return super().latex_environment(name, body) if mathml is None else mathml


class MathMLExporter(HTMLExporter):
    """nbconvert's HTML exporter with the markdown's math written as MathML."""

    @pass_context
    def markdown2html(self, context: Any, source: str) -> str:
        cell = context.get("cell", {})
        renderer = MathMLRenderer(
            escape=False,
            attachments=cell.get("attachments", {}),
            embed_images=self.embed_images,
            path=context.get("resources", {}).get("metadata", {}).get("path", ""),
            anchor_link_text=self.anchor_link_text,
            exclude_anchor_links=self.exclude_anchor_links,
            **self.lexer_options,
        )
        return MarkdownWithMath(renderer=renderer).render(source)
